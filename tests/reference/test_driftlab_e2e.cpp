// End to end: the built driftlab binary on PHASE.DAT and on the gzip GPS record, JSON parsed back and
// compared with the Stable32 tables (values to the printed digits, term counts exactly); driftlab fit on the
// ADIS16405 recordings: verdicts, and the fitted ARW against the classic Allan read-off computed here.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>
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

namespace {
// The classic Allan read-offs of one column, computed here from the raw file (gzip -dc, not driftwatch's
// reader or estimator), as scripts/classic-allan.py does: sigma(1 s) with every overlapping term, sigma_min on
// a 10-per-decade tau grid from 1 s to T/9 with terms at a stride of max(1, m/16).
struct Classic {
  double sigma_1s = 0.0;   // input unit (deg/s)
  double sigma_min = 0.0;
};
Classic classic_allan(const std::string& gz, std::size_t column, double tau0) {
  FILE* p = ::popen(("gzip -dc '" + gz + "'").c_str(), "r");
  REQUIRE(p != nullptr);
  std::vector<double> x{0.0};
  char line[512];
  bool header = true;
  while (std::fgets(line, sizeof line, p) != nullptr) {
    if (header) {
      header = false;
      continue;
    }
    const char* c = line;
    for (std::size_t k = 0; k < column; ++k) c = std::strchr(c, ',') + 1;
    x.push_back(x.back() + std::strtod(c, nullptr) * tau0);
  }
  ::pclose(p);
  auto adev = [&](std::size_t m, std::size_t stride) {
    double acc = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k + 2 * m < x.size(); k += stride) {
      const double d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
      acc += d * d;
      ++n;
    }
    const double tau = static_cast<double>(m) * tau0;
    return std::sqrt(acc / (2.0 * tau * tau * static_cast<double>(n)));
  };
  Classic c;
  c.sigma_1s = adev(static_cast<std::size_t>(std::lround(1.0 / tau0)), 1);
  c.sigma_min = HUGE_VAL;
  const double t_max = static_cast<double>(x.size() - 1U) * tau0 / 9.0;
  for (int j = 0; std::pow(10.0, j / 10.0) <= t_max; ++j) {
    const auto m = static_cast<std::size_t>(std::lround(std::pow(10.0, j / 10.0) / tau0));
    c.sigma_min = std::fmin(c.sigma_min, adev(m, std::max<std::size_t>(1, m / 16)));
  }
  return c;
}
}  // namespace

TEST_CASE("driftlab fit --model sensor on every ADIS16405 gyro axis: ARW agrees with the classic sigma(1 s) "
          "read-off, or the fit says misfit",
          "[reference][e2e]") {
  // ARW = sigma(1 s) * 60 deg/sqrt(h) within 5 % wherever the status is not misfit; the z axes carry a line
  // near the Nyquist frequency that the sensor set lacks, and must be flagged (no silent wrong number).
  // Bias instability: within a factor 2 of sigma_min / 0.664 where not misfit (the classic floor also holds
  // the arw and rrw shares at its tau; docs/model.md has the table, scripts/adis-noise-table.py).
  DRIFTWATCH_REQUIRE_DATA(first, "imudata-adis16405/adis16405_imu1.csv.gz");
  constexpr double kPiRef = 3.14159265358979323846;
  int fitted = 0;
  for (int imu = 1; imu <= 3; ++imu) {
    const std::string file = driftwatch::testing::data_file("imudata-adis16405/adis16405_imu" + std::to_string(imu) + ".csv.gz");
    REQUIRE(!file.empty());
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const std::string col = std::string("gyro_") + "xyz"[axis] + "_dps";
      INFO("imu" << imu << " " << col);
      int code = -1;
      const std::string out =
          run_json("fit '" + file + "' --column " + col + " --rate 100 --model sensor --json 2>/dev/null", code);
      const nlohmann::json j = nlohmann::json::parse(out);
      const std::string status = j.at("fit").at("status").get<std::string>();
      CAPTURE(status);
      if (status == "misfit") {
        CHECK(code == 3);
        continue;
      }
      CHECK(code == 0);
      ++fitted;
      const Classic c = classic_allan(file, axis, 0.01);
      const double n_si = j.at("params").at("filtered_arw").at("N").at("value").get<double>();
      const double b_si = j.at("params").at("bias_instability").at("B").at("value").get<double>();
      const double arw_deg_sqrt_h = n_si * 180.0 / kPiRef * 60.0;
      const double bi_deg_h = b_si * 180.0 / kPiRef * 3600.0;
      const double arw_classic = c.sigma_1s * 60.0;
      const double bi_classic = c.sigma_min * 3600.0 / 0.664;
      CAPTURE(arw_deg_sqrt_h, arw_classic, bi_deg_h, bi_classic);
      CHECK(std::fabs(arw_deg_sqrt_h / arw_classic - 1.0) <= 0.05);
      CHECK(bi_deg_h / bi_classic <= 2.0);
      CHECK(bi_deg_h / bi_classic >= 0.5);
    }
  }
  CHECK(fitted >= 6);  // the x and y axes are described by the sensor set
}
