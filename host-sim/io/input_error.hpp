// The one exception type of the recording reader: a message that already says what is wrong and where
// ("file:line:column: ..."). Host tools catch it at their edge, print what() and exit non-zero.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "text/printable.hpp"

namespace driftwatch::io {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// io::printable: common/text/printable.hpp (the model-file reader in common/ uses it too).
using text::printable;

}  // namespace driftwatch::io
