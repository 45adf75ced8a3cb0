// CRC-8 SAE J1850: polynomial 0x1D (x^8 + x^4 + x^3 + x^2 + 1), init 0xFF, no reflection, final XOR 0xFF
// (AUTOSAR Crc_CalculateCRC8; check value of "123456789" is 0x4B). A nibble at a time through a 16-entry
// table (16 bytes of flash, not the 256 of a byte table): 2 lookups per byte instead of 8 conditional shifts
// (decoding a native rate frame: ~190 instructions this way, ~430 bitwise; callgrind, x86-64).
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::protocol {

inline constexpr std::uint8_t kCrc8J1850Poly = 0x1D;
inline constexpr std::uint8_t kCrc8J1850Init = 0xFF;
inline constexpr std::uint8_t kCrc8J1850XorOut = 0xFF;

namespace detail {
// The register after shifting the nibble `h` (in the register's top 4 bits, low 4 bits zero) through 4 steps.
constexpr std::uint8_t crc8_j1850_nibble(unsigned h) {
  auto reg = static_cast<std::uint8_t>(h << 4);
  for (int b = 0; b < 4; ++b)
    reg = (reg & 0x80u) != 0 ? static_cast<std::uint8_t>((reg << 1) ^ kCrc8J1850Poly) : static_cast<std::uint8_t>(reg << 1);
  return reg;
}
struct Crc8NibbleTable {
  std::uint8_t v[16];
};
constexpr Crc8NibbleTable make_crc8_nibble_table() {
  Crc8NibbleTable t{};
  for (unsigned h = 0; h < 16; ++h) t.v[h] = crc8_j1850_nibble(h);
  return t;
}
inline constexpr Crc8NibbleTable kCrc8J1850Nibble = make_crc8_nibble_table();
}  // namespace detail

// Continues a CRC register (no final XOR). Start with kCrc8J1850Init.
constexpr std::uint8_t crc8_j1850_update(std::uint8_t reg, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    reg = static_cast<std::uint8_t>(reg ^ bytes[i]);
    // CRC linearity: the top nibble's 4 steps are the table entry, XORed onto the shifted-out register.
    reg = static_cast<std::uint8_t>((reg << 4) ^ detail::kCrc8J1850Nibble.v[reg >> 4]);
    reg = static_cast<std::uint8_t>((reg << 4) ^ detail::kCrc8J1850Nibble.v[reg >> 4]);
  }
  return reg;
}

constexpr std::uint8_t crc8_j1850(const std::uint8_t* bytes, std::size_t n) {
  return static_cast<std::uint8_t>(crc8_j1850_update(kCrc8J1850Init, bytes, n) ^ kCrc8J1850XorOut);
}

}  // namespace driftwatch::protocol
