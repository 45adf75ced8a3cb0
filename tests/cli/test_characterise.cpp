// driftlab characterise end to end on a simulated record with known noise (driftsim generate): the fitted
// white noise, bias instability, random walk and output-filter window recovered within stated tolerances; the
// display units and Kalibr's imu.yaml (parsed by python3-yaml, not by our code) against values computed here;
// and bad input: a clear message, a non-zero exit and no output file.
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif
#ifndef DRIFTSIM_EXE
#error "DRIFTSIM_EXE (path of the driftsim binary) must be defined"
#endif

namespace {

using driftwatch::testing::tool_command;
using nlohmann::json;

constexpr double kPiRef = 3.14159265358979323846;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

// A scratch directory for one test case, removed with its files at the end.
struct Scratch {
  std::string dir;
  Scratch() {
    char t[] = "/tmp/driftlab_characterise_XXXXXX";
    REQUIRE(::mkdtemp(t) != nullptr);
    dir = t;
  }
  ~Scratch() { (void)std::system(("rm -rf '" + dir + "'").c_str()); }
  std::string path(const std::string& name) const { return dir + "/" + name; }
};

struct Run {
  int code = -1;
  std::string out;
  std::string err;
};

Run driftlab(const Scratch& s, const std::string& args) {
  const std::string cmd = tool_command(DRIFTLAB_EXE) + " characterise " + args + " > '" + s.path("stdout") + "' 2> '" +
                          s.path("stderr") + "'";
  const int st = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(s.path("stdout"));
  r.err = slurp(s.path("stderr"));
  return r;
}

// The simulated sensor: white rate through a moving average of T = 0.75 tau0 (filtered_arw), flicker and rate
// random walk, at 50 Hz for 2000 s, two axes (rate_x as the gyro in rad/s, rate_y read as an accelerometer in
// m/s^2: the same model in other units).
constexpr double kN = 1e-4;        // rad/s/sqrt(Hz)
constexpr double kInvT = 1.0 / 0.015;
constexpr double kB = 1e-4;        // rad/s
constexpr double kK = 2e-5;        // rad/s^2/sqrt(Hz)
constexpr double kRateHz = 50.0;

std::string simulate(const Scratch& s) {
  std::ofstream(s.path("model.json")) << "{\"filtered_arw\":{\"N\":" << kN << ",\"inv_T\":" << kInvT
                                      << "},\"bias_instability\":{\"B\":" << kB << "},\"rrw\":{\"K\":" << kK << "}}";
  const std::string csv = s.path("sim.csv");
  const std::string cmd = tool_command(DRIFTSIM_EXE) + " generate --model '" + s.path("model.json") +
                          "' --rate 50 --duration 2000 --axes 2 --seed 11 --out '" + csv + "' 2>/dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return csv;
}

// {"key": value} of a YAML file, parsed by python3-yaml and handed over as JSON.
json load_yaml(const Scratch& s, const std::string& path) {
  const std::string cmd = "python3 -c \"import json,sys,yaml; json.dump(yaml.safe_load(open(sys.argv[1])), sys.stdout)\" '" +
                          path + "' > '" + s.path("yaml.json") + "'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return json::parse(slurp(s.path("yaml.json")));
}

}  // namespace

