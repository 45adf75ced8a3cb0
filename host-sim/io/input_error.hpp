// The one exception type of the recording reader: a message that already says what is wrong and where
// ("file:line:column: ..."). Host tools catch it at their edge, print what() and exit non-zero.
#pragma once

#include <stdexcept>
#include <string>

#include "cli/printable.hpp"

namespace driftwatch::io {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Text from the input or the command line as it may appear in a message (common/cli/printable.hpp).
using cli::printable;

}  // namespace driftwatch::io
