// Little-endian (Intel, DBC "@1") bit fields in an 8-byte CAN payload: bit k is bit (k % 8) of byte k / 8, a
// field of `len` bits starting at `start` holds its least significant bit at `start`. Used by the codecs; O(len).
#pragma once

#include <cstdint>
#include <cstring>

namespace driftwatch::protocol::bits {

constexpr std::uint64_t load_le64(const std::uint8_t (&d)[8]) {
#if defined(__GNUC__) && defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  // One load at run time (every received frame is decoded; the byte loop cost 14 instructions on x86-64).
  if (!__builtin_is_constant_evaluated()) {
    std::uint64_t w = 0;
    std::memcpy(&w, d, sizeof w);
    return w;
  }
#endif
  std::uint64_t v = 0;
  for (unsigned i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(d[i]) << (8 * i);
  return v;
}

constexpr void store_le64(std::uint64_t v, std::uint8_t (&d)[8]) {
  for (unsigned i = 0; i < 8; ++i) d[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

constexpr std::uint64_t get(std::uint64_t word, unsigned start, unsigned len) {
  const std::uint64_t mask = len >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << len) - 1);
  return (word >> start) & mask;
}

constexpr std::uint64_t put(std::uint64_t word, unsigned start, unsigned len, std::uint64_t value) {
  const std::uint64_t mask = len >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << len) - 1);
  return (word & ~(mask << start)) | ((value & mask) << start);
}

// Sign-extends the low `len` bits.
constexpr std::int64_t sign_extend(std::uint64_t v, unsigned len) {
  const std::uint64_t m = std::uint64_t{1} << (len - 1);
  const std::uint64_t x = v & ((std::uint64_t{1} << len) - 1);
  return static_cast<std::int64_t>(x ^ m) - static_cast<std::int64_t>(m);
}

inline std::uint32_t float_bits(float f) {
  static_assert(sizeof(float) == 4, "binary32 float");
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

inline float bits_float(std::uint32_t u) {
  float f = 0.0f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

}  // namespace driftwatch::protocol::bits
