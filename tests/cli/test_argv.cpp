// The one command-line parser (common/cli/argv.hpp) and its value parsers (common/cli/value.hpp): both
// spellings of a value, flags, positionals and "--", aliases, repeatable options, and every error form with
// its exact message as argv.hpp documents it. Unit tests of the library (no binary).
#include <catch2/catch.hpp>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "cli/argv.hpp"
#include "cli/value.hpp"

using driftwatch::cli::Option;
using driftwatch::cli::UsageError;
using driftwatch::cli::VersionRequest;

namespace {

// What a parse saw, in order: "name=value" for options, "@arg" for positionals.
struct Log {
  std::vector<std::string> events;
};

// A command with --rate VALUE, the flag --json, --column (repeatable), --config (alias -c) and positionals
// (unless `positionals` is false).
void parse(std::initializer_list<const char*> args, Log& log, bool positionals = true) {
  std::vector<const char*> argv = {"cmd"};
  argv.insert(argv.end(), args.begin(), args.end());
  auto record = [&log](const char* name) { return [&log, name](const std::string& v) { log.events.push_back(std::string(name) + "=" + v); }; };
  Option column = driftwatch::cli::value_option("--column", record("--column"));
  column.repeatable = true;
  Option config = driftwatch::cli::value_option("--config", record("--config"));
  config.alias = "-c";
  const std::vector<Option> table = {driftwatch::cli::value_option("--rate", record("--rate")),
                                     driftwatch::cli::flag_option("--json", [&log] { log.events.push_back("--json"); }),
                                     column, config};
  driftwatch::cli::PositionalHandler pos;
  if (positionals) pos = [&log](const std::string& a) { log.events.push_back("@" + a); };
  driftwatch::cli::parse(static_cast<int>(argv.size()), argv.data(), table, pos);
}

std::vector<std::string> events(std::initializer_list<const char*> args) {
  Log log;
  parse(args, log);
  return log.events;
}

// The message of the UsageError the arguments raise ("<none>" if they parse, "<version>" for --version).
std::string error_of(std::initializer_list<const char*> args, bool positionals = true) {
  Log log;
  try {
    parse(args, log, positionals);
  } catch (const UsageError& e) {
    return e.what();
  } catch (const VersionRequest&) {
    return "<version>";
  }
  return "<none>";
}

}  // namespace

TEST_CASE("argv: values in both spellings, flags and positionals in command-line order") {
  using V = std::vector<std::string>;
  CHECK(events({"in.csv", "--rate", "100", "--json"}) == V{"@in.csv", "--rate=100", "--json"});
  CHECK(events({"--rate=100", "-", "--config", "a.ini"}) == V{"--rate=100", "@-", "--config=a.ini"});
  CHECK(events({"--rate=", "x"}) == V{"--rate=", "@x"});              // an empty inline value is a value
  CHECK(events({"--rate", "-5"}) == V{"--rate=-5"});                  // a value may start with '-'
  CHECK(events({"--rate=a=b"}) == V{"--rate=a=b"});                   // only the first '=' splits
  CHECK(events({"-c", "d.ini"}) == V{"--config=d.ini"});              // the alias is the option
  CHECK(events({"--column", "x", "--column=y"}) == V{"--column=x", "--column=y"});  // repeatable
  CHECK(events({"--", "--rate", "-q"}) == V{"@--rate", "@-q"});       // after "--" only positionals
  CHECK(events({""}) == V{"@"});
  CHECK(events({}).empty());
}

TEST_CASE("argv: -h and --help ask for the usage, --version for the version, wherever it stands") {
  CHECK(error_of({"-h"}) == "");
  CHECK(error_of({"in.csv", "--help", "--bogus"}) == "");
  CHECK(error_of({"--bogus", "--help"}) == "unknown option '--bogus'");  // left to right
  CHECK(error_of({"--version"}) == "<version>");
  CHECK(error_of({"--bogus", "--rate", "--version"}) == "<version>");     // before any other check
  CHECK(error_of({"--", "--version"}) == "<none>");                       // after "--" a positional
}

