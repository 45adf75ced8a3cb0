// driftlab run in a scratch directory for the CLI tests (tool_command.hpp's Scratch with driftlab as its tool):
// run(args), or run(prefix, args) where `prefix` may end in a pipe into driftlab ("cat F | ").
// Needs DRIFTLAB_EXE (the binary's path).
#pragma once

#include <string>

#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

namespace driftwatch::testing {

struct DriftlabScratch : Scratch {
  DriftlabScratch() : Scratch("driftlab_test", DRIFTLAB_EXE) {}
  Outcome run(const std::string& prefix, const std::string& args) const {
    return run_shell(prefix + tool_command(DRIFTLAB_EXE) + " " + args);
  }
  Outcome run(const std::string& args) const { return run("", args); }
};

}  // namespace driftwatch::testing
