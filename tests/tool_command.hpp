// The shell command that starts one of our tool binaries (driftlab, driftsim) from a test.
// In a cross build that binary is a target executable: qemu-user runs only the test process itself, and the
// host kernel cannot exec an ARM child without binfmt_misc ("Exec format error"). tests/CMakeLists.txt then
// defines DRIFTWATCH_TOOL_EMULATOR as CMAKE_CROSSCOMPILING_EMULATOR, each word shell-quoted and followed by
// a space, so the child runs under the same emulator as the test. Natively it is empty.
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#ifndef DRIFTWATCH_TOOL_EMULATOR
#define DRIFTWATCH_TOOL_EMULATOR ""
#endif

namespace driftwatch::testing {

// "'<exe>'", or "'qemu-arm' '-L' ... '<exe>'" in a cross build; the caller appends arguments.
inline std::string tool_command(const std::string& exe) { return std::string(DRIFTWATCH_TOOL_EMULATOR) + "'" + exe + "'"; }

// A finished tool run: its exit status (-1 if it did not exit normally), stdout and stderr.
struct ToolOutcome {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs `env` (assignments such as "VAR=value", or empty) + the tool `exe` + `args` through the shell,
// capturing stdout and stderr in files under `scratch_dir` (an existing directory the caller removes).
inline ToolOutcome run_tool_captured(const std::string& env, const std::string& exe, const std::string& args,
                                     const std::string& scratch_dir) {
  const std::string cmd = env + " " + tool_command(exe) + " " + args + " > '" + scratch_dir + "/out' 2> '" +
                          scratch_dir + "/err'";
  const int st = std::system(cmd.c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  return ToolOutcome{WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(scratch_dir + "/out"), slurp(scratch_dir + "/err")};
}

}  // namespace driftwatch::testing