TEST_CASE("characterise recovers a simulated sensor's white noise, flicker, random walk and filter", "[cli][characterise]") {
  Scratch s;
  const std::string csv = simulate(s);
  const Run r = driftlab(s, "'" + csv + "' --rate 50 --columns rate_x --unit rad/s --accel-columns rate_y --accel-unit m/s^2 "
                            "--json '" + s.path("out.json") + "' --csv '" + s.path("out.csv") + "' --imu-yaml '" +
                            s.path("imu.yaml") + "' --threads 2 --tone always");
  INFO(r.out << r.err);
  REQUIRE((r.code == 0 || r.code == 4));  // 4: a weakly determined parameter may stop the iteration (flagged)
  const json axes = json::parse(slurp(s.path("out.json")));
  REQUIRE(axes.size() == 2U);
  const json& gy = axes[0];
  const json& ac = axes[1];
  CHECK(gy.at("sensor") == "gyro");
  CHECK(ac.at("sensor") == "accelerometer");
  CHECK(gy.at("rate_hz").get<double>() == kRateHz);
  for (const json* a : {&gy, &ac}) {
    const json& p = a->at("parameters");
    const bool gyro = a->at("sensor") == "gyro";
    const json& n = p.at(gyro ? "arw" : "vrw");
    const json& b = p.at("flicker_b");
    const json& k = p.at(gyro ? "rrw" : "acceleration_random_walk");
    CAPTURE(a->at("column"), n, b, k);
    // Tolerances: ARW 3 % (stderr ~0.4 %), bias instability 20 % (stderr ~3 %), random walk 50 % (stderr
    // ~20 % from a 2000 s record), and each within 4 stderr of the truth.
    CHECK(std::fabs(n.at("value_si").get<double>() / kN - 1.0) < 0.03);
    CHECK(std::fabs(b.at("value_si").get<double>() / kB - 1.0) < 0.20);
    CHECK(std::fabs(k.at("value_si").get<double>() / kK - 1.0) < 0.50);
    for (const json* q : {&n, &b, &k}) {
      const double v = q->at("value_si").get<double>();
      const double truth = q == &n ? kN : (q == &b ? kB : kK);
      CHECK(std::fabs(v - truth) < 4.0 * q->at("stderr_si").get<double>());
    }
    // The IEEE 952 read-off of the fitted curve, against the truth's: sigma^2 = N^2/tau + (2 ln 2/pi) B^2 +
    // K^2 tau/3 is smallest at tau* = sqrt(3) N/K, where sigma^2 = 2 N K/sqrt(3) + (2 ln 2/pi) B^2 (the filter's
    // share at tau >= 1 s is below 1e-3); floor = sigma(tau*)/0.664, within 10 %.
    const double floor_truth = std::sqrt(2.0 * kN * kK / std::sqrt(3.0) + 2.0 * std::log(2.0) / kPiRef * kB * kB) / 0.664;
    const json& fl = p.at("bias_instability_floor");
    CHECK(std::fabs(fl.at("value_si").get<double>() / floor_truth - 1.0) < 0.10);
    CHECK(fl.at("tau_s").get<double>() == Approx(std::sqrt(3.0) * kN / kK).epsilon(0.5));
    // The filter window: T = 0.75 tau0 = 15 ms within 25 %.
    const json& f = a->at("filter");
    REQUIRE(f.at("window_s").is_number());
    CHECK(std::fabs(f.at("window_s").get<double>() / 0.015 - 1.0) < 0.25);
    // The tau range the white noise rests on starts at tau0; the random walk's lies above the flicker's.
    CHECK(n.at("tau_range_s")[0].get<double>() == Approx(1.0 / kRateHz));
    CHECK(k.at("tau_range_s")[0].get<double>() > b.at("tau_range_s")[0].get<double>());
    // Allan table: sigma(tau) inside a sane interval at every tau.
    for (const json& row : a->at("allan").at("rows")) {
      CHECK(row[2].get<double>() < row[1].get<double>());
      CHECK(row[1].get<double>() < row[3].get<double>());
    }
  }
  // Display units from SI by factors computed here: deg/sqrt(h) = rad/sqrt(s) * 180/pi * 60, deg/h = rad/s *
  // 180/pi * 3600, m/s/sqrt(h) = m/s^2/sqrt(Hz) * 60, mg = m/s^2 / 9.80665e-3.
  const json& gp = gy.at("parameters");
  CHECK(gp.at("arw").at("value").get<double>() == Approx(gp.at("arw").at("value_si").get<double>() * 180.0 / kPiRef * 60.0));
  CHECK(gp.at("arw").at("unit") == "deg/sqrt(h)");
  CHECK(gp.at("flicker_b").at("value").get<double>() ==
        Approx(gp.at("flicker_b").at("value_si").get<double>() * 180.0 / kPiRef * 3600.0));
  CHECK(gp.at("bias_instability_floor").at("unit") == "deg/h");
  CHECK_FALSE(gp.contains("bias_instability"));  // the two readings have their own names, none is "the" B
  const json& ap = ac.at("parameters");
  CHECK(ap.at("vrw").at("value").get<double>() == Approx(ap.at("vrw").at("value_si").get<double>() * 60.0));
  CHECK(ap.at("flicker_b").at("value").get<double>() ==
        Approx(ap.at("flicker_b").at("value_si").get<double>() / 9.80665e-3));
  CHECK(ap.at("flicker_b").at("unit") == "mg");
  // No tone in this record (searched on every axis with --tone always): the periodogram's largest peak is a
  // noise bin, far below the threshold.
  CHECK(gp.at("tone").at("fitted") == false);
  CHECK(gp.at("tone").at("periodogram").at("peak_to_background").get<double>() < 30.0);
  // imu.yaml, parsed by python3-yaml: the four noise numbers in SI against the simulated truth, update_rate.
  const json y = load_yaml(s, s.path("imu.yaml"));
  CHECK(y.at("update_rate").get<double>() == kRateHz);
  CHECK(std::fabs(y.at("gyroscope_noise_density").get<double>() / kN - 1.0) < 0.03);
  CHECK(std::fabs(y.at("accelerometer_noise_density").get<double>() / kN - 1.0) < 0.03);
  CHECK(std::fabs(y.at("gyroscope_random_walk").get<double>() / kK - 1.0) < 0.5);
  CHECK(std::fabs(y.at("accelerometer_random_walk").get<double>() / kK - 1.0) < 0.5);
  CHECK(y.at("gyroscope_noise_density").get<double>() ==
        Approx(gp.at("arw").at("value_si").get<double>()).epsilon(1e-6));
  // CSV: a header and one row per axis.
  const std::string c = slurp(s.path("out.csv"));
  CHECK(std::count(c.begin(), c.end(), '\n') == 3);
}

