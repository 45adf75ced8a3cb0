// The shared input options (io/input_options.hpp) on every command that reads a recording: driftlab explain
// reads angle samples (--kind angle) and raw counts (--binary i32le) like sf and fit do, with the same result
// as for the rate record they come from, and refuses the estimator's options (--orders, --taus, --overlap)
// with its reason. driftsim replay says why driftlab's input kinds do not apply to it.
#include <catch2/catch.hpp>
#include <cstdint>
#include <sstream>
#include <string>

#include "tool_command.hpp"

#if !defined(DRIFTLAB_EXE) || !defined(DRIFTSIM_EXE)
#error "DRIFTLAB_EXE and DRIFTSIM_EXE must be defined"
#endif

namespace {

using driftwatch::testing::Outcome;
using driftwatch::testing::Scratch;
using driftwatch::testing::tool_command;

// Rate counts (LCG, a white rate around a bias), n of them.
std::vector<std::int64_t> rate_counts(std::size_t n) {
  std::vector<std::int64_t> c;
  std::uint64_t x = 99;
  for (std::size_t i = 0; i < n; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    c.push_back(static_cast<std::int64_t>((x >> 40U) % 201U) - 90);
  }
  return c;
}

// count * 10^-digits as exact decimal text (no floating point on the way).
std::string decimal(std::int64_t count, int digits) {
  const bool neg = count < 0;
  std::string s = std::to_string(neg ? -count : count);
  while (s.size() <= static_cast<std::size_t>(digits)) s.insert(s.begin(), '0');
  s.insert(s.size() - static_cast<std::size_t>(digits), 1, '.');
  return neg ? "-" + s : s;
}

// The output without the lines that name the input (its file and column), which differ on purpose.
std::string without_input_names(const std::string& json) {
  std::istringstream in(json);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.find("\"input\":") == std::string::npos && line.find("\"column\":") == std::string::npos) out += line + "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("explain: --kind angle and --binary i32le give the rate record's result", "[cli][explain]") {
  // Rates of 0.01 deg/s per count at tau0 = 0.01 s; the angle is their running sum times tau0, exactly
  // 0.0001 deg per count, starting at 0 (one sample more than the rates).
  const Scratch s("driftlab_shared_inputs");
  const std::vector<std::int64_t> c = rate_counts(3000);
  std::string rate_csv, angle_csv = "0.0000\n", bin;
  std::int64_t angle = 0;
  for (const std::int64_t k : c) {
    rate_csv += decimal(k, 2) + "\n";
    angle += k;
    angle_csv += decimal(angle, 4) + "\n";
    const auto u = static_cast<std::uint32_t>(static_cast<std::int32_t>(k));
    for (unsigned b = 0; b < 4U; ++b) bin.push_back(static_cast<char>((u >> (8U * b)) & 0xFFU));
  }
  const std::string common = " --rate 100 --runs 10 --max-causes 1 --json";
  const Outcome rate = s.run_tool(DRIFTLAB_EXE, "explain '" + s.file("rate.csv", rate_csv) + "' --unit deg/s" + common);
  const Outcome ang =
      s.run_tool(DRIFTLAB_EXE, "explain '" + s.file("angle.csv", angle_csv) + "' --kind angle --unit deg" + common);
  const Outcome raw = s.run_tool(DRIFTLAB_EXE, "explain '" + s.file("rate.i32", bin) +
                                                   "' --binary i32le --lsb 0.01 --unit deg/s" + common);
  INFO("rate stderr: " << rate.err << "angle stderr: " << ang.err << "binary stderr: " << raw.err);
  REQUIRE(rate.out.size() > 100U);  // a result was printed (its code is the fit's verdict, 0, 3 or 4)
  CHECK(ang.code == rate.code);
  CHECK(raw.code == rate.code);
  CHECK(without_input_names(ang.out) == without_input_names(rate.out));
  CHECK(without_input_names(raw.out) == without_input_names(rate.out));
  CHECK(ang.err.find("in deg/s") != std::string::npos);  // the angle unit per second
}

TEST_CASE("explain refuses the estimator's options and says why; replay says why the input kinds do not apply",
          "[cli][explain]") {
  const Scratch s("driftlab_shared_inputs");
  const std::string f = s.file("r.csv", "1\n2\n3\n4\n");
  for (const char* opt : {"--orders 2", "--taus decade", "--overlap 2"}) {
    CAPTURE(opt);
    const Outcome o = s.run_tool(DRIFTLAB_EXE, "explain '" + f + "' --rate 1 --unit rad/s " + opt);
    CHECK(o.code == 2);
    CHECK(o.out.empty());
    CHECK(o.err.find("does not apply to this command (explain estimates D^1..D^3 at its own taus") != std::string::npos);
  }
  for (const char* opt : {"--kind angle", "--binary i32le", "--orders 2"}) {
    CAPTURE(opt);
    const Outcome o = s.run_tool(DRIFTSIM_EXE, "replay '" + f + "' --rate 1 " + opt);
    CHECK(o.code == 2);
    CHECK(o.err.find("does not apply to driftsim replay (it sends text rate columns as rate frames") != std::string::npos);
  }
  // The unit of replay comes from the unit table: a unit of angle is refused before anything is sent.
  const Outcome deg = s.run_tool(DRIFTSIM_EXE, "replay '" + f + "' --rate 1 --unit deg");
  CHECK(deg.code == 2);
  CHECK(deg.err.find("--unit deg is a unit of angle") != std::string::npos);
}
