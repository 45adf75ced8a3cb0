// Text from the input or the command line as it may appear in a message: bytes outside printable ASCII
// (control characters, escape sequences, NUL, binary garbage) and the backslash become \xHH, and more than
// `max_chars` characters are cut with "..." (a message stays one line, and a terminal never receives a byte
// the input chose).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace driftwatch::cli {

inline std::string printable(std::string_view text, std::size_t max_chars = 60) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  std::size_t shown = 0;
  for (const char ch : text) {
    if (shown >= max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20U && c < 0x7fU && c != '\\') {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[c >> 4U];
      out += kHex[c & 15U];
    }
    ++shown;
  }
  return out;
}

}  // namespace driftwatch::cli
