// The one exception type for a command-line mistake in the host tools. The runner (host-sim/command.hpp)
// prints "TOOL CMD: MESSAGE" and exits 2; an empty message means -h / --help (the usage, exit 0).
#pragma once

#include <stdexcept>
#include <string>

namespace driftwatch::io {

struct UsageError : std::runtime_error {
  explicit UsageError(const std::string& m) : std::runtime_error(m) {}
};

}  // namespace driftwatch::io
