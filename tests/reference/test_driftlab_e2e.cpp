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
#include "run_driftlab.hpp"
#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

using driftwatch::testing::run_json;

namespace {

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
