// Subcommand registry and runner shared by driftlab and driftsim: each cmd_*.cpp registers itself with
// DRIFTWATCH_COMMAND(name, summary, usage, function). The function parses its arguments with common/cli
// (argv.hpp, or io/input_options.hpp on top of it) and otherwise only throws; the runner
// (dispatch(), dispatch.inc) turns every outcome into one message and one exit code (docs/exit-codes.md):
//
//   io::UsageError ""       the command's usage on stdout                               kOk (0)
//   io::UsageError MSG      "TOOL CMD: MSG" + "(TOOL CMD --help for usage)" on stderr   kUsage (2)
//   io::InputError, other std::exception   "TOOL CMD: MSG" on stderr                    kFailure (1)
//   std::bad_alloc          "TOOL CMD: out of memory" on stderr                         kFailure (1)
//   anything else           "TOOL CMD: internal error (...)" on stderr                  kFailure (1)
//   cli::VersionRequest     "TOOL VERSION" on stdout (--version anywhere; the command's  kOk (0)
//                           parser, common/cli/argv.hpp, throws it before anything else)
//
// A command returns kOk, or a code of its own results (kWarnings, kNotConverged). Host tools only.
#pragma once

#include <cstddef>

namespace driftwatch::host {

// The documented exit codes of the host tools (docs/exit-codes.md).
namespace exit_code {
inline constexpr int kOk = 0;
inline constexpr int kFailure = 1;       // bad input or data, a failed write, out of memory, any other error
inline constexpr int kUsage = 2;         // bad options
inline constexpr int kWarnings = 3;      // results printed with a warning: some null (sf), a misfit (fit, explain)
inline constexpr int kNotConverged = 4;  // results printed, flagged: the fit did not converge (fit, explain)
}  // namespace exit_code

using CommandFn = int (*)(int argc, char** argv);  // argv[0] is the subcommand name

struct Command {
  const char* name;
  const char* summary;
  const char* usage;  // printed for an empty UsageError (-h / --help); nullptr: the command prints its own
  CommandFn run;
};

inline constexpr std::size_t kMaxCommands = 16;

struct CommandTable {
  Command items[kMaxCommands]{};
  std::size_t count = 0;
};

inline CommandTable& command_table() {
  static CommandTable table;
  return table;
}

struct CommandRegistrar {
  CommandRegistrar(const char* name, const char* summary, const char* usage, CommandFn fn) {
    CommandTable& t = command_table();
    if (t.count < kMaxCommands) t.items[t.count++] = Command{name, summary, usage, fn};
  }
};

// Runs argv[1] as a subcommand through the runner above; prints usage and returns kUsage for an unknown or
// missing one, the version for --version.
int dispatch(const char* tool, int argc, char** argv);

}  // namespace driftwatch::host

#define DRIFTWATCH_COMMAND(name, summary, usage, fn)                                                   \
  static const ::driftwatch::host::CommandRegistrar driftwatch_cmd_registrar_##name(#name, summary, usage, \
                                                                                     fn)
