// Running the built driftlab in a scratch directory for the CLI tests: exit code, stdout and stderr.
// Needs DRIFTLAB_EXE (the binary's path) and Catch2 included before it.
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

namespace driftwatch::testing {

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Scratch {
 public:
  Scratch() {
    char tmpl[] = "/tmp/driftlab_test_XXXXXX";
    const char* d = mkdtemp(tmpl);
    REQUIRE(d != nullptr);
    dir_ = d;
  }
  ~Scratch() { std::system(("rm -rf '" + dir_ + "'").c_str()); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  // `args` is a shell fragment; `prefix` may end in a pipe into driftlab.
  Outcome run(const std::string& prefix, const std::string& args) const {
    const std::string cmd = prefix + tool_command(DRIFTLAB_EXE) + " " + args + " > '" + path("stdout") + "' 2> '" +
                            path("stderr") + "'";
    const int st = std::system(cmd.c_str());
    Outcome o;
    o.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    o.out = slurp(path("stdout"));
    o.err = slurp(path("stderr"));
    return o;
  }
  Outcome run(const std::string& args) const { return run("", args); }

 private:
  std::string dir_;
};

inline bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

}  // namespace driftwatch::testing
