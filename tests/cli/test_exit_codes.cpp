// The exit-code table of docs/exit-codes.md, checked on the built binaries: every tool and every subcommand
// with a usage error, a data error, --help and --version, each against the code the table documents.
// A runner (or a command) that returned another code, printed to the wrong stream or aborted fails here.
#include <catch2/catch.hpp>
#include <string>

#include "tool_command.hpp"

#if !defined(DRIFTLAB_EXE) || !defined(DRIFTSIM_EXE) || !defined(DRIFTWATCH_EXE) || !defined(EXPECTED_VERSION)
#error "DRIFTLAB_EXE, DRIFTSIM_EXE, DRIFTWATCH_EXE and EXPECTED_VERSION must be defined"
#endif

namespace {

// The table of docs/exit-codes.md, written out here independently of host-sim/command.hpp.
constexpr int kOk = 0;
constexpr int kFailure = 1;
constexpr int kUsage = 2;
constexpr int kWarnings = 3;

using driftwatch::testing::Outcome;
// Any tool, stdin from /dev/null (no command here reads it).
struct Scratch : driftwatch::testing::Scratch {
  Scratch() : driftwatch::testing::Scratch("driftwatch_exit") {}
  Outcome run(const std::string& exe, const std::string& args) const { return run_tool(exe, args, "/dev/null"); }
};

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// An error: the documented code, nothing on stdout, one short message on stderr that names who speaks.
void check_error(const Outcome& o, int code, const std::string& who) {
  INFO("stdout: " << o.out);
  INFO("stderr: " << o.err);
  CHECK(o.code == code);
  CHECK(o.out.empty());
  CHECK(starts_with(o.err, who + ": "));
  CHECK(o.err.size() < 600U);
}

// --help: exit 0, the usage on stdout, nothing on stderr.
void check_help(const Outcome& o) {
  INFO("stdout: " << o.out);
  INFO("stderr: " << o.err);
  CHECK(o.code == kOk);
  CHECK(o.out.find("-") != std::string::npos);  // it lists options
  CHECK(o.err.empty());
}

// --version: exit 0, "<tool> <version>" on stdout, nothing on stderr.
void check_version(const Outcome& o, const std::string& tool) {
  INFO("stderr: " << o.err);
  CHECK(o.code == kOk);
  CHECK(o.out == tool + " " + EXPECTED_VERSION + "\n");
  CHECK(o.err.empty());
}

const char kGood[] = "1.0\n2.5\n-0.5\n3.0\n0.0\n1.5\n2.0\n-1.0\n0.5\n1.0\n";
const char kModel[] = R"({"arw":{"N":1e-4}})";

}  // namespace

TEST_CASE("exit codes: driftlab and driftsim without a command, an unknown one, --help, --version", "[cli][exit]") {
  Scratch s;
  for (const std::string& tool : {std::string("driftlab"), std::string("driftsim")}) {
    const std::string exe = tool == "driftlab" ? DRIFTLAB_EXE : DRIFTSIM_EXE;
    INFO(tool);
    const Outcome none = s.run(exe, "");
    CHECK(none.code == kUsage);
    CHECK(none.out.empty());
    check_error(s.run(exe, "no-such-command"), kUsage, tool);
    check_help(s.run(exe, "--help"));
    check_version(s.run(exe, "--version"), tool);
  }
}

TEST_CASE("exit codes: every driftlab command", "[cli][exit]") {
  Scratch s;
  const std::string good = s.file("good.txt", kGood);
  const std::string bad = s.file("bad.txt", "1.0\nabc\n2.0\n");
  const std::string model = s.file("model.json", kModel);
  struct Case {
    std::string command;
    std::string data_error_args;  // well-formed options, bad data
  };
  const Case cases[] = {
      {"sf", "'" + bad + "' --rate 10"},
      {"fit", "'" + bad + "' --rate 10 --unit rad/s"},
      {"explain", "'" + bad + "' --rate 10 --unit rad/s"},
      {"characterise", "'" + bad + "' --rate 10 --columns 0 --unit rad/s"},
      {"loop", "--model '" + s.missing() + "' --num 1 --den '1 1'"},
  };
  for (const Case& c : cases) {
    INFO("driftlab " << c.command);
    const std::string who = "driftlab " + c.command;
    const Outcome usage = s.run(DRIFTLAB_EXE, c.command + " --bogus-option");
    check_error(usage, kUsage, who);
    CHECK(usage.err.find("--help for usage") != std::string::npos);
    check_error(s.run(DRIFTLAB_EXE, c.command + " " + c.data_error_args), kFailure, who);
    check_help(s.run(DRIFTLAB_EXE, c.command + " --help"));
    check_version(s.run(DRIFTLAB_EXE, c.command + " --version"), "driftlab");
    check_version(s.run(DRIFTLAB_EXE, c.command + " '" + good + "' --version"), "driftlab");
  }
  // Results printed with warnings: a value whose sums are beyond double precision.
  const std::string huge = s.file("huge.txt", "0\n1e300\n0\n0\n0\n0\n0\n0\n");
  const Outcome w = s.run(DRIFTLAB_EXE, "sf '" + huge + "' --rate 10 --orders 1");
  INFO("stderr: " << w.err);
  CHECK(w.code == kWarnings);
  CHECK_FALSE(w.out.empty());
  // The same file with sane values: 0.
  CHECK(s.run(DRIFTLAB_EXE, "sf '" + good + "' --rate 10").code == kOk);
}

