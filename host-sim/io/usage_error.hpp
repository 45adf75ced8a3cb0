// A command-line mistake in the host tools: common/cli's UsageError (and VersionRequest), named in io:: where
// the commands and the input options use them. The runner (host-sim/command.hpp) prints "TOOL CMD: MESSAGE"
// and exits 2; an empty message means -h / --help (the usage, exit 0).
#pragma once

#include "cli/usage_error.hpp"

namespace driftwatch::io {

using cli::UsageError;

}  // namespace driftwatch::io
