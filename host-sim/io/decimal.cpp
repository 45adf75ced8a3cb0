#include "io/decimal.hpp"

#include <cctype>

namespace driftwatch::io {

namespace {
bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != b[i]) return false;
  }
  return true;
}
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
}  // namespace

int digit_count(std::int64_t v) {
  std::uint64_t u = v < 0 ? ~static_cast<std::uint64_t>(v) + 1U : static_cast<std::uint64_t>(v);
  int n = 0;
  while (u != 0U) {
    u /= 10U;
    ++n;
  }
  return n;
}

namespace {
// The common cell, [+-]digits[.digits] with at most kMaxDigits digits in all and no exponent, in one loop;
// false (nothing written) for anything else, which the general parser below takes. Same result as it.
bool parse_plain(std::string_view s, Decimal& out) {
  const char* p = s.data();
  const char* const end = p + s.size();
  bool neg = false;
  if (*p == '+' || *p == '-') {
    neg = *p == '-';
    ++p;
  }
  std::uint64_t mant = 0;
  int digits = 0;
  int frac = -1;  // digits after the point, -1 before it
  for (; p < end; ++p) {
    const unsigned d = static_cast<unsigned>(*p) - static_cast<unsigned>('0');
    if (d < 10U) {
      mant = mant * 10U + d;
      ++digits;
      if (frac >= 0) ++frac;
    } else if (*p == '.' && frac < 0) {
      frac = 0;
    } else {
      return false;
    }
  }
  // Leading zeros count among `digits`, so more than kMaxDigits may still be short: the general path.
  if (digits == 0 || digits > kMaxDigits) return false;
  if (mant == 0U) {
    out = Decimal{0, 0, false};
    return true;
  }
  int e = frac > 0 ? -frac : 0;
  while (mant % 10U == 0U) {
    mant /= 10U;
    ++e;
  }
  out.mantissa = neg ? -static_cast<std::int64_t>(mant) : static_cast<std::int64_t>(mant);
  out.exponent = e;
  out.rounded = false;
  return true;
}
}  // namespace

DecimalStatus parse_decimal(std::string_view s, Decimal& out) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  if (s.empty()) return DecimalStatus::kEmpty;
  if (parse_plain(s, out)) return DecimalStatus::kOk;
  std::size_t i = 0;
  bool neg = false;
  if (s[i] == '+' || s[i] == '-') {
    neg = s[i] == '-';
    ++i;
  }
  const std::string_view body = s.substr(i);
  if (iequal(body, "nan")) return DecimalStatus::kNotANumber;
  if (iequal(body, "inf") || iequal(body, "infinity")) return DecimalStatus::kInfinite;

  // Mantissa digits: keep up to kMaxDigits significant ones; count the place of each digit.
  std::uint64_t mant = 0;
  int kept = 0;
  long dropped_places = 0;    // integer digits beyond the kept ones (each multiplies by 10)
  long frac_places = 0;       // kept digits after the decimal point
  bool any_digit = false;
  bool dropped_any = false;   // more than kMaxDigits significant digits
  unsigned first_dropped = 0; // the digit after the last kept one
  bool rounded = false;       // a non-zero digit was dropped
  bool seen_point = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '.') {
      if (seen_point) return DecimalStatus::kInvalid;
      seen_point = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    any_digit = true;
    const unsigned d = static_cast<unsigned>(c - '0');
    if (kept == 0 && d == 0U) {
      if (seen_point) ++frac_places;  // leading zeros after the point still move the place
      continue;
    }
    if (kept < kMaxDigits) {
      mant = mant * 10U + d;
      ++kept;
      if (seen_point) ++frac_places;
    } else {
      if (!dropped_any) first_dropped = d;
      dropped_any = true;
      if (d != 0U) rounded = true;
      if (!seen_point) ++dropped_places;
    }
  }
  if (!any_digit) return DecimalStatus::kInvalid;
  long exp10 = 0;
  if (i < s.size()) {
    if (s[i] != 'e' && s[i] != 'E') return DecimalStatus::kInvalid;
    ++i;
    bool eneg = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
      eneg = s[i] == '-';
      ++i;
    }
    if (i >= s.size()) return DecimalStatus::kInvalid;
    for (; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return DecimalStatus::kInvalid;
      if (exp10 < 1000000L) exp10 = exp10 * 10 + (s[i] - '0');
    }
    if (eneg) exp10 = -exp10;
  }
  if (mant == 0U) {
    out = Decimal{0, 0, false};
    return DecimalStatus::kOk;
  }
  if (first_dropped >= 5U) ++mant;  // half away from zero
  long e = exp10 + dropped_places - frac_places;
  while (mant % 10U == 0U) {
    mant /= 10U;
    ++e;
  }
  if (e > 100000L || e < -100000L) return DecimalStatus::kOutOfRange;
  out.mantissa = neg ? -static_cast<std::int64_t>(mant) : static_cast<std::int64_t>(mant);
  out.exponent = static_cast<std::int32_t>(e);
  out.rounded = rounded;
  return DecimalStatus::kOk;
}

}  // namespace driftwatch::io
