// driftsim inject, end to end: the output minus the input is exactly the generator's component (host-sim/sim's
// Synth with the same seed), a sinusoid's amplitude and frequency come back from an independent DFT, the
// sensor grid is kept, bad options write nothing; and on measured data (ADIS16405 imu1 x, a 163.84 s stretch)
// explain names an added sinusoid with its parameters while the untouched stretch keeps its own causes.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/recording.hpp"
#include "math_constants.hpp"
#include "model/components.hpp"
#include "sim/synth.hpp"
#include "test_data.hpp"
#include "tool_command.hpp"

namespace {

namespace fs = std::filesystem;
using driftwatch::model::Component;
namespace sim = driftwatch::sim;
namespace io = driftwatch::io;

using driftwatch::kPi;
constexpr double kRateHz = 100.0;

fs::path temp_dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("driftsim_inject_test_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

int sh(const std::string& tool, const std::string& args, const fs::path& out, const fs::path& err) {
  const std::string cmd = driftwatch::testing::tool_command(tool) + " " + args + " >'" + out.string() + "' 2>'" +
                          err.string() + "'";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A rate column in deg/s on the 0.05 deg/s grid (an LCG's noise, not the generators'), every 97th sample missing.
fs::path make_input(std::size_t n) {
  const fs::path p = temp_dir() / "in.csv";
  std::ofstream f(p);
  f << "gyro_dps,aux\n";
  std::uint64_t s = 12345;
  for (std::size_t k = 0; k < n; ++k) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    const int c = static_cast<int>(s >> 60U) - 8;  // -8..7 steps of 0.05 deg/s
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f,1\n", 0.05 * c);
    f << (k % 97U == 50U ? ",1\n" : buf);  // an empty cell: a missing sample
  }
  return p;
}

io::Column read_col(const fs::path& p) {
  io::TextOptions t;
  t.columns = {"gyro_dps"};
  return io::read_text(p.string(), t).columns.at(0);
}

struct Added {
  io::Column in, out;
  std::vector<double> gen;  // the generator's component, deg/s
};

Added inject(Component c, double p0, double p1, const std::string& add, const std::string& grid, std::uint64_t seed) {
  const std::size_t n = 6000;
  const fs::path in = make_input(n), out = temp_dir() / "out.csv", err = temp_dir() / "err.txt";
  const std::string args = "inject '" + in.string() + "' --column gyro_dps --rate 100 --add " + add + " --seed " + std::to_string(seed) +
                           " --grid " + grid + " --out '" + out.string() + "'";
  const int rc = sh(DRIFTSIM_EXE, args, temp_dir() / "stdout.txt", err);
  INFO(slurp(err));
  REQUIRE(rc == 0);
  Added a{read_col(in), read_col(out), {}};
  driftwatch::model::Params p;
  p.set(c, p0, p1);
  a.gen = sim::generate_rates(p, kRateHz, n, seed);
  return a;
}

}  // namespace

TEST_CASE("inject adds exactly the generator's component, sample by sample, missing samples kept", "[inject]") {
  struct Kind { Component c; double p0, p1; std::string add; };
  const std::vector<Kind> kinds = {
      {Component::kRamp, -2e-4, 0.0, "ramp:a2=-2e-4"},
      {Component::kWhiteAngle, 3e-3, 0.0, "white_angle:q=3e-3"},
      {Component::kGmRate, 0.4, 0.2, "gm_rate:sigma=0.4,beta=0.2"},
      {Component::kBiasInstability, 0.1, 0.0, "bias_instability:B=0.1"},
      {Component::kRrw, 0.02, 0.0, "rrw:K=0.02"},
      {Component::kSinusoid, 0.3, 2.5, "sinusoid:A=0.3,f=2.5"},
      {Component::kBiasStep, -0.75, 31.4, "bias_step:size=-0.75,at=31.4"},
  };
  for (const Kind& k : kinds) {
    INFO(k.add);
    const Added a = inject(k.c, k.p0, k.p1, k.add, "none", 42);
    REQUIRE(a.out.counts.size() == a.in.counts.size());
    REQUIRE(a.out.missing == a.in.missing);
    REQUIRE(a.in.missing > 0U);
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < a.in.counts.size(); ++i) {
      REQUIRE(a.out.status[i] == a.in.status[i]);
      if (a.in.status[i] != driftwatch::sf::SampleStatus::kValid) continue;
      worst = std::max(worst, std::fabs(a.out.value(i) - a.in.value(i) - a.gen[i]));
      scale = std::max(scale, std::fabs(a.gen[i]));
    }
    REQUIRE(scale > 0.0);
    // Printed as the shortest round-trip decimal of the sum, read back exactly: the difference is the
    // component to the double rounding of the sum and of the reader's count * lsb (values below 10 deg/s).
    CHECK(worst <= 1e-13);
  }
}