// A tone on the simulated sensor: white rate through the output filter, flicker and A sin(2 pi f t) (driftsim's
// sinusoid: exact interval averages, the model's convention), 50 Hz for 2000 s. Its amplitude in the samples
// is measured here by least squares on sin/cos at the found f, independently of the structure functions.
TEST_CASE("characterise finds a tone, keeps ARW and flicker within tolerance, and misfits without it",
          "[cli][characterise][tone]") {
  Scratch s;
  constexpr double kA = 3e-4;   // rad/s
  constexpr double kF = 2.5;    // Hz
  std::ofstream(s.path("model.json")) << "{\"filtered_arw\":{\"N\":" << kN << ",\"inv_T\":" << kInvT
                                      << "},\"bias_instability\":{\"B\":" << kB << "},\"sinusoid\":{\"A\":" << kA
                                      << ",\"f\":" << kF << "}}";
  const std::string csv = s.path("tone.csv");
  REQUIRE(std::system((tool_command(DRIFTSIM_EXE) + " generate --model '" + s.path("model.json") +
                       "' --rate 50 --duration 2000 --axes 1 --seed 5 --out '" + csv + "' 2>/dev/null").c_str()) == 0);
  const std::string common = "'" + csv + "' --rate 50 --columns rate --unit rad/s --model filtered_arw,bias_instability,bias "
                             "--threads 1 --json '" + s.path("out.json") + "'";
  const Run with = driftlab(s, common);
  INFO(with.out << with.err);
  REQUIRE((with.code == 0 || with.code == 4));
  const json a = json::parse(slurp(s.path("out.json")))[0];
  CHECK(a.at("status").get<std::string>().rfind("misfit", 0) != 0);
  const json& t = a.at("parameters").at("tone");
  REQUIRE(t.at("fitted") == true);
  CHECK(std::fabs(t.at("f_hz").get<double>() - kF) < 1e-3);
  // A at the filter input: the simulated tone is not filtered, so A / |H(f)| = A / sinc(pi f T) (0.998) is
  // what the fit must report; within 5 % (stderr ~1 %).
  const double h = std::sin(kPiRef * kF / kInvT) / (kPiRef * kF / kInvT);
  CHECK(t.at("amplitude_si").get<double>() == Approx(kA / h).epsilon(0.05));
  CHECK(t.at("filter_gain").get<double>() == Approx(h).epsilon(0.01));
  // The tone in the samples: least-squares amplitude at f of the generated rate.
  std::ifstream in(csv);
  std::string line;
  double ss = 0.0, sc = 0.0;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line == "rate") continue;  // comments and the header
    const double y = std::stod(line);
    // sample k (from 1) is the average over ((k-1) tau0, k tau0]: its phase is that interval's centre
    const double ph = 2.0 * kPiRef * kF * (static_cast<double>(n) + 0.5) / kRateHz;
    ss += y * std::sin(ph);
    sc += y * std::cos(ph);
    ++n;
  }
  const double a_samples = 2.0 * std::hypot(ss, sc) / static_cast<double>(n);
  CAPTURE(a_samples, n);
  CHECK(t.at("amplitude_samples").get<double>() / 3600.0 / 180.0 * kPiRef == Approx(a_samples).epsilon(0.05));
  const json& p = a.at("parameters");
  CHECK(std::fabs(p.at("arw").at("value_si").get<double>() / kN - 1.0) < 0.03);
  CHECK(std::fabs(p.at("flicker_b").at("value_si").get<double>() / kB - 1.0) < 0.20);
  // Without the tone (--tone off) the same fit is a misfit: the line's bump near tau = 0.37 / f is not in the set.
  const Run without = driftlab(s, common + " --tone off");
  CHECK(without.code == 3);
  const json b = json::parse(slurp(s.path("out.json")))[0];
  CHECK(b.at("status") == "misfit");
  CHECK(b.at("parameters").at("tone").at("searched") == false);
}

