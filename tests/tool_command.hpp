// Running our tool binaries (driftlab, driftsim, driftwatch) from a test: the shell command that starts one,
// a scratch directory that removes itself, and the outcome of a run (exit code, stdout, stderr).
//
// In a cross build the binary is a target executable: qemu-user runs only the test process itself, and the
// host kernel cannot exec an ARM child without binfmt_misc ("Exec format error"). tests/CMakeLists.txt then
// defines DRIFTWATCH_TOOL_EMULATOR as CMAKE_CROSSCOMPILING_EMULATOR, each word shell-quoted and followed by
// a space, so the child runs under the same emulator as the test. Natively it is empty.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#ifndef DRIFTWATCH_TOOL_EMULATOR
#define DRIFTWATCH_TOOL_EMULATOR ""
#endif

namespace driftwatch::testing {

// "'<exe>'", or "'qemu-arm' '-L' ... '<exe>'" in a cross build; the caller appends arguments.
inline std::string tool_command(const std::string& exe) { return std::string(DRIFTWATCH_TOOL_EMULATOR) + "'" + exe + "'"; }

// The whole content of a file ("" when it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Outcome {
  int code = -1;  // -1: killed by a signal (an abort, a crash)
  std::string out;
  std::string err;
};

// A fresh directory /tmp/TAG_XXXXXX, removed with everything in it when the Scratch goes; `exe` is the tool
// that run() starts.
class Scratch {
 public:
  explicit Scratch(const std::string& tag = "driftwatch_test", std::string exe = "") : exe_(std::move(exe)) {

    std::string tmpl = (std::filesystem::temp_directory_path() / (tag + "_XXXXXX")).string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp " + tmpl + " failed");
    dir_ = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  const std::string& dir() const { return dir_; }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  // Writes `content` to NAME in the directory; returns its path.
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  // A path in the directory that does not exist.
  std::string missing() const { return path("does-not-exist"); }

  // Runs the shell fragment `command` (it may start with a pipe into the tool) with stdout and stderr caught
  // in files here, stdin from `stdin_path` when given.
  Outcome run_shell(const std::string& command, const std::string& stdin_path = "") const {
    std::string cmd = command + " > '" + path("stdout") + "' 2> '" + path("stderr") + "'";
    if (!stdin_path.empty()) cmd += " < '" + stdin_path + "'";
    const int st = std::system(cmd.c_str());
    Outcome o;
    o.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    o.out = slurp(path("stdout"));
    o.err = slurp(path("stderr"));
    return o;
  }
  // Runs the tool binary `exe` with `args` (shell-quoted by the caller).
  Outcome run_tool(const std::string& exe, const std::string& args, const std::string& stdin_path = "") const {
    return run_shell(tool_command(exe) + " " + args, stdin_path);
  }
  // Runs the Scratch's own tool with `args`.
  Outcome run(const std::string& args, const std::string& stdin_path = "") const { return run_tool(exe_, args, stdin_path); }

 private:
  std::string exe_;
  std::string dir_;
};

}  // namespace driftwatch::testing
