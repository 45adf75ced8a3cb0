// End to end: the built driftlab binary on PHASE.DAT and on the gzip GPS record, JSON parsed back and
// compared with the Stable32 tables (values to the printed digits, term counts exactly).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "reference_files.hpp"
#include "test_data.hpp"
#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

namespace {
std::string run_json(const std::string& args, int& exit_code) {
  char out_path[] = "/tmp/driftlab_e2e_XXXXXX";
  const int fd = mkstemp(out_path);
  REQUIRE(fd >= 0);
  close(fd);
  const std::string cmd = driftwatch::testing::tool_command(DRIFTLAB_EXE) + " " + args + " > '" + out_path + "'";
  const int st = std::system(cmd.c_str());
  exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream in(out_path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(out_path);
  return ss.str();
}

void compare(const nlohmann::json& j, const std::string& table_path, unsigned order) {
  const auto rows = driftwatch::testing::read_stable32_table(table_path);
  REQUIRE(!rows.empty());
  for (const auto& row : rows) {
    INFO(table_path << " m = " << row.m);
    bool found = false;
    for (const auto& e : j.at("estimates")) {
      if (e.at("order").get<unsigned>() != order || e.at("m").get<std::uint32_t>() != row.m) continue;
      found = true;
      CHECK(e.at("count").get<std::uint64_t>() == row.count);
      CHECK(std::fabs(e.at("dev").get<double>() - row.sigma.value) <= row.sigma.half_ulp * (1.0 + 1e-9));
    }
    CHECK(found);
  }
}
}  // namespace

TEST_CASE("driftlab sf on PHASE.DAT reproduces TIE rms, OADEV and OHDEV octave tables", "[reference][e2e]") {
  DRIFTWATCH_REQUIRE_DATA(data, "allantools-phasedat/PHASE.DAT");
  int code = -1;
  const std::string out = run_json("sf '" + data + "' --kind angle --tau0 1 --unit s --orders 1,2,3 --taus octave", code);
  REQUIRE(code == 0);
  const nlohmann::json j = nlohmann::json::parse(out);
  CHECK(j.at("samples").get<std::uint64_t>() == 1001U);
  CHECK(j.at("kind") == "angle");
  CHECK(j.at("tau0_s").get<double>() == 1.0);
  CHECK(j.at("units").at("dev_order2plus") == "1");
  compare(j, driftwatch::testing::data_file("allantools-phasedat/phase_dat_oadev_octave.txt"), 2);
  compare(j, driftwatch::testing::data_file("allantools-phasedat/phase_dat_ohdev_octave.txt"), 3);
  // TIE rms table lists every m; the octave ones are in the JSON.
  const auto tie = driftwatch::testing::read_stable32_table(driftwatch::testing::data_file("allantools-phasedat/phase_dat_tierms.txt"));
  int seen = 0;
  int expected = 0;
  for (const auto& row : tie) {
    if ((row.m & (row.m - 1U)) == 0U && row.m <= 256U) ++expected;
    for (const auto& e : j.at("estimates")) {
      if (e.at("order") == 1 && e.at("m").get<std::uint32_t>() == row.m) {
        INFO("TIE rms m = " << row.m);
        CHECK(e.at("count").get<std::uint64_t>() == row.count);
        CHECK(std::fabs(e.at("dev").get<double>() - row.sigma.value) <= row.sigma.half_ulp * (1.0 + 1e-9));
        ++seen;
      }
    }
  }
  CHECK(expected >= 7);
  CHECK(seen == expected);
}

TEST_CASE("driftlab sf reads the gzip GPS phase record in seconds", "[reference][e2e]") {
  DRIFTWATCH_REQUIRE_DATA(data, "allantools-gps/gps_1pps_phase_data.txt.gz");
  DRIFTWATCH_REQUIRE_DATA(oadev, "allantools-gps/stable32_OADEV_octave.txt");
  int code = -1;
  const std::string out = run_json("sf '" + data + "' --kind angle --rate 1 --unit s --orders 2 --taus 1,2,4,8,16,32,64,128,256,512,1024,2048,4096,8192,16384,32768", code);
  REQUIRE(code == 0);
  const nlohmann::json j = nlohmann::json::parse(out);
  CHECK(j.at("samples").get<std::uint64_t>() == 241218U);
  CHECK(j.at("quantisation").at("exact") == true);
  compare(j, oadev, 2);
}

TEST_CASE("driftlab fit on an ADIS16405 axis: the paper model and the IEEE 952 set are misfits, never ok",
          "[reference][e2e]") {
  // The sensor's output filter bends the first octaves and its flicker floor is not in the paper's model:
  // chi2/dof ~ 10^3 against a limit ~2 (fit/verdict.hpp). Exit 3 = misfit, results printed with a warning.
  DRIFTWATCH_REQUIRE_DATA(data, "imudata-adis16405/adis16405_imu1.csv.gz");
  for (const char* model : {"paper", "all"}) {
    INFO("--model " << model);
    int code = -1;
    const std::string out =
        run_json("fit '" + data + "' --column gyro_x_dps --rate 100 --unit deg/s --model " + model + " --json 2>/dev/null", code);
    CHECK(code == 3);
    const nlohmann::json j = nlohmann::json::parse(out);
    CHECK(j.at("fit").at("status") == "misfit");
    CHECK(j.at("chi2_dof").get<double>() > 10.0 * j.at("fit").at("chi2_dof_limit").get<double>());
    CHECK_THAT(j.at("fit").at("hint").get<std::string>(), Catch::Contains("try driftlab explain"));
  }
}
