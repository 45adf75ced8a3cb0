// CRC-8 SAE J1850: polynomial 0x1D (x^8 + x^4 + x^3 + x^2 + 1), init 0xFF, no reflection, final XOR 0xFF
// (AUTOSAR Crc_CalculateCRC8; check value of "123456789" is 0x4B). A byte at a time through a 256-entry table
// (256 bytes, 0.05 % of the Cortex-M4 target's 512 KiB flash): one lookup per byte, against two for the
// 16-entry nibble table and 8 conditional shifts bitwise. On the Cortex-M4 image of the whole monitor
// (firmware/baremetal monitor_cm4, -Os, qemu -icount) the byte table costs 208 bytes more text and saves 116
// instructions per sample of the pipeline (6 507 against 6 623, 3 axes; docs/benchmarks.md). Defining
// DRIFTWATCH_CRC8_NIBBLE_TABLE (for the whole build) makes crc8_j1850_update() use the nibble form instead, for
// a target whose flash is tighter than its cycles; the byte table is then not referenced and not linked. Both
// give the same CRC.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

// x86-64 with GNU C: the 7-byte continuation below may use PCLMULQDQ (run-time check, inline assembly so that it
// inlines into code built for baseline x86-64). DRIFTWATCH_CRC8_NO_CLMUL (for the whole build) keeps the table.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(DRIFTWATCH_CRC8_NO_CLMUL)
#define DRIFTWATCH_CRC8_CLMUL 1
#include <emmintrin.h>
#endif

namespace driftwatch::protocol {

inline constexpr std::uint8_t kCrc8J1850Poly = 0x1D;
inline constexpr std::uint8_t kCrc8J1850Init = 0xFF;
inline constexpr std::uint8_t kCrc8J1850XorOut = 0xFF;

namespace detail {
// The register after shifting `v` (in the register's top `bits` bits, the rest zero) through `bits` steps.
constexpr std::uint8_t crc8_j1850_steps(unsigned v, int bits) {
  auto reg = static_cast<std::uint8_t>(v << (8 - bits));
  for (int b = 0; b < bits; ++b)
    reg = (reg & 0x80u) != 0 ? static_cast<std::uint8_t>((reg << 1) ^ kCrc8J1850Poly) : static_cast<std::uint8_t>(reg << 1);
  return reg;
}
template <int kBits>
struct Crc8Table {
  std::uint8_t v[1u << kBits];
};
template <int kBits>
constexpr Crc8Table<kBits> make_crc8_table() {
  Crc8Table<kBits> t{};
  for (unsigned h = 0; h < (1u << kBits); ++h) t.v[h] = crc8_j1850_steps(h, kBits);
  return t;
}
inline constexpr Crc8Table<8> kCrc8J1850Byte = make_crc8_table<8>();
inline constexpr Crc8Table<4> kCrc8J1850Nibble = make_crc8_table<4>();

// floor(x^64 / P) over GF(2), P = x^8 + kCrc8J1850Poly: the Barrett constant of the carry-less form below.
constexpr std::uint64_t crc8_j1850_barrett_mu() {
  // The first step of the long division takes x^64 itself (one bit beyond 64): x^64 - x^56 P = x^56 (P - x^8).
  std::uint64_t q = std::uint64_t{1} << 56;
  std::uint64_t rem = std::uint64_t{kCrc8J1850Poly} << 56;
  for (int bit = 55; bit >= 0; --bit) {
    if (((rem >> (bit + 8)) & 1u) != 0u) {
      rem ^= (std::uint64_t{0x100u} | kCrc8J1850Poly) << bit;
      q |= std::uint64_t{1} << bit;
    }
  }
  return q;
}
static_assert(crc8_j1850_barrett_mu() == 0x11C4B81926E415BULL, "floor(x^64 / (x^8 + x^4 + x^3 + x^2 + 1))");
#if defined(DRIFTWATCH_CRC8_CLMUL)
inline const bool kCrc8Clmul = [] {
  __builtin_cpu_init();
  return __builtin_cpu_supports("pclmul") != 0;
}();
#endif
}  // namespace detail

// Continues a CRC register (no final XOR), a byte per lookup. Start with kCrc8J1850Init.
constexpr std::uint8_t crc8_j1850_update_bytewise(std::uint8_t reg, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) reg = detail::kCrc8J1850Byte.v[reg ^ bytes[i]];  // the 8 steps at once
  return reg;
}

// The same by nibbles (the 16-byte table).
constexpr std::uint8_t crc8_j1850_update_nibblewise(std::uint8_t reg, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    reg = static_cast<std::uint8_t>(reg ^ bytes[i]);
    // CRC linearity: the top nibble's 4 steps are the table entry, XORed onto the shifted-out register.
    reg = static_cast<std::uint8_t>((reg << 4) ^ detail::kCrc8J1850Nibble.v[reg >> 4]);
    reg = static_cast<std::uint8_t>((reg << 4) ^ detail::kCrc8J1850Nibble.v[reg >> 4]);
  }
  return reg;
}

// Continues a CRC register (no final XOR). Start with kCrc8J1850Init.
constexpr std::uint8_t crc8_j1850_update(std::uint8_t reg, const std::uint8_t* bytes, std::size_t n) {
#if defined(DRIFTWATCH_CRC8_NIBBLE_TABLE)
  return crc8_j1850_update_nibblewise(reg, bytes, n);
#else
  return crc8_j1850_update_bytewise(reg, bytes, n);
#endif
}

// crc8_j1850_update(reg, bytes, 7) of an 8-byte payload (byte 7, where our frames carry the CRC, does not
// matter). With PCLMULQDQ (x86-64, checked at start-up) in two carry-less multiplications instead of 7 lookups:
// the 8 bytes, first byte highest, with the register added onto the first byte, are the 64-bit polynomial X;
// the first 7 bytes times x^8 are X minus its low byte, and their remainder mod P is the register after them
// (the byte table's recurrence unrolled). Barrett's q = floor(X * mu / x^64), mu = floor(x^64 / P), is that
// polynomial's quotient by P exactly over GF(2) (the low byte's products stay below x^64), so the register is
// the low byte of q * P.
inline std::uint8_t crc8_j1850_update7(std::uint8_t reg, const std::uint8_t (&bytes)[8]) {
#if defined(DRIFTWATCH_CRC8_CLMUL)
  if (detail::kCrc8Clmul) {
    std::uint64_t w = 0;
    std::memcpy(&w, bytes, sizeof w);
    const std::uint64_t x = __builtin_bswap64(w) ^ (std::uint64_t{reg} << 56);
    __m128i a = _mm_cvtsi64_si128(static_cast<long long>(x));
    const __m128i mu = _mm_cvtsi64_si128(static_cast<long long>(detail::crc8_j1850_barrett_mu()));
    __asm__("pclmulqdq $0x00, %1, %0" : "+x"(a) : "x"(mu));
    __m128i q = _mm_srli_si128(a, 8);
    const __m128i p = _mm_cvtsi32_si128(0x100 | kCrc8J1850Poly);
    __asm__("pclmulqdq $0x00, %1, %0" : "+x"(q) : "x"(p));
    return static_cast<std::uint8_t>(_mm_cvtsi128_si32(q));
  }
#endif
  return crc8_j1850_update(reg, bytes, 7);
}

constexpr std::uint8_t crc8_j1850(const std::uint8_t* bytes, std::size_t n) {
  return static_cast<std::uint8_t>(crc8_j1850_update(kCrc8J1850Init, bytes, n) ^ kCrc8J1850XorOut);
}

}  // namespace driftwatch::protocol