TEST_CASE("exit codes: every driftsim command", "[cli][exit]") {
  Scratch s;
  const std::string missing = s.missing();
  struct Case {
    std::string command;
    std::string usage_error_args;
    std::string data_error_args;  // well-formed options, a file that does not exist (read before any CAN use)
  };
  const Case cases[] = {
      {"generate", "--bogus-option 1", "--model '" + missing + "' --rate 100 --samples 10"},
      {"feed", "--bogus-option", "--model '" + missing + "' --samples 10 --iface dw-no-such-if --speed 0"},
      {"feed", "--model m.json", ""},  // neither --duration nor --samples
      {"replay", "--iface", "'" + missing + "' --iface dw-no-such-if --speed 0"},
  };
  for (const Case& c : cases) {
    INFO("driftsim " << c.command << " " << c.usage_error_args);
    const std::string who = "driftsim " + c.command;
    const Outcome usage = s.run(DRIFTSIM_EXE, c.command + " " + c.usage_error_args);
    check_error(usage, kUsage, who);
    CHECK(usage.err.find("--help for usage") != std::string::npos);
    if (!c.data_error_args.empty()) check_error(s.run(DRIFTSIM_EXE, c.command + " " + c.data_error_args), kFailure, who);
    check_help(s.run(DRIFTSIM_EXE, c.command + " --help"));
    check_version(s.run(DRIFTSIM_EXE, c.command + " --version"), "driftsim");
  }
}

TEST_CASE("exit codes: driftwatch", "[cli][exit]") {
  Scratch s;
  check_error(s.run(DRIFTWATCH_EXE, "--bogus-option"), kUsage, "driftwatch");
  check_error(s.run(DRIFTWATCH_EXE, ""), kUsage, "driftwatch");  // --config is required
  const Outcome data = s.run(DRIFTWATCH_EXE, "--config '" + s.missing() + "' --check-config");
  INFO("stderr: " << data.err);
  CHECK(data.code == kFailure);
  CHECK(data.out.empty());
  CHECK_FALSE(data.err.empty());
  check_help(s.run(DRIFTWATCH_EXE, "--help"));
  check_version(s.run(DRIFTWATCH_EXE, "--version"), "driftwatch");
  check_version(s.run(DRIFTWATCH_EXE, "--bogus-option --version"), "driftwatch");
}

TEST_CASE("driftwatch and driftsim feed/replay: the one parser's messages, in the host tools' format", "[cli][exit]") {
  // The daemon and the CAN senders parse with common/cli as driftlab does: the same message for the same
  // mistake, and "(TOOL --help for usage)" after it.
  Scratch s;
  const struct {
    const char* exe;
    std::string args;
    std::string who;
    std::string message;
  } cases[] = {
      {DRIFTWATCH_EXE, "--bogus", "driftwatch", "unknown option '--bogus'"},
      {DRIFTWATCH_EXE, "-c", "driftwatch", "--config needs a value"},
      {DRIFTWATCH_EXE, "-c a.ini --config=b.ini", "driftwatch", "--config given more than once"},
      {DRIFTWATCH_EXE, "--check-config=yes -c a.ini", "driftwatch", "--check-config takes no value"},
      {DRIFTWATCH_EXE, "a.ini", "driftwatch", "unexpected argument 'a.ini'"},
      {DRIFTWATCH_EXE, "--check-config", "driftwatch", "missing --config FILE"},
      {DRIFTSIM_EXE, "feed --model m.json --samples 10 --rate 5 --rate=6", "driftsim feed", "--rate given more than once"},
      {DRIFTSIM_EXE, "feed --model m.json --samples 0", "driftsim feed", "--samples expects an integer in 1.."},
      {DRIFTSIM_EXE, "feed --model m.json --samples 9 --axes 4", "driftsim feed", "--axes expects an integer in 1..3, got '4'"},
      {DRIFTSIM_EXE, "feed --model m.json --samples 9 --format xml", "driftsim feed", "--format expects native or ari, got 'xml'"},
      {DRIFTSIM_EXE, "feed --model m.json --samples 9 --speed 2 --realtime", "driftsim feed", "give either --speed X or --realtime"},
      {DRIFTSIM_EXE, "replay r.csv --rate abc", "driftsim replay", "--rate expects a positive finite number, got 'abc'"},
      {DRIFTSIM_EXE, "replay r.csv --quiet=1", "driftsim replay", "--quiet takes no value"},
      {DRIFTSIM_EXE, "replay a.csv b.csv", "driftsim replay", "more than one FILE ('a.csv' and 'b.csv')"},
      {DRIFTSIM_EXE, "replay r.csv --rate 1 --tau0 1", "driftsim replay", "give either --rate HZ or --tau0 S, not both"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const Outcome o = s.run(c.exe, c.args);
    check_error(o, kUsage, c.who);
    CHECK(o.err.find(c.who + ": " + c.message) == 0U);
    CHECK(o.err.find("(" + c.who + " --help for usage)") != std::string::npos);
  }
}
