// driftlab fit on the real ADIS16405 recordings (10^6 samples an axis, ~0.3-0.8 s CPU per fit on the host,
// most of it reading the gzipped text; docs/benchmarks.md): the paper's model and the IEEE 952 set must read
// `misfit`, and the sensor set's ARW must agree with the classic sigma(1 s) read-off. A target of its own: the
// host runs it (scripts/test.sh); tests/cross/cross-skips.txt lists it as slow under qemu.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "classic_allan.hpp"
#include "run_driftlab.hpp"
#include "test_data.hpp"
#include "tool_command.hpp"

using driftwatch::testing::run_json;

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


TEST_CASE("driftlab fit --model sensor on every ADIS16405 gyro axis: ARW agrees with the classic sigma(1 s) "
          "read-off, or the fit says misfit",
          "[reference][e2e]") {
  // ARW = sigma(1 s) * 60 deg/sqrt(h) within 5 % wherever the status is not misfit; the z axes carry a line
  // near the Nyquist frequency that the sensor set lacks, and must be flagged (no silent wrong number).
  // Bias instability: within a factor 2 of sigma_min / 0.664 where not misfit (the classic floor also holds
  // the arw and rrw shares at its tau; docs/model.md has the table, scripts/adis-noise-table.py).
  DRIFTWATCH_REQUIRE_DATA(first, "imudata-adis16405/adis16405_imu1.csv.gz");
  constexpr double kPiRef = 3.14159265358979323846;
  // The nine fits run as concurrent processes (one shell, `wait`), each into its own output and status file.
  char dir_tmpl[] = "/tmp/driftlab_adis_fit_XXXXXX";
  REQUIRE(::mkdtemp(dir_tmpl) != nullptr);
  const std::string dir = dir_tmpl;
  std::string script;
  for (int imu = 1; imu <= 3; ++imu) {
    const std::string file = driftwatch::testing::data_file("imudata-adis16405/adis16405_imu" + std::to_string(imu) + ".csv.gz");
    REQUIRE(!file.empty());
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const std::string col = std::string("gyro_") + "xyz"[axis] + "_dps";
      const std::string out = dir + "/imu" + std::to_string(imu) + col;
      script += "(" + driftwatch::testing::tool_command(DRIFTLAB_EXE) + " fit '" + file + "' --column " + col +
                " --rate 100 --model sensor --json > '" + out + ".json' 2>/dev/null; echo $? > '" + out + ".rc') & ";
    }
  }
  script += "wait";
  REQUIRE(std::system(script.c_str()) == 0);
  auto slurp = [](const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  int fitted = 0;
  for (int imu = 1; imu <= 3; ++imu) {
    const std::string file = driftwatch::testing::data_file("imudata-adis16405/adis16405_imu" + std::to_string(imu) + ".csv.gz");
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const std::string col = std::string("gyro_") + "xyz"[axis] + "_dps";
      INFO("imu" << imu << " " << col);
      const std::string base = dir + "/imu" + std::to_string(imu) + col;
      const std::string out = slurp(base + ".json");
      const int code = std::atoi(slurp(base + ".rc").c_str());
      std::remove((base + ".json").c_str());
      std::remove((base + ".rc").c_str());
      const nlohmann::json j = nlohmann::json::parse(out);
      const std::string status = j.at("fit").at("status").get<std::string>();
      CAPTURE(status);
      if (status == "misfit") {
        CHECK(code == 3);
        continue;
      }
      CHECK(code == 0);
      ++fitted;
      const driftwatch::testing::Classic c = driftwatch::testing::classic_allan(file, axis, 0.01);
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
  ::rmdir(dir.c_str());
  CHECK(fitted >= 6);  // the x and y axes are described by the sensor set
}
