// Whole-number 128-bit arithmetic on wide_int.hpp's two-word types, beyond what the accumulators need:
// sign and magnitude, comparison, checked signed add and multiply, division by a 64-bit divisor, shifts and
// correctly rounded conversion to long double.
//
// For the host tools' exact decimal-to-count conversion and bias restoration (host-sim/io), which must give
// the same counts on every target, including 32-bit ARM without __int128. Plain C++ on two 64-bit words:
// one implementation on every target (the 64 x 64 -> 128 product is wide::mul, native where __int128
// exists; both paths are bit-identical, tests/core/test_wide_int.cpp). Nothing here is on the estimator's
// per-sample path.
//
// Checked operations return false on overflow and leave the destination unchanged, as in wide_int.hpp.
// Costs: compare, add, shift O(1); checked_mul two wide::mul; divmod 64 shift-subtract steps (the callers
// divide a few times per record, not per sample).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "fixed/wide_int.hpp"

namespace driftwatch::wide {

constexpr I128 from_int64(std::int64_t v) { return I128{static_cast<std::uint64_t>(v), v < 0 ? -1 : 0}; }
// Precondition: v.hi < 2^63 (the value fits I128); true for every U128 built from 64-bit values.
constexpr I128 from_unsigned(U128 v) { return I128{v.lo, static_cast<std::int64_t>(v.hi)}; }
constexpr bool is_negative(I128 v) { return v.hi < 0; }

// Two's complement negation modulo 2^128 (the bits of -v).
constexpr U128 negate_bits(U128 v) {
  U128 r{~v.lo + 1U, ~v.hi};
  if (r.lo == 0U) r.hi += 1U;
  return r;
}

// |v| as an unsigned value; exact for -2^127 (2^127).
constexpr U128 magnitude(I128 v) {
  const U128 bits{v.lo, static_cast<std::uint64_t>(v.hi)};
  return is_negative(v) ? negate_bits(bits) : bits;
}

// -v. Returns false (v unchanged) for -2^127, whose negation does not fit.
constexpr bool negate(I128& v) {
  if (v.hi == std::numeric_limits<std::int64_t>::min() && v.lo == 0U) return false;
  const U128 r = negate_bits(U128{v.lo, static_cast<std::uint64_t>(v.hi)});
  v = I128{r.lo, static_cast<std::int64_t>(r.hi)};
  return true;
}

// -1, 0, +1 as a <, ==, > b.
constexpr int compare(U128 a, U128 b) {
  if (a.hi != b.hi) return a.hi < b.hi ? -1 : 1;
  if (a.lo != b.lo) return a.lo < b.lo ? -1 : 1;
  return 0;
}
constexpr int compare(I128 a, I128 b) {
  if (a.hi != b.hi) return a.hi < b.hi ? -1 : 1;
  if (a.lo != b.lo) return a.lo < b.lo ? -1 : 1;
  return 0;
}

// acc += v (signed, 128-bit v). Returns false (acc unchanged) on signed overflow.
constexpr bool checked_add(I128& acc, I128 v) {
  const std::uint64_t lo = acc.lo + v.lo;
  const std::uint64_t carry = lo < acc.lo ? 1U : 0U;
  const std::uint64_t hi = static_cast<std::uint64_t>(acc.hi) + static_cast<std::uint64_t>(v.hi) + carry;
  const bool a_neg = acc.hi < 0;
  const bool r_neg = (hi >> 63U) != 0U;
  if (a_neg == (v.hi < 0) && r_neg != a_neg) return false;
  acc = I128{lo, static_cast<std::int64_t>(hi)};
  return true;
}

// acc -= v (signed, 128-bit v). Returns false (acc unchanged) on signed overflow.
constexpr bool checked_sub(I128& acc, I128 v) {
  const std::uint64_t lo = acc.lo - v.lo;
  const std::uint64_t borrow = acc.lo < v.lo ? 1U : 0U;
  const std::uint64_t hi = static_cast<std::uint64_t>(acc.hi) - static_cast<std::uint64_t>(v.hi) - borrow;
  const bool a_neg = acc.hi < 0;
  const bool r_neg = (hi >> 63U) != 0U;
  if (a_neg != (v.hi < 0) && r_neg != a_neg) return false;
  acc = I128{lo, static_cast<std::int64_t>(hi)};
  return true;
}

// out = a * b (unsigned). Returns false (out unchanged) when the product exceeds 2^128 - 1.
inline bool checked_mul(U128& out, U128 a, U128 b) {
  if (a.hi != 0U && b.hi != 0U) return false;  // >= 2^128
  U128 r = mul(a.lo, b.lo);
  // At most one of the cross products is non-zero; it lands in the high word.
  const U128 cross = a.hi != 0U ? mul(a.hi, b.lo) : mul(a.lo, b.hi);
  if (cross.hi != 0U) return false;
  const std::uint64_t hi = r.hi + cross.lo;
  if (hi < r.hi) return false;
  r.hi = hi;
  out = r;
  return true;
}

// out = a * b (signed). Returns false (out unchanged) when the product does not fit I128.
inline bool checked_mul(I128& out, I128 a, I128 b) {
  const bool neg = is_negative(a) != is_negative(b);
  U128 p{};
  if (!checked_mul(p, magnitude(a), magnitude(b))) return false;
  const U128 limit{0, std::uint64_t{1} << 63U};  // 2^127: |min| for a negative product, max + 1 otherwise
  const int c = compare(p, limit);
  if (neg ? c > 0 : c >= 0) return false;
  const U128 bits = neg ? negate_bits(p) : p;
  out = I128{bits.lo, static_cast<std::int64_t>(bits.hi)};
  return true;
}

// v >> s (logical), 0 <= s < 128.
constexpr U128 shift_right(U128 v, unsigned s) {
  if (s == 0U) return v;
  if (s >= 64U) return U128{v.hi >> (s - 64U), 0};
  return U128{(v.lo >> s) | (v.hi << (64U - s)), v.hi >> s};
}

// Quotient of n / d, remainder in `rem`. Precondition: d != 0.
constexpr U128 divmod(U128 n, std::uint64_t d, std::uint64_t& rem) {
  U128 q{0, n.hi / d};
  std::uint64_t r = n.hi % d;
  // (r : n.lo) / d with r < d: the quotient fits 64 bits; restoring division one bit at a time.
  for (int i = 63; i >= 0; --i) {
    const bool carry = (r >> 63U) != 0U;  // r << 1 passes 2^64, so it is certainly >= d
    r = (r << 1U) | ((n.lo >> static_cast<unsigned>(i)) & 1U);
    if (carry || r >= d) {
      r -= d;
      q.lo |= std::uint64_t{1} << static_cast<unsigned>(i);
    }
  }
  rem = r;
  return q;
}

// Number of significant bits (0 for 0).
constexpr unsigned bit_length(std::uint64_t v) {
  unsigned n = 0;
  for (unsigned step = 32; step != 0U; step /= 2U) {
    if ((v >> step) != 0U) {
      v >>= step;
      n += step;
    }
  }
  return n + (v != 0U ? 1U : 0U);
}

// v as long double, correctly rounded (to nearest, ties to even), as the compiler's own __int128 conversion
// is: the same value on every target that has the same long double.
inline long double to_long_double(U128 v) {
  constexpr unsigned kDigits = std::numeric_limits<long double>::digits;  // 64 x86, 113 aarch64, 53 armhf
  // Exact when q < 2^kDigits (or q = 2^kDigits): either q.hi = 0, or kDigits > 64 and both words convert exactly.
  auto exact = [](U128 q) { return static_cast<long double>(q.hi) * 18446744073709551616.0L + static_cast<long double>(q.lo); };
  if (v.hi == 0U) return static_cast<long double>(v.lo);
  const unsigned bits = 64U + bit_length(v.hi);
  if (bits <= kDigits) return exact(v);
  const unsigned s = bits - kDigits;  // bits dropped, >= 1
  U128 q = shift_right(v, s);
  // The dropped bits against half an ulp of q.
  const U128 mask = s >= 64U ? U128{~std::uint64_t{0}, (std::uint64_t{1} << (s - 64U)) - 1U}
                             : U128{(std::uint64_t{1} << s) - 1U, 0};
  const U128 rest{v.lo & mask.lo, v.hi & mask.hi};
  const U128 half = s - 1U >= 64U ? U128{0, std::uint64_t{1} << (s - 65U)} : U128{std::uint64_t{1} << (s - 1U), 0};
  const int c = compare(rest, half);
  if (c > 0 || (c == 0 && (q.lo & 1U) != 0U)) {
    q.lo += 1U;
    if (q.lo == 0U) q.hi += 1U;
  }
  return std::ldexp(exact(q), static_cast<int>(s));
}

inline long double to_long_double(I128 v) {
  const long double m = to_long_double(magnitude(v));
  return is_negative(v) ? -m : m;
}

}  // namespace driftwatch::wide
