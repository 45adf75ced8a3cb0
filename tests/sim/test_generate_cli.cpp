// driftsim generate, end to end: byte-identical output for a seed (golden hash), the same axis whatever
// --axes, CSV that round-trips to the library's samples, clear errors for bad model files and options.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "model/components.hpp"
#include "sim/synth.hpp"
#include "tool_command.hpp"

namespace {

namespace fs = std::filesystem;

using driftwatch::testing::slurp;

// This file's scratch directory, removed (with every file the runs wrote) when the test binary exits.
const driftwatch::testing::Scratch& scratch() {
  static const driftwatch::testing::Scratch s("driftsim_cli_test");
  return s;
}
fs::path temp_dir() { return scratch().dir(); }

std::string write_file(const std::string& name, const std::string& text) { return scratch().file(name, text); }

std::string read_file(const fs::path& p) { return slurp(p.string()); }

using Run = driftwatch::testing::Outcome;

Run run(const std::string& args) { return scratch().run_tool(DRIFTSIM_EXE, "generate " + args); }

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  return h;
}

std::vector<std::int32_t> i32(const std::string& s) {
  std::vector<std::int32_t> v(s.size() / 4U);
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::uint32_t u = 0;
    for (unsigned b = 0; b < 4U; ++b) u |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[4U * i + b])) << (8U * b);
    v[i] = static_cast<std::int32_t>(u);
  }
  return v;
}

const char kModel[] =
    R"({"bias":{"a1":1e-3},"arw":{"N":1e-4},"rrw":{"K":2e-6},"gm_angle":{"sigma":1e-5,"alpha":0.5},)"
    R"("bias_instability":{"B":3e-5},"white_angle":{"q":1e-6},"sinusoid":{"A":1e-4,"f":1.25}})";

}  // namespace

TEST_CASE("generate: same seed, same bytes; the golden hash of 2000 x 3 counts", "[sim][cli][golden]") {
  const std::string m = write_file("model.json", kModel);
  const std::string args = "--model '" + m + "' --rate 100 --samples 2000 --seed 42 --axes 3 --lsb 1e-7 --format i32le";
  const Run a = run(args);
  const Run b = run(args);
  REQUIRE(a.code == 0);
  REQUIRE(a.out.size() == 2000U * 3U * 4U);
  CHECK(a.out == b.out);
  // Golden: FNV-1a 64 of the 24000 bytes above, computed once on x86-64 when the CLI was written. It pins
  // the generators (see test_synth's golden), the per-axis seeding and the i32le layout (axes interleaved,
  // little-endian). Change only on purpose, with the reason in the commit message.
  CHECK(fnv1a(a.out) == 0x5B712BFD824EF7C6ULL);
  const Run c = run("--model '" + m + "' --rate 100 --samples 2000 --seed 43 --axes 3 --lsb 1e-7 --format i32le");
  CHECK(c.out != a.out);
}

TEST_CASE("generate: axis i does not depend on --axes", "[sim][cli][determinism]") {
  const std::string m = write_file("model.json", kModel);
  const Run one = run("--model '" + m + "' --rate 100 --samples 500 --seed 9 --axes 1 --lsb 1e-7 --format i32le");
  const Run three = run("--model '" + m + "' --rate 100 --samples 500 --seed 9 --axes 3 --lsb 1e-7 --format i32le");
  REQUIRE(one.code == 0);
  REQUIRE(three.code == 0);
  const auto v1 = i32(one.out);
  const auto v3 = i32(three.out);
  REQUIRE(v1.size() == 500U);
  REQUIRE(v3.size() == 1500U);
  for (std::size_t k = 0; k < 500U; ++k) {
    CAPTURE(k);
    REQUIRE(v1[k] == v3[3U * k]);
  }
}

