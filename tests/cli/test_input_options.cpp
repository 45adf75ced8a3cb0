// The host tools' shared input-option parser (host-sim/io/input_options.hpp), which driftlab sf, fit and
// explain use: every option's value, both spellings (--opt value, --opt=value), the command's own options in
// order, and each error naming the option and the offending text. Unit tests of the library (no binary).
#include <catch2/catch.hpp>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "io/input_options.hpp"

using driftwatch::io::CommandOption;
using driftwatch::io::InputOptions;
using driftwatch::io::InputOptionSet;
using driftwatch::io::TauLadder;
using driftwatch::io::UsageError;

namespace {

struct Seen {
  std::vector<std::pair<std::string, std::string>> calls;
};

InputOptions parse(std::initializer_list<const char*> args, const InputOptionSet& set = {}, Seen* seen = nullptr) {
  std::vector<const char*> argv = {"cmd"};
  argv.insert(argv.end(), args.begin(), args.end());
  const std::vector<CommandOption> own = {{"--json", false}, {"--model", true}};
  return driftwatch::io::parse_input_options(static_cast<int>(argv.size()), argv.data(), set, own,
                                             [&](const std::string& a, const std::string& v) {
                                               if (a == "--model" && v == "bad") throw UsageError("--model: bad");
                                               if (seen != nullptr) seen->calls.emplace_back(a, v);
                                             });
}

// The message of the UsageError the arguments raise ("<none>" if they parse).
std::string error_of(std::initializer_list<const char*> args, const InputOptionSet& set = {}) {
  try {
    parse(args, set);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "<none>";
}

}  // namespace

TEST_CASE("input options: every shared option and the command's own, in both spellings") {
  Seen seen;
  const InputOptions o = parse({"rec.csv", "--column", "gyro_z", "--kind=angle", "--tau0", "0.01", "--unit", "deg",
                                "--orders", "3,1,3", "--taus=1,2,8", "--overlap", "16", "--json", "--model=all"},
                               {}, &seen);
  CHECK(o.input == "rec.csv");
  CHECK(o.column == "gyro_z");
  CHECK_FALSE(o.rate_kind);
  CHECK(o.tau0_s == 0.01);
  CHECK(o.unit == "deg");
  CHECK(o.orders == std::vector<unsigned>{1U, 3U});  // sorted, repeats removed
  CHECK(o.ladder == TauLadder::kList);
  CHECK(o.m_list == std::vector<std::uint32_t>{1U, 2U, 8U});
  CHECK(o.overlap_p == 16U);
  CHECK_FALSE(o.binary);
  REQUIRE(seen.calls.size() == 2U);
  CHECK(seen.calls[0] == std::make_pair(std::string("--json"), std::string()));
  CHECK(seen.calls[1] == std::make_pair(std::string("--model"), std::string("all")));

  const InputOptions b = parse({"--rate", "200", "-", "--binary", "i32le", "--lsb", "0.5", "--taus", "decade"});
  CHECK(b.input == "-");  // standard input
  CHECK(b.tau0_s == Approx(0.005));
  CHECK(b.binary);
  CHECK(b.lsb == 0.5);
  CHECK(b.ladder == TauLadder::kDecade);
  CHECK(b.rate_kind);
  CHECK(b.unit.empty());  // not given: the command's default
  CHECK(b.orders == std::vector<unsigned>{1U, 2U, 3U});
  CHECK(parse({"x", "--rate", "1", "--taus", "all", "--overlap", "full"}).ladder == TauLadder::kAll);
}

TEST_CASE("input options: help, unknown options, missing values, flags with values") {
  CHECK(error_of({"-h"}).empty());
  CHECK(error_of({"x", "--rate", "1", "--help"}).empty());
  CHECK(error_of({"x", "--rate", "1", "--bogus", "3"}) == "unknown option '--bogus'");
  CHECK(error_of({"x", "--rate", "1", "-q"}) == "unknown option '-q'");
  CHECK(error_of({"x", "--rate"}) == "--rate needs a value");
  CHECK(error_of({"x", "--rate", "1", "--model"}) == "--model needs a value");
  for (const char* opt : {"--column", "--kind", "--tau0", "--unit", "--orders", "--taus", "--overlap", "--binary", "--lsb"}) {
    CAPTURE(opt);
    CHECK(error_of({"x", "--rate", "1", opt}) == std::string(opt) + " needs a value");
  }
  CHECK(error_of({"x", "--rate", "1", "--json=yes"}) == "--json takes no value");
  CHECK(error_of({"x", "--rate", "1", "--model", "bad"}) == "--model: bad");  // the command's own check
}

TEST_CASE("input options: INPUT and the sample period") {
  CHECK(error_of({"--rate", "1"}) == "missing INPUT (a file name, or - for standard input)");
  CHECK(error_of({"a", "b", "--rate", "1"}) == "more than one INPUT ('a' and 'b')");
  CHECK(error_of({"x"}) == "missing --rate HZ or --tau0 S (the sample period)");
  CHECK(error_of({"x", "--rate", "1", "--tau0", "1"}) == "give either --rate HZ or --tau0 S, not both");
}

TEST_CASE("input options: bad numbers and values name the option and the text") {
  for (const char* v : {"0", "-1", "abc", "1x", "", "inf", "nan", "1e999"}) {
    CAPTURE(v);
    CHECK(error_of({"x", "--rate", v}) == std::string("--rate expects a positive finite number, got '") + v + "'");
    CHECK(error_of({"x", "--tau0", v}) == std::string("--tau0 expects a positive finite number, got '") + v + "'");
  }
  CHECK(error_of({"x", "--rate", "1", "--orders", "5"}) == "--orders expects an integer in 1..4, got '5'");
  CHECK(error_of({"x", "--rate", "1", "--orders", "1,x"}) == "--orders expects a positive integer, got 'x'");
  CHECK(error_of({"x", "--rate", "1", "--orders", "0"}) == "--orders expects an integer in 1..4, got '0'");
  CHECK(error_of({"x", "--rate", "1", "--taus", "weekly"}) ==
        "--taus expects octave, decade, all or a comma-separated list of m >= 1, got 'weekly'");
  CHECK(error_of({"x", "--rate", "1", "--taus", "0,2"}) == "--taus expects an integer in 1..4294967295, got '0'");
  CHECK(error_of({"x", "--rate", "1", "--overlap", "0"}) == "--overlap expects an integer in 1..4294967295, got '0'");
  CHECK(error_of({"x", "--rate", "1", "--kind", "phase"}) == "--kind expects rate or angle, got 'phase'");
  CHECK(error_of({"x", "--rate", "1", "--unit", ""}) == "--unit expects a unit name");
  CHECK(error_of({"x", "--rate", "1", "--binary", "f32", "--lsb", "1"}) == "--binary supports only i32le, got 'f32'");
  CHECK(error_of({"x", "--rate", "1", "--lsb", "-2", "--binary", "i32le"}) ==
        "--lsb expects a positive finite number, got '-2'");
}

TEST_CASE("input options: binary input needs --lsb and has one column") {
  CHECK(error_of({"x", "--rate", "1", "--binary", "i32le"}) == "--binary i32le needs --lsb VALUE (input unit per count)");
  CHECK(error_of({"x", "--rate", "1", "--lsb", "0.1"}) ==
        "--lsb applies to --binary input only (text input chooses its LSB)");
  CHECK(error_of({"x", "--rate", "1", "--binary", "i32le", "--lsb", "1", "--column", "a"}) ==
        "--column does not apply to --binary input (one column)");
}

TEST_CASE("input options: a command without the estimator groups refuses them by name") {
  InputOptionSet rate_only;
  rate_only.kind = rate_only.orders = rate_only.taus = rate_only.overlap = rate_only.binary = false;
  CHECK(parse({"x", "--rate", "1", "--unit", "deg/s", "--column", "2"}, rate_only).column == "2");
  for (const char* opt : {"--kind", "--orders", "--taus", "--overlap", "--binary", "--lsb"}) {
    CAPTURE(opt);
    CHECK(error_of({"x", "--rate", "1", opt, "1"}, rate_only) == std::string(opt) + " does not apply to this command");
  }
}