TEST_CASE("on the sensor grid the sum is rounded to the record's LSB, within half an LSB of the exact sum", "[inject]") {
  const Added a = inject(Component::kGmRate, 0.4, 0.2, "gm_rate:sigma=0.4,beta=0.2", "sensor", 7);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < a.in.counts.size(); ++i) {
    if (a.in.status[i] != driftwatch::sf::SampleStatus::kValid) continue;
    const double d = a.out.value(i) - a.in.value(i);
    REQUIRE(std::fabs(d - a.gen[i]) <= 0.025 + 1e-12);
    const double steps = d / 0.05;
    REQUIRE(std::fabs(steps - std::round(steps)) < 1e-9);  // still on the 0.05 deg/s grid
    if (std::fabs(d) > 0.0) ++moved;
  }
  CHECK(moved > a.in.counts.size() / 2U);
}

TEST_CASE("an added sinusoid's amplitude and frequency are recovered by an independent DFT", "[inject]") {
  // 6000 samples at 100 Hz: f = 2.5 Hz is DFT bin 150 exactly. The interval average of A sin(2 pi f t) over
  // tau0 scales the line by sinc(pi f tau0) = sin(x)/x (docs/driftsim.md).
  const Added a = inject(Component::kSinusoid, 0.3, 2.5, "sinusoid:A=0.3,f=2.5", "none", 1);
  const std::size_t n = a.in.counts.size();
  std::vector<double> d(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (a.in.status[i] == driftwatch::sf::SampleStatus::kValid) d[i] = a.out.value(i) - a.in.value(i);
  // Missing samples are zeros here; the test fills them from the known sine instead, so the DFT sees the
  // complete line (the point is what inject wrote at the valid samples).
  for (std::size_t i = 0; i < n; ++i)
    if (a.in.status[i] != driftwatch::sf::SampleStatus::kValid)
      d[i] = 0.3 * std::sin(kPi * 2.5 / kRateHz) / (kPi * 2.5 / kRateHz) * std::sin(2.0 * kPi * 2.5 * (static_cast<double>(i) + 0.5) / kRateHz);
  std::size_t best = 0;
  double best_amp = 0.0;
  for (std::size_t k = 1; k < n / 2U; ++k) {
    double re = 0.0, im = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double ph = 2.0 * kPi * static_cast<double>((k * i) % n) / static_cast<double>(n);
      re += d[i] * std::cos(ph);
      im -= d[i] * std::sin(ph);
    }
    const double amp = 2.0 * std::hypot(re, im) / static_cast<double>(n);
    if (amp > best_amp) {
      best_amp = amp;
      best = k;
    }
  }
  const double f = static_cast<double>(best) * kRateHz / static_cast<double>(n);
  const double x = kPi * 2.5 / kRateHz;
  CHECK(f == Approx(2.5).epsilon(1e-12));
  CHECK(best_amp / (std::sin(x) / x) == Approx(0.3).epsilon(1e-9));
}