TEST_CASE("generate: the CSV names rate, unit, seed and model, and its values are the library's", "[sim][cli]") {
  const std::string m = write_file("model_csv.json", R"({"arw":{"N":1e-4},"bias":{"a1":2e-3}})");
  const Run r = run("--model '" + m + "' --rate 200 --samples 300 --seed 5 --lsb 1e-6");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("rate_hz 200") != std::string::npos);
  CHECK(r.out.find("unit rad/s") != std::string::npos);
  CHECK(r.out.find("seed 5") != std::string::npos);
  CHECK(r.out.find("arw.N=1e-04 rad/s^0.5") != std::string::npos);
  driftwatch::model::Params p;
  p.set(driftwatch::model::Component::kArw, 1e-4);
  p.set(driftwatch::model::Component::kBias, 2e-3);
  driftwatch::sim::SensorEffects fx;
  fx.lsb_rad_s = 1e-6;
  driftwatch::sim::Synth s(p, 200.0, 5, fx);
  std::istringstream in(r.out);
  std::string line;
  std::size_t rows = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      CHECK(line == "rate");
      header = true;
      continue;
    }
    const driftwatch::sim::Sample x = s.next();
    // The CSV value is the exact decimal counts * 1e-6: parse it back to counts.
    const double v = std::stod(line);
    CAPTURE(rows, line);
    REQUIRE(std::llround(v / 1e-6) == x.counts);
    ++rows;
  }
  CHECK(rows == 300U);
}

TEST_CASE("generate: --duration rounds to whole samples; candump writes one frame per axis per sample", "[sim][cli]") {
  const std::string m = write_file("model_dur.json", R"({"arw":{"N":1e-4}})");
  const Run r = run("--model '" + m + "' --rate 50 --duration 2 --axes 2 --format candump");
  REQUIRE(r.code == 0);
  std::istringstream in(r.out);
  std::string line;
  std::size_t samples = 0;
  std::size_t info = 0;
  while (std::getline(in, line)) {
    CAPTURE(line);
    REQUIRE(line.size() > 20U);
    REQUIRE(line[0] == '(');
    REQUIRE(line.find(" vcan0 ") != std::string::npos);
    // IDs: priority 3 / 6, PGN 0xFF10 + axis, 0xFF18, source address 0xE2, then '#'.
    if (line.find("FF10E2#") != std::string::npos || line.find("FF11E2#") != std::string::npos) ++samples;
    if (line.find("FF18E2#") != std::string::npos) ++info;
  }
  CHECK(samples == 100U * 2U);
  CHECK(info == 1U);  // sensor info every 100 samples, from sample 0
}