// A resonance on the simulated sensor at 100 Hz: white rate through the output filter, flicker and driftsim's
// resonance (a narrow-band rate, autocovariance sigma^2 e^(-beta|t|) cos(2 pi f0 t), exact interval averages) at
// 19.5 Hz, Q = pi f0 / beta = 21.9, its band ~12x the white level: the ADIS16405 gyro z axes' mode. The simulated
// mode is not filtered, so sigma_after_filter is the simulated sigma and sigma = sigma / |H(f0)|.
TEST_CASE("characterise finds a resonance, keeps ARW within 5 %, and misfits without it", "[cli][characterise][resonance]") {
  Scratch s;
  constexpr double kSigma = 5e-4;  // rad/s
  constexpr double kBeta = 2.8;    // 1/s
  constexpr double kF0 = 19.5;     // Hz
  std::ofstream(s.path("model.json")) << "{\"filtered_arw\":{\"N\":" << kN << ",\"inv_T\":" << kInvT
                                      << "},\"bias_instability\":{\"B\":" << kB << "},\"resonance\":{\"sigma\":"
                                      << kSigma << ",\"beta\":" << kBeta << ",\"f0\":" << kF0 << "}}";
  const std::string csv = s.path("res.csv");
  REQUIRE(std::system((tool_command(DRIFTSIM_EXE) + " generate --model '" + s.path("model.json") +
                       "' --rate 100 --duration 2000 --axes 1 --seed 7 --out '" + csv + "' 2>/dev/null").c_str()) == 0);
  const std::string common = "'" + csv + "' --rate 100 --columns rate --unit rad/s --threads 1 --json '" +
                             s.path("out.json") + "'";
  const Run with = driftlab(s, common);
  INFO(with.out << with.err);
  REQUIRE((with.code == 0 || with.code == 3 || with.code == 4));
  const json a = json::parse(slurp(s.path("out.json")))[0];
  const json& r = a.at("parameters").at("resonance");
  REQUIRE(r.at("fitted") == true);
  CHECK(std::fabs(r.at("f0_hz").get<double>() - kF0) < 0.1);
  CAPTURE(r.at("beta_per_s").get<double>(), r.at("beta_stderr_per_s").get<double>());
  CHECK(r.at("beta_from").get<std::string>() == "structure_functions");
  CHECK(std::fabs(r.at("beta_per_s").get<double>() - kBeta) < 3.0 * r.at("beta_stderr_per_s").get<double>() + 0.1 * kBeta);
  CHECK(r.at("sigma_after_filter").get<double>() / 3600.0 / 180.0 * kPiRef == Approx(kSigma).epsilon(0.1));
  const double arw_with = a.at("parameters").at("arw").at("value_si").get<double>() / kN;
  CAPTURE(arw_with);
  CHECK(std::fabs(arw_with - 1.0) < 0.05);
  // Without the spectral search (--tone off) the same set is a misfit: the mode's oscillation at the short taus is
  // not in the set.
  const Run without = driftlab(s, common + " --tone off");
  CHECK(without.code == 3);
  const json b = json::parse(slurp(s.path("out.json")))[0];
  CHECK(b.at("status") == "misfit");
  CAPTURE(b.at("parameters").at("arw").at("value_si").get<double>() / kN);
}

