// driftlab characterise on the real ADIS16405 imu1 record (10^6 samples at 100 Hz): the gyro x axis against
// the classic Allan reading of the same axis, computed here from the raw file (classic_allan.hpp), and imu.yaml
// (parsed by python3-yaml) against it in SI; the gyro z axis's resonance fitted with its ARW within 5 % of the
// classic sigma(1 s) of that axis, and the accelerometer x line found as a tone. Three axes fitted on the default threads (~7-10 s);
// docs/characterise.md has every axis of imu1-3 (scripts/characterise-table.py). Skips with a message when the
// data set is absent.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "classic_allan.hpp"
#include "run_driftlab.hpp"
#include "test_data.hpp"

using driftwatch::testing::run_json;

TEST_CASE("characterise on ADIS16405 imu1 gyro x and z: ARW within 5 % of sigma(1 s), bias instability within 1.3x of "
          "sigma_min/0.664, imu.yaml in SI",
          "[reference][e2e][characterise]") {
  DRIFTWATCH_REQUIRE_DATA(data, "imudata-adis16405/adis16405_imu1.csv.gz");
  constexpr double kPiRef = 3.14159265358979323846;
  char dir_tmpl[] = "/tmp/driftlab_adis_char_XXXXXX";
  REQUIRE(::mkdtemp(dir_tmpl) != nullptr);
  const std::string dir = dir_tmpl;
  const std::string yaml = dir + "/imu.yaml";
  int code = -1;
  const std::string out = run_json("characterise '" + data + "' --rate 100 --columns gyro_x_dps,gyro_z_dps --accel-columns acc_x_g "
                                   "--imu-yaml '" + yaml + "' --json - 2>/dev/null", code);
  INFO(out);
  const nlohmann::json axes = nlohmann::json::parse(out);
  REQUIRE(axes.size() == 3U);
  const nlohmann::json& g = axes[0];
  const nlohmann::json& z = axes[1];
  // The z axis carries a narrow-band resonance near 20 Hz (docs/characterise.md): found in the Welch band and
  // fitted as a `resonance`, it leaves ARW within 5 % of the classic sigma(1 s) of that axis, computed here from
  // the raw file (the sensor set alone gives 1.19x and a misfit).
  CHECK(z.at("status").get<std::string>().rfind("misfit", 0) != 0);
  CHECK(z.at("parameters").at("tone").at("fitted") == false);
  const nlohmann::json& zr = z.at("parameters").at("resonance");
  REQUIRE(zr.at("fitted") == true);
  CHECK(zr.at("f0_hz").get<double>() > 19.0);
  CHECK(zr.at("f0_hz").get<double>() < 21.0);
  CHECK(zr.at("q").get<double>() > 5.0);
  const driftwatch::testing::Classic cz = driftwatch::testing::classic_allan(data, 2, 0.01);
  const double arw_z = z.at("parameters").at("arw").at("value").get<double>();
  CAPTURE(arw_z, cz.sigma_1s * 60.0);
  CHECK(std::fabs(arw_z / (cz.sigma_1s * 60.0) - 1.0) <= 0.05);
  // The accelerometer's line near 0.56 Hz is found and fitted as a tone.
  const nlohmann::json& at = axes[2].at("parameters").at("tone");
  CHECK(at.at("fitted") == true);
  CHECK(std::fabs(at.at("f_hz").get<double>() - 0.564) < 0.002);
  CHECK(g.at("unit") == "deg/s");
  CHECK(g.at("status").get<std::string>().rfind("misfit", 0) != 0);
  const driftwatch::testing::Classic c = driftwatch::testing::classic_allan(data, 0, 0.01);
  const double arw_classic = c.sigma_1s * 60.0;             // deg/sqrt(h)
  const double bi_classic = c.sigma_min * 3600.0 / 0.664;   // deg/h
  const double arw = g.at("parameters").at("arw").at("value").get<double>();
  // The IEEE 952 bias instability (the fitted curve's floor / 0.664) and the flicker coefficient B beside it.
  const double bi = g.at("parameters").at("bias_instability_floor").at("value").get<double>();
  const double flicker_b = g.at("parameters").at("flicker_b").at("value").get<double>();
  CAPTURE(arw, arw_classic, bi, bi_classic, flicker_b);
  CHECK(std::fabs(arw / arw_classic - 1.0) <= 0.05);
  CHECK(bi / bi_classic <= 1.3);
  CHECK(bi / bi_classic >= 1.0 / 1.3);
  CHECK(flicker_b / bi_classic <= 1.3);
  CHECK(flicker_b / bi_classic >= 1.0 / 1.3);
  // The classic read-offs characterise prints beside the fit are the same reading (deg/h on the plot axis).
  CHECK(g.at("parameters").at("arw").at("classic").get<double>() == Approx(arw_classic).epsilon(1e-6));
  // sigma_min: characterise takes every overlapping term, classic_allan a stride of m/16 (the same expectation;
  // ~2 % apart at tau = 1000 s on this axis).
  CHECK(g.at("parameters").at("bias_instability_floor").at("classic").get<double>() == Approx(bi_classic).epsilon(0.05));
  // The filter found: a window near tau0 (docs/model.md: 0.75 tau0 on imu1 x).
  CHECK(g.at("filter").at("window_over_tau0").get<double>() > 0.3);
  CHECK(g.at("filter").at("window_over_tau0").get<double>() < 2.0);
  // imu.yaml: gyroscope_noise_density in rad/s/sqrt(Hz) = the classic sigma(1 s) in rad/s within 5 %.
  const std::string cmd = "python3 -c \"import json,sys,yaml; json.dump(yaml.safe_load(open(sys.argv[1])), sys.stdout)\" '" +
                          yaml + "' > '" + dir + "/yaml.json'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(dir + "/yaml.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json y = nlohmann::json::parse(ss.str());
  CHECK(y.at("update_rate").get<double>() == 100.0);
  CHECK(std::fabs(y.at("gyroscope_noise_density").get<double>() / (c.sigma_1s * kPiRef / 180.0) - 1.0) <= 0.05);
  CHECK(y.at("gyroscope_random_walk").get<double>() > 0.0);
  CHECK(y.at("accelerometer_noise_density").get<double>() > 0.0);
  CHECK(y.at("accelerometer_random_walk").get<double>() > 0.0);
  std::remove(yaml.c_str());
  std::remove((dir + "/yaml.json").c_str());
  ::rmdir(dir.c_str());
}
