// Runs driftlab with `args` (a shell-quoted argument string) and returns its stdout; `exit_code` gets its exit
// status (-1 if it did not exit). stderr is left to the caller's redirection in `args`. Shared by the
// reference tests that check driftlab end to end.
#pragma once

#include <string>

#include "tool_command.hpp"

namespace driftwatch::testing {

inline std::string run_json(const std::string& args, int& exit_code) {
  const Scratch s("driftlab_e2e");
  const std::string out = s.path("stdout");
  const int st = std::system((tool_command(DRIFTLAB_EXE) + " " + args + " > '" + out + "'").c_str());
  exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return slurp(out);
}

}  // namespace driftwatch::testing
