// The exceptions of a command line. A tool's runner catches them at its edge (host-sim/command.hpp for
// driftlab and driftsim, firmware/main.cpp for driftwatch; docs/exit-codes.md):
//   UsageError MSG   "TOOL CMD: MSG" and "(TOOL CMD --help for usage)" on stderr, exit 2
//   UsageError ""    -h / --help: the usage on stdout, exit 0
//   VersionRequest   --version: "TOOL VERSION" on stdout, exit 0
#pragma once

#include <exception>
#include <stdexcept>
#include <string>

namespace driftwatch::cli {

struct UsageError : std::runtime_error {
  explicit UsageError(const std::string& m) : std::runtime_error(m) {}
};

struct VersionRequest : std::exception {
  const char* what() const noexcept override { return "--version"; }
};

}  // namespace driftwatch::cli