TEST_CASE("generate: bad model files and options give one clear message and a non-zero exit", "[sim][cli][errors]") {
  // The messages come from host-sim/modelio (what and where); the test pins the parts a user needs: the
  // file, the component.parameter and the reason.
  struct Bad {
    const char* json;
    const char* expect;
    const char* expect2;
  };
  const Bad bad[] = {
      {R"({"arw":{"N":-1e-4}})", "arw.N", "must be >= 0"},
      {R"({"arww":{"N":1e-4}})", "unknown component", "arww"},
      {R"({"gm_angle":{"sigma":1e-4}})", "gm_angle", "alpha"},
      {R"({"arw":{"N":"1e-4"}})", "arw.N", "expected a number"},
      {R"({"arw":{"N":1e-4,"K":1}})", "arw", "unknown parameter"},
      {R"({"arw":{"N":{"value":1e-4,"unit":"deg/h"}}})", "arw.N", "rad/s^0.5"},
      {R"({"arw":{"N":1e-4})", "JSON", ""},
      {R"([1,2])", "object", ""},
      {R"({})", "no components", ""},
      {R"({"gm_rate":{"sigma":1e-4,"beta":0}})", "gm_rate", "beta: must be > 0"},
  };
  int i = 0;
  for (const Bad& b : bad) {
    const std::string m = write_file("bad" + std::to_string(i++) + ".json", b.json);
    const Run r = run("--model '" + m + "' --rate 100 --samples 10");
    CAPTURE(b.json, r.err);
    CHECK(r.code == 1);
    CHECK(r.err.find(b.expect) != std::string::npos);
    CHECK(r.err.find(b.expect2) != std::string::npos);
    CHECK(r.err.find(m) != std::string::npos);  // names the file
    CHECK(r.out.empty());
  }
  const std::string good = write_file("good.json", R"({"arw":{"N":1e-4}})");
  const struct {
    std::string args;
    const char* expect;
  } opts[] = {
      {"--model '" + good + "' --samples 10", "missing --rate"},
      {"--model '" + good + "' --rate 100", "exactly one of --duration S and --samples N"},
      {"--model '" + good + "' --rate -5 --samples 10", "--rate must be > 0"},
      {"--model '" + good + "' --rate 100 --samples 10 --format i32le", "--format i32le needs --lsb"},
      {"--model '" + good + "' --rate 100 --samples 10 --format xml", "--format expects csv, i32le or candump"},
      {"--model '" + good + "' --rate 100 --samples 10 --axes 4", "--axes must be 1, 2 or 3"},
      {"--model '" + good + "' --rate 100 --samples 10 --bogus 1", "unknown option '--bogus'"},
      {"--model '" + good + "' --rate 100 --samples 10 --temperature ambient=3", "--temperature needs coeff"},
  };
  for (const auto& o : opts) {
    const Run r = run(o.args);
    CAPTURE(o.args, r.err);
    CHECK(r.code == 2);
    CHECK(r.err.find(o.expect) != std::string::npos);
  }
  const Run missing = run("--model /nonexistent/model.json --rate 100 --samples 10");
  CHECK(missing.code == 1);
  CHECK(missing.err.find("/nonexistent/model.json") != std::string::npos);
}

TEST_CASE("generate: a fit --json shaped model (params with value) reads like the plain shape", "[sim][cli]") {
  const std::string plain = write_file("plain.json", R"({"arw":{"N":1e-4},"rrw":{"K":2e-6}})");
  const std::string fit = write_file(
      "fit.json", R"({"params":{"arw":{"N":{"value":1e-4,"unit":"rad/s^0.5"}},"rrw":{"K":{"value":2e-6}}},"fit":{"ok":true}})");
  const Run a = run("--model '" + plain + "' --rate 100 --samples 200 --lsb 1e-8 --format i32le");
  const Run b = run("--model '" + fit + "' --rate 100 --samples 200 --lsb 1e-8 --format i32le");
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  CHECK(a.out == b.out);
}