TEST_CASE("bad inject options say what and where, and write nothing", "[inject]") {
  const fs::path in = make_input(2000), out = temp_dir() / "never.csv", err = temp_dir() / "err.txt";
  const std::string base = "inject '" + in.string() + "' --column gyro_dps --rate 100 --out '" + out.string() + "' ";
  struct Bad { std::string args; int rc; std::string says; };
  const std::vector<Bad> bad = {
      {"--add arw:N=1", 2, "not a component to add"},
      {"--add sinusoid:A=1", 2, "missing f"},
      {"--add sinusoid:A=1,f=2 --z 30", 2, "give A or --z, not both"},
      {"--add sinusoid:A=1,f=80", 2, "Nyquist"},
      {"--add bias_step:size=1,at=25", 2, "not inside the record"},
      {"--add rrw:K=-1", 2, "must be >= 0"},
      {"--add rrw --z 30 --negative", 2, "ramp and bias_step only"},
      {"--add ramp:b=1", 2, "unknown parameter 'b' (a2)"},
      {"--add ramp:a2=x", 2, "a2 expects a finite number"},
      {"--add rrw --z 1e9", 2, "no rrw amplitude in e^-40..e^10 (deg/s)/s^0.5 gives it"},
  };
  for (const Bad& b : bad) {
    INFO(b.args);
    CHECK(sh(DRIFTSIM_EXE, base + b.args, temp_dir() / "stdout.txt", err) == b.rc);
    CHECK(slurp(err).find(b.says) != std::string::npos);
    CHECK_FALSE(fs::exists(out));
  }
  // A column without a unit in its name needs --unit.
  const fs::path nounit = temp_dir() / "nounit.csv";
  std::ofstream(nounit) << "rate\n0.05\n0.1\n";
  CHECK(sh(DRIFTSIM_EXE, "inject '" + nounit.string() + "' --rate 100 --add rrw:K=1 --out '" + out.string() + "'",
           temp_dir() / "stdout.txt", err) == 2);
  CHECK(slurp(err).find("no unit") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("measured data: a sinusoid and a step hidden in ADIS16405 imu1 x are named, the stretch's own causes stay", "[inject][measured]") {
  DRIFTWATCH_REQUIRE_DATA(gz, "imudata-adis16405/adis16405_imu1.csv.gz");
  // The first 16384 samples (163.84 s) of gyro_x_dps, the development stretch of docs/validation-measured.md.
  io::TextOptions t;
  t.columns = {"gyro_x_dps"};
  const io::Column col = io::read_text(gz, t).columns.at(0);
  const fs::path stretch = temp_dir() / "imu1x.csv";
  {
    std::ofstream f(stretch);
    f << "gyro_x_dps\n";
    char buf[64];
    for (std::size_t i = 0; i < 16384; ++i) {
      std::snprintf(buf, sizeof buf, "%.2f\n", col.value(i));
      f << buf;
    }
  }
  const fs::path added = temp_dir() / "imu1x_sin.csv", err = temp_dir() / "err.txt";
  REQUIRE(sh(DRIFTSIM_EXE, "inject '" + stretch.string() + "' --rate 100 --add sinusoid:f=0.3 --z 30 --seed 3 --out '" +
                               added.string() + "'", temp_dir() / "stdout.txt", err) == 0);
  // The amplitude inject chose, from its header comment ("# added: sinusoid A=V deg/s f=0.3 Hz").
  std::ifstream hf(added);
  std::string line;
  std::getline(hf, line);
  std::getline(hf, line);
  const std::size_t a_at = line.find("A=");
  REQUIRE(a_at != std::string::npos);
  const double a_rad_s = std::stod(line.substr(a_at + 2U)) * kPi / 180.0;

  auto explain = [&](const fs::path& p) {
    const fs::path out = temp_dir() / "explain.json";
    const int rc = sh(DRIFTLAB_EXE, "explain '" + p.string() + "' --column gyro_x_dps --rate 100 --json --runs 20 --max-causes 3", out, err);
    INFO(slurp(err));
    REQUIRE((rc == 0 || rc == 3 || rc == 4));
    return nlohmann::json::parse(slurp(out));
  };
  const nlohmann::json base = explain(stretch);
  const nlohmann::json with = explain(added);
  // The untouched stretch's causes: the sensor's output filter (filtered_arw), which must stay, and no line at
  // the injected 0.3 Hz. (The line near 16-20 Hz that explain names when gm_rate stands for the filter is not
  // needed once the filter is a component.)
  INFO(base["causes"].dump());
  bool base_filter = false, base_at_injected = false;
  for (const auto& c : base["causes"]) {
    if (c["component"] == "filtered_arw") base_filter = true;
    if (c["component"] == "sinusoid") base_at_injected = std::fabs(c["params"]["f"].get<double>() - 0.3) <= 0.03;
  }
  CHECK(base_filter);
  CHECK(!base_at_injected);
  bool named = false, filter_kept = false;
  for (const auto& c : with["causes"]) {
    if (c["component"] == "sinusoid" && std::fabs(c["params"]["f"].get<double>() - 0.3) <= 0.03) {
      named = true;
      CHECK(c["params"]["A"].get<double>() == Approx(a_rad_s).epsilon(0.5));
    }
    if (c["component"] == "filtered_arw") filter_kept = true;
  }
  INFO(with["causes"].dump());
  CHECK(named);
  CHECK(filter_kept);

  // Nothing injected (a zero-amplitude sinusoid): the same causes, name for name and parameter for parameter.
  const fs::path zero = temp_dir() / "imu1x_zero.csv";
  REQUIRE(sh(DRIFTSIM_EXE, "inject '" + stretch.string() + "' --rate 100 --add sinusoid:A=0,f=1 --out '" + zero.string() + "'",
             temp_dir() / "stdout.txt", err) == 0);
  CHECK(explain(zero)["causes"] == base["causes"]);

  // A bias step down at 60 % of the stretch, z = 30: named bias_step at its time (within 5 % of T) with its
  // sign and its size within 50 %, and no other cause beyond the untouched stretch's; the untouched stretch
  // names no step.
  for (const auto& c : base["causes"]) CHECK(c["component"] != "bias_step");
  const fs::path stepped = temp_dir() / "imu1x_step.csv";
  REQUIRE(sh(DRIFTSIM_EXE, "inject '" + stretch.string() + "' --rate 100 --add bias_step:at=98.3 --z 30 --negative --seed 3 --out '" +
                               stepped.string() + "'", temp_dir() / "stdout.txt", err) == 0);
  std::ifstream hs(stepped);
  std::getline(hs, line);
  std::getline(hs, line);
  const std::size_t s_at = line.find("size=");
  REQUIRE(s_at != std::string::npos);
  const double size_rad_s = std::stod(line.substr(s_at + 5U)) * kPi / 180.0;
  const nlohmann::json st = explain(stepped);
  INFO(st["causes"].dump());
  bool step_named = false;
  for (const auto& c : st["causes"]) {
    // Nothing else new: the shift is not read as wander (flicker, a random walk) of the record's own.
    bool in_base = false;
    for (const auto& b : base["causes"]) in_base = in_base || b["component"] == c["component"];
    CHECK((in_base || c["component"] == "bias_step"));
    if (c["component"] != "bias_step") continue;
    step_named = true;
    CHECK(std::fabs(c["params"]["at"].get<double>() - 98.3) <= 0.05 * 163.84);
    CHECK(c["params"]["size"].get<double>() < 0.0);
    CHECK(std::fabs(c["params"]["size"].get<double>()) == Approx(std::fabs(size_rad_s)).epsilon(0.5));
  }
  CHECK(step_named);
}
