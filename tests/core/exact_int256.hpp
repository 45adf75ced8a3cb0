// Test-only exact integers: 256-bit two's complement on eight 32-bit limbs, schoolbook arithmetic modulo
// 2^256. Written independently of core/fixed (no shared code, no __int128), so the naive estimator
// reference and the 128-bit tests can use it on every target, 32-bit ARM included. Any sum, difference or
// product of two 128-bit operands is exact here (|x y| < 2^254), so overflow verdicts are plain range
// checks instead of a second copy of the carry logic under test. Slow and obvious on purpose.
#pragma once

#include <cstdint>
#include <ostream>

namespace driftwatch::testing {

struct Int256 {
  std::uint32_t limb[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // little-endian

  static Int256 from_u64(std::uint64_t v) {
    Int256 r;
    r.limb[0] = static_cast<std::uint32_t>(v);
    r.limb[1] = static_cast<std::uint32_t>(v >> 32U);
    return r;
  }
  static Int256 from_i64(std::int64_t v) {
    Int256 r = from_u64(static_cast<std::uint64_t>(v));
    if (v < 0) {
      for (unsigned i = 2; i < 8U; ++i) r.limb[i] = 0xFFFFFFFFU;
    }
    return r;
  }
  // The value hi * 2^64 + lo, hi taken as unsigned.
  static Int256 from_words(std::uint64_t lo, std::uint64_t hi) {
    Int256 r = from_u64(lo);
    r.limb[2] = static_cast<std::uint32_t>(hi);
    r.limb[3] = static_cast<std::uint32_t>(hi >> 32U);
    return r;
  }
  // The value hi * 2^64 + lo, hi taken as signed (two's complement 128-bit).
  static Int256 from_signed_words(std::uint64_t lo, std::int64_t hi) {
    Int256 r = from_words(lo, static_cast<std::uint64_t>(hi));
    if (hi < 0) {
      for (unsigned i = 4; i < 8U; ++i) r.limb[i] = 0xFFFFFFFFU;
    }
    return r;
  }

  bool negative() const { return (limb[7] >> 31U) != 0U; }
  std::uint64_t word(unsigned i) const {  // 64-bit word i (0 = lowest)
    return (static_cast<std::uint64_t>(limb[2U * i + 1U]) << 32U) | limb[2U * i];
  }
  // 0 <= value < 2^128
  bool fits_u128() const {
    for (unsigned i = 4; i < 8U; ++i) {
      if (limb[i] != 0U) return false;
    }
    return true;
  }
  // -2^127 <= value < 2^127: the top 129 bits are all equal.
  bool fits_i128() const {
    const std::uint32_t ext = (limb[3] >> 31U) != 0U ? 0xFFFFFFFFU : 0U;
    for (unsigned i = 4; i < 8U; ++i) {
      if (limb[i] != ext) return false;
    }
    return true;
  }
  bool is_zero() const {
    for (std::uint32_t l : limb) {
      if (l != 0U) return false;
    }
    return true;
  }

  friend Int256 operator+(const Int256& a, const Int256& b) {
    Int256 r;
    std::uint64_t carry = 0;
    for (unsigned i = 0; i < 8U; ++i) {
      const std::uint64_t t = static_cast<std::uint64_t>(a.limb[i]) + b.limb[i] + carry;
      r.limb[i] = static_cast<std::uint32_t>(t);
      carry = t >> 32U;
    }
    return r;
  }
  friend Int256 operator-(const Int256& a) {
    Int256 r;
    for (unsigned i = 0; i < 8U; ++i) r.limb[i] = ~a.limb[i];
    return r + from_u64(1);
  }
  friend Int256 operator-(const Int256& a, const Int256& b) { return a + (-b); }
  // Low 256 bits of the product (exact for operands that fit 128 bits, signed or unsigned).
  friend Int256 operator*(const Int256& a, const Int256& b) {
    std::uint32_t r[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (unsigned i = 0; i < 8U; ++i) {
      std::uint64_t carry = 0;
      for (unsigned j = 0; i + j < 8U; ++j) {
        const std::uint64_t t = static_cast<std::uint64_t>(a.limb[i]) * b.limb[j] + r[i + j] + carry;
        r[i + j] = static_cast<std::uint32_t>(t);
        carry = t >> 32U;
      }
    }
    Int256 out;
    for (unsigned i = 0; i < 8U; ++i) out.limb[i] = r[i];
    return out;
  }
  Int256& operator+=(const Int256& b) { return *this = *this + b; }

  friend bool operator==(const Int256& a, const Int256& b) {
    for (unsigned i = 0; i < 8U; ++i) {
      if (a.limb[i] != b.limb[i]) return false;
    }
    return true;
  }
  friend bool operator!=(const Int256& a, const Int256& b) { return !(a == b); }
  // Comparisons hold for |a|, |b| < 2^254 (every value the tests build from 128-bit operands).
  friend bool operator<(const Int256& a, const Int256& b) { return (a - b).negative(); }
  friend bool operator>(const Int256& a, const Int256& b) { return b < a; }
  friend bool operator<=(const Int256& a, const Int256& b) { return !(b < a); }
  friend bool operator>=(const Int256& a, const Int256& b) { return !(a < b); }

  friend std::ostream& operator<<(std::ostream& os, const Int256& v) {
    static const char* const kHex = "0123456789abcdef";
    os << "0x";
    for (int i = 7; i >= 0; --i) {
      for (int s = 28; s >= 0; s -= 4) os << kHex[(v.limb[i] >> static_cast<unsigned>(s)) & 0xFU];
      if (i > 0) os << '\'';
    }
    return os;
  }
};

}  // namespace driftwatch::testing
