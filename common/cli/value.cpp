#include "cli/value.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "cli/printable.hpp"
#include "cli/usage_error.hpp"

namespace driftwatch::cli {
namespace {

// The whole of `text` as a finite double; false for anything else (empty, trailing text, out of range).
bool to_finite(const std::string& text, double& v) {
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  return !text.empty() && r.ec == std::errc() && r.ptr == end && std::isfinite(v);
}

[[noreturn]] void refuse(const std::string& opt, const char* expected, const std::string& text) {
  throw UsageError(opt + " expects " + expected + ", got '" + printable(text) + "'");
}

}  // namespace

double parse_finite(const std::string& opt, const std::string& text) {
  double v = 0.0;
  if (!to_finite(text, v)) refuse(opt, "a finite number", text);
  return v;
}

double parse_positive(const std::string& opt, const std::string& text) {
  double v = 0.0;
  if (!to_finite(text, v) || !(v > 0.0)) refuse(opt, "a positive finite number", text);
  return v;
}

double parse_non_negative(const std::string& opt, const std::string& text) {
  double v = 0.0;
  if (!to_finite(text, v) || !(v >= 0.0)) refuse(opt, "a finite number >= 0", text);
  return v;
}

std::uint64_t parse_unsigned(const std::string& opt, const std::string& text) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) refuse(opt, "an unsigned integer", text);
  return v;
}

std::uint64_t parse_count(const std::string& opt, const std::string& text, std::uint64_t max) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ptr != end || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) {
    refuse(opt, "a positive integer", text);
  }
  if (r.ec != std::errc() || v == 0U || v > max) {
    throw UsageError(opt + " expects an integer in 1.." + std::to_string(max) + ", got '" + printable(text) + "'");
  }
  return v;
}

std::string parse_choice(const std::string& opt, const std::string& text, std::initializer_list<const char*> choices) {
  std::string expected;
  std::size_t k = 0;
  for (const char* c : choices) {
    if (text == c) return text;
    expected += (k == 0U ? "" : (k + 1U == choices.size() ? " or " : ", ")) + std::string(c);
    ++k;
  }
  throw UsageError(opt + " expects " + expected + ", got '" + printable(text) + "'");
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = text.find(',', start);
    out.push_back(text.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) break;
    start = c + 1U;
  }
  return out;
}

}  // namespace driftwatch::cli
