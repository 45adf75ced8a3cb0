// The one command-line parser of every tool: the subcommands of driftlab and driftsim (those that read a
// recording through host-sim/io/input_options.hpp) and the daemon driftwatch (firmware/main.cpp).
//
// A command describes its options in a table (Option: the name, an optional short alias, whether it takes a
// value, whether it may be repeated, the handler that receives the value) and its positional arguments (one
// handler, or none); parse() walks argv[1..argc) once, left to right:
//   --opt VALUE, --opt=VALUE   an option that takes a value; VALUE may start with '-' ("--offset -3")
//   --flag                     an option that takes none (its handler gets "")
//   -h, --help                 throws UsageError("") (the runner prints the usage, exit 0)
//   --version                  anywhere before "--", even after a mistake: throws VersionRequest first
//   --                         every later argument is a positional
//   -, or no leading '-'       a positional ("-" is standard input)
// Errors (UsageError; text from the command line through printable()):
//   unknown option '--bogus'        (also '-q': -h and the options' aliases are the only short options)
//   --rate needs a value            --timing takes no value
//   --rate given more than once     (unless the Option is repeatable: "the last one wins" hides a mistake)
//   unexpected argument 'x'         (a positional where the command takes none)
// A handler may throw UsageError for a bad value (value.hpp: the value parsers, with the same message style).
// What is required and which options exclude each other the command checks after parse(), in its own words.
// Host code: std::string, std::function, exceptions; never in the per-sample path.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cli/usage_error.hpp"

namespace driftwatch::cli {

using ValueHandler = std::function<void(const std::string& value)>;
using PositionalHandler = std::function<void(const std::string& arg)>;

struct Option {
  std::string name;          // "--rate"
  bool takes_value = true;   // false: a flag
  ValueHandler handler;      // called in command-line order; may be empty (the option is only accepted)
  bool repeatable = false;   // true: each occurrence calls the handler ("--anomaly A --anomaly B")
  std::string alias;         // a short spelling ("-c"), or empty
};

// `--name VALUE`, handled by `h`.
inline Option value_option(std::string name, ValueHandler h) { return Option{std::move(name), true, std::move(h), false, {}}; }
// The flag `--name`, handled by `h`.
inline Option flag_option(std::string name, std::function<void()> h) {
  return Option{std::move(name), false, [h = std::move(h)](const std::string&) { if (h) h(); }, false, {}};
}

// Parses argv[1..argc) against `options`; positionals go to `positional` (nullptr: the command takes none).
// Throws UsageError or VersionRequest as listed above; a handler's exception passes through unchanged.
void parse(int argc, const char* const* argv, const std::vector<Option>& options,
           const PositionalHandler& positional = nullptr);

}  // namespace driftwatch::cli