TEST_CASE("argv: each error form and its message") {
  CHECK(error_of({"--bogus"}) == "unknown option '--bogus'");
  CHECK(error_of({"--bogus=1"}) == "unknown option '--bogus'");
  CHECK(error_of({"-q"}) == "unknown option '-q'");
  CHECK(error_of({"-5"}) == "unknown option '-5'");
  CHECK(error_of({"--r\x1b[2J"}) == "unknown option '--r\\x1b[2J'");  // printable(): no escape reaches a terminal
  CHECK(error_of({"--rate"}) == "--rate needs a value");
  CHECK(error_of({"-c"}) == "--config needs a value");
  CHECK(error_of({"--json=yes"}) == "--json takes no value");
  CHECK(error_of({"--rate", "1", "--rate", "2"}) == "--rate given more than once");
  CHECK(error_of({"--rate", "1", "--rate=1"}) == "--rate given more than once");  // even with the same value
  CHECK(error_of({"-c", "a", "--config", "b"}) == "--config given more than once");
  CHECK(error_of({"--json", "--json"}) == "--json given more than once");
  CHECK(error_of({"x"}, false) == "unexpected argument 'x'");
  CHECK(error_of({"-"}, false) == "unexpected argument '-'");
}

TEST_CASE("argv: a handler's own error passes through unchanged") {
  const std::vector<Option> table = {driftwatch::cli::value_option(
      "--rate", [](const std::string& v) { driftwatch::cli::parse_positive("--rate", v); })};
  const char* argv[] = {"cmd", "--rate", "abc"};
  CHECK_THROWS_WITH(driftwatch::cli::parse(3, argv, table), "--rate expects a positive finite number, got 'abc'");
}

TEST_CASE("value parsers: accepted and refused texts, with their messages") {
  using namespace driftwatch::cli;
  CHECK(parse_finite("--x", "-2.5e3") == -2500.0);
  CHECK(parse_positive("--x", "0.125") == 0.125);
  CHECK(parse_non_negative("--x", "0") == 0.0);
  CHECK(parse_unsigned("--x", "0") == 0U);
  CHECK(parse_unsigned("--x", "18446744073709551615") == UINT64_MAX);
  CHECK(parse_count("--x", "7", 7) == 7U);
  CHECK(parse_choice("--f", "ari", {"native", "ari"}) == "ari");
  for (const char* bad : {"", "abc", "1x", " 1", "+1", "inf", "nan", "1e999"}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(parse_finite("--x", bad), std::string("--x expects a finite number, got '") + bad + "'");
    CHECK_THROWS_WITH(parse_positive("--x", bad), std::string("--x expects a positive finite number, got '") + bad + "'");
  }
  CHECK_THROWS_WITH(parse_positive("--x", "0"), "--x expects a positive finite number, got '0'");
  CHECK_THROWS_WITH(parse_positive("--x", "-1"), "--x expects a positive finite number, got '-1'");
  CHECK_THROWS_WITH(parse_non_negative("--x", "-0.5"), "--x expects a finite number >= 0, got '-0.5'");
  CHECK_THROWS_WITH(parse_unsigned("--x", "-1"), "--x expects an unsigned integer, got '-1'");
  CHECK_THROWS_WITH(parse_unsigned("--x", "18446744073709551616"), "--x expects an unsigned integer, got '18446744073709551616'");
  CHECK_THROWS_WITH(parse_count("--x", "1.5", 9), "--x expects a positive integer, got '1.5'");
  CHECK_THROWS_WITH(parse_count("--x", "", 9), "--x expects a positive integer, got ''");
  CHECK_THROWS_WITH(parse_count("--x", "0", 9), "--x expects an integer in 1..9, got '0'");
  CHECK_THROWS_WITH(parse_count("--x", "10", 9), "--x expects an integer in 1..9, got '10'");
  CHECK_THROWS_WITH(parse_count("--x", "99999999999999999999", 9), "--x expects an integer in 1..9, got '99999999999999999999'");
  CHECK_THROWS_WITH(parse_choice("--f", "xml", {"csv", "i32le", "candump"}), "--f expects csv, i32le or candump, got 'xml'");
  CHECK_THROWS_WITH(parse_choice("--k", "phase", {"rate", "angle"}), "--k expects rate or angle, got 'phase'");
  CHECK(split_list("a,b,,c") == std::vector<std::string>{"a", "b", "", "c"});
  CHECK(split_list("") == std::vector<std::string>{""});
}