TEST_CASE("generate: driftlab sf reads the CSV as it is, exactly", "[sim][cli]") {
  // 3 axes, a temperature column, LSB 1e-7: driftlab sf on column rate_y must see the library's counts
  // exactly, so its D^2 at m = 1 equals sum (c_{k+1} - c_k)^2 / count * (lsb tau0)^2 from the counts.
  const std::string m = write_file("model_sf.json", R"({"arw":{"N":1e-4},"bias":{"a1":1e-3}})");
  const std::string csv = (temp_dir() / "sf.csv").string();
  const Run g = run("--model '" + m + "' --rate 100 --samples 4000 --seed 12 --axes 3 --lsb 1e-7 "
                    "--temperature coeff=1e-6,start=20 --out '" + csv + "'");
  REQUIRE(g.code == 0);
  const std::string out_path = (temp_dir() / "sf.json").string();
  const std::string cmd = driftwatch::testing::tool_command(DRIFTLAB_EXE) + " sf '" + csv + "' --column rate_y --rate 100 --orders 2 --taus 1 >'" +
                          out_path + "' 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string js = read_file(out_path);
  const std::size_t est = js.find("\"estimates\"");  // the first estimate after the units block
  REQUIRE(est != std::string::npos);
  const std::size_t at = js.find("\"sf\":", est);
  REQUIRE(at != std::string::npos);
  const double sf = std::stod(js.substr(at + 5));

  driftwatch::model::Params p;
  p.set(driftwatch::model::Component::kArw, 1e-4);
  p.set(driftwatch::model::Component::kBias, 1e-3);
  driftwatch::sim::SensorEffects fx;
  fx.lsb_rad_s = 1e-7;
  fx.temperature.enabled = true;
  fx.temperature.bias_coeff_rad_s_per_c = 1e-6;
  fx.temperature.start_c = 20.0;
  driftwatch::sim::Synth y(p, 100.0, 12, fx, {}, 1);  // axis 1 = rate_y
  std::vector<std::int64_t> c(4000);
  for (auto& v : c) v = y.next().counts;
  long double sum = 0.0L;
  std::size_t n = 0;
  // Points x_0 = 0, x_k = sum c: the second difference at m = 1 is c_{k+2} - c_{k+1}, k = 0..n-2.
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    const long double d = static_cast<long double>(c[k + 1] - c[k]);
    sum += d * d;
    ++n;
  }
  const double expect = static_cast<double>(sum / static_cast<long double>(n)) * (1e-7 * 0.01) * (1e-7 * 0.01);
  CAPTURE(sf, expect);
  CHECK(sf == Approx(expect).epsilon(1e-12));
}
namespace {
// Runs a shell command line; returns the exit status, stdout and stderr. The command's own redirections
// (e.g. "> /dev/full") win over the capture, as it runs in a subshell.
Run shell(const std::string& cmd) { return scratch().run_shell("(" + cmd + ")"); }

// Files in the test directory whose name starts with `prefix` (the output and any temporary beside it).
std::vector<std::string> files_starting(const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(temp_dir())) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0) out.push_back(name);
  }
  return out;
}
}  // namespace

TEST_CASE("generate: a failed write leaves no file, not a CSV cut mid-number, and exits 1", "[sim][cli][output]") {
  const std::string m = write_file("w.json", R"({"arw":{"N":1e-4}})");
  const std::string gen = driftwatch::testing::tool_command(DRIFTSIM_EXE) + " generate --model '" + m + "' --rate 100 ";
  // A file size limit of 8 blocks makes write() fail with EFBIG partway, as a full disk fails with ENOSPC
  // (SIGXFSZ ignored so that the error reaches the program).
  const std::string out = (temp_dir() / "cut.csv").string();
  const Run big = shell("(trap '' XFSZ; ulimit -f 8; exec " + gen + "--samples 100000 --out '" + out + "')");
  CAPTURE(big.err);
  CHECK(big.code == 1);
  CHECK(big.err.find(out + ": write failed: File too large") != std::string::npos);
  CHECK(files_starting("cut.csv").empty());  // neither the file nor its temporary
  // Under the limit the same command writes the whole file under its name, and nothing else.
  const Run small = shell("(trap '' XFSZ; ulimit -f 8; exec " + gen + "--samples 100 --out '" + out + "')");
  CHECK(small.code == 0);
  CHECK(files_starting("cut.csv") == std::vector<std::string>{"cut.csv"});
  CHECK(read_file(out).find("rate\n") != std::string::npos);
  // A device that fails and a full standard output.
  const Run dev = shell(gen + "--samples 10 --out /dev/full");
  CHECK(dev.code == 1);
  CHECK(dev.err.find("/dev/full: write failed: No space left on device") != std::string::npos);
  const Run so = shell(gen + "--samples 10 > /dev/full");
  CHECK(so.code == 1);
  CHECK(so.err.find("<stdout>: write failed: No space left on device") != std::string::npos);
}

