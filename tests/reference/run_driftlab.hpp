// Runs driftlab with `args` (a shell-quoted argument string) and returns its stdout; `exit_code` gets its exit
// status (-1 if it did not exit). Shared by the reference tests that check driftlab end to end.
#pragma once

#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "tool_command.hpp"

namespace driftwatch::testing {

inline std::string run_json(const std::string& args, int& exit_code) {
  char out_path[] = "/tmp/driftlab_e2e_XXXXXX";
  const int fd = mkstemp(out_path);
  REQUIRE(fd >= 0);
  close(fd);
  const std::string cmd = driftwatch::testing::tool_command(DRIFTLAB_EXE) + " " + args + " > '" + out_path + "'";
  const int st = std::system(cmd.c_str());
  exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream in(out_path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(out_path);
  return ss.str();
}

}  // namespace driftwatch::testing
