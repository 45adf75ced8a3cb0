// The shell command that starts one of our tool binaries (driftlab, driftsim) from a test.
// In a cross build that binary is a target executable: qemu-user runs only the test process itself, and the
// host kernel cannot exec an ARM child without binfmt_misc ("Exec format error"). tests/CMakeLists.txt then
// defines DRIFTWATCH_TOOL_EMULATOR as CMAKE_CROSSCOMPILING_EMULATOR, each word shell-quoted and followed by
// a space, so the child runs under the same emulator as the test. Natively it is empty.
#pragma once

#include <string>

#ifndef DRIFTWATCH_TOOL_EMULATOR
#define DRIFTWATCH_TOOL_EMULATOR ""
#endif

namespace driftwatch::testing {

// "'<exe>'", or "'qemu-arm' '-L' ... '<exe>'" in a cross build; the caller appends arguments.
inline std::string tool_command(const std::string& exe) { return std::string(DRIFTWATCH_TOOL_EMULATOR) + "'" + exe + "'"; }

}  // namespace driftwatch::testing