TEST_CASE("characterise: bad input is a clear message, a non-zero exit and no output file", "[cli][characterise]") {
  Scratch s;
  std::ofstream(s.path("ok.csv")) << "gyro_x_dps,acc_x_g\n0.05,1\n0.1,1.01\n0,0.99\n0.05,1\n";
  std::ofstream(s.path("nogyro.csv")) << "temp_c,acc_x_g\n20,1\n21,1\n";
  const std::string json_out = s.path("out.json");
  std::ofstream(s.path("keep.json")) << "previous";
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const Case cases[] = {
      {"'" + s.path("ok.csv") + "' --rate 100 --columns gyro_q_dps", 1, "unknown column 'gyro_q_dps'"},
      {"'" + s.path("nogyro.csv") + "' --rate 100", 1, "no gyro columns"},
      {"'" + s.path("ok.csv") + "' '" + s.path("nogyro.csv") + "' --rate 100", 1, "no gyro columns"},
      {"'" + s.path("ok.csv") + "' --rate 100 --columns gyro_x_dps --accel-columns acc_x_g --accel-unit deg/s", 2,
       "--accel-unit deg/s is a unit of rate"},
      {"'" + s.path("ok.csv") + "' --rate 100 --columns 0 --unit furlong/s", 2, "not a known unit"},
      {"'" + s.path("ok.csv") + "' --rate 100 --columns gyro_x_dps --columns gyro_x_dps", 2, "more than once"},
      {"'" + s.path("ok.csv") + "' --rate 100 --columns gyro_x_dps --all-gyro", 2, "not both"},
      {"'" + s.path("ok.csv") + "' '" + s.path("ok.csv") + "' --rate 100 --accel-columns acc_x_g --imu-yaml x.yaml", 2,
       "one INPUT"},
      {"'" + s.path("ok.csv") + "' --rate 100 --imu-yaml x.yaml", 2, "--accel-columns"},
      {"'" + s.path("ok.csv") + "' --rate 100 --orders 1", 2, "must include 2"},
      {"'" + s.path("ok.csv") + "' --rate 100 --threads 0", 2, "--threads"},
      {"'" + s.path("ok.csv") + "' --columns gyro_x_dps", 2, "--rate"},
      {"'" + s.path("missing.csv") + "' --rate 100", 1, "missing.csv"},
      // A record far too short to fit: an input error after reading, still nothing written.
      {"'" + s.path("ok.csv") + "' --rate 100", 1, "4 samples; characterise needs at least 256"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const Run r = driftlab(s, c.args + " --json '" + json_out + "' --csv '" + s.path("keep.json") + "'");
    INFO(r.err);
    CHECK(r.code == c.code);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK(r.out.empty());
    CHECK(!exists(json_out));
    CHECK(slurp(s.path("keep.json")) == "previous");
  }
}