TEST_CASE("generate: the sample cap, out-of-range parameters, duplicate keys and repeated options", "[sim][cli][errors]") {
  const std::string good = write_file("cap.json", R"({"arw":{"N":1e-4}})");
  // --out /dev/full: were a count above the cap accepted, the run would stop at the first write (exit 1)
  // instead of filling the disk.
  const Run over = run("--model '" + good + "' --rate 100 --samples 10000000001 --out /dev/full");
  CHECK(over.code == 2);
  CHECK(over.err.find("--samples must be 1..10000000000") != std::string::npos);
  const Run wrap = run("--model '" + good + "' --rate 100 --samples 18446744073709551615 --out /dev/full");
  CHECK(wrap.code == 2);
  const Run dur = run("--model '" + good + "' --rate 1000 --duration 1e8 --out /dev/full");
  CHECK(dur.code == 2);
  CHECK(dur.err.find("is not 1..10000000000 samples") != std::string::npos);
  const Run at_cap = run("--model '" + good + "' --rate 100 --samples 10000000000 --out /dev/full");
  CHECK(at_cap.code == 1);  // accepted, then stopped by the failing device at once
  const Run huge = run("--model '" + write_file("huge.json", R"({"arw":{"N":1e308}})") + "' --rate 100 --samples 10");
  CHECK(huge.code == 1);
  CHECK(huge.err.find("arw.N = 1e+308 is out of range") != std::string::npos);
  CHECK(huge.out.empty());
  const Run dup = run("--model '" + write_file("dup.json", R"({"arw":{"N":1e-4},"arw":{"N":2e-4}})") + "' --rate 100 --samples 10");
  CHECK(dup.code == 1);
  CHECK(dup.err.find("key \"arw\" appears twice in the top level") != std::string::npos);
  const Run dupp = run("--model '" + write_file("dupp.json", R"({"gm_angle":{"sigma":1e-4,"alpha":1,"sigma":2e-4}})") +
                       "' --rate 100 --samples 10");
  CHECK(dupp.code == 1);
  CHECK(dupp.err.find("key \"sigma\" appears twice in \"gm_angle\"") != std::string::npos);
  const Run rep = run("--model '" + good + "' --rate 100 --rate 200 --samples 10");
  CHECK(rep.code == 2);
  CHECK(rep.err.find("--rate given more than once") != std::string::npos);
}

TEST_CASE("loop and fit: an overflowing model and a noise-free record are errors, not inf or a made-up ARW", "[sim][cli][range]") {
  const std::string lab = driftwatch::testing::tool_command(DRIFTLAB_EXE);
  const std::string huge = write_file("loop_huge.json", R"({"arw":{"N":1e308}})");
  const Run inf = shell(lab + " loop --model '" + huge + "' --num '1 0' --den '1 1' --json > /dev/null");
  CHECK(inf.code == 1);
  CHECK(inf.err.find("not a finite number") != std::string::npos);
  const std::string fine = write_file("loop_ok.json", R"({"arw":{"N":1e-4}})");
  CHECK(shell(lab + " loop --model '" + fine + "' --num '1 0' --den '1 1' --json > /dev/null").code == 0);
  const Run full = shell(lab + " loop --model '" + fine + "' --num '1 0' --den '1 1' > /dev/full");
  CHECK(full.code == 1);
  CHECK(full.err.find("<stdout>: write failed") != std::string::npos);
  // A constant rate (a stuck sensor): zero-variance increments, nothing to fit.
  std::string flat;
  for (int k = 0; k < 4000; ++k) flat += "0.25\n";
  const std::string c = write_file("flat.csv", flat);
  const Run nf = shell(lab + " fit '" + c + "' --rate 100 --unit rad/s > /dev/null");
  CHECK(nf.code == 1);
  CHECK(nf.err.find("no noise: every sample is the same rate") != std::string::npos);
  // The same record with noise fits (the check is not refusing everything): generate, then fit --json.
  const std::string noisy = (temp_dir() / "noisy.csv").string();
  REQUIRE(shell(driftwatch::testing::tool_command(DRIFTSIM_EXE) + " generate --model '" + fine +
                "' --rate 100 --samples 4000 --out '" + noisy + "'").code == 0);
  const Run fj = shell(lab + " fit '" + noisy + "' --rate 100 --unit rad/s --json > /dev/full");
  CHECK(fj.code == 1);
  CHECK(fj.err.find("<stdout>: write failed") != std::string::npos);
}
