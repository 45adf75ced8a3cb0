#include <cstdint>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "protocol/crc8.hpp"
#include "protocol/j1939_id.hpp"
#include "reference.hpp"

using namespace driftwatch::protocol;
using driftwatch::test::ref_crc8;

TEST_CASE("protocol.crc8: check value and AUTOSAR SWS CRC Library vectors", "[protocol][crc]") {
  // Published check value of CRC-8/SAE-J1850 (reveng catalogue: check=0x4b) and the AUTOSAR Crc_CalculateCRC8 table.
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(crc8_j1850(check, sizeof check) == 0x4B);
  struct Vector {
    std::vector<std::uint8_t> data;
    std::uint8_t crc;
  };
  const Vector vectors[] = {
      {{0x00, 0x00, 0x00, 0x00}, 0x59},
      {{0xF2, 0x01, 0x83}, 0x37},
      {{0x0F, 0xAA, 0x00, 0x55}, 0x79},
      {{0x00, 0xFF, 0x55, 0x11}, 0xB8},
      {{0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}, 0xCB},
      {{0x92, 0x6B, 0x55}, 0x8C},
      {{0xFF, 0xFF, 0xFF, 0xFF}, 0x74},
  };
  for (const Vector& v : vectors) {
    CAPTURE(v.data);
    CHECK(crc8_j1850(v.data.data(), v.data.size()) == v.crc);
    CHECK(ref_crc8(v.data.data(), v.data.size()) == v.crc);
  }
}

TEST_CASE("protocol.crc8: equals the bit-serial reference on random messages", "[protocol][crc][property]") {
  const std::uint64_t seed = driftwatch::test::test_seed();
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 2000; ++trial) {
    std::uint8_t buf[16];
    const auto n = static_cast<std::size_t>(rng() % 17);
    for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
    CAPTURE(trial, n);
    REQUIRE(crc8_j1850(buf, n) == ref_crc8(buf, n));
    // Both table forms (DRIFTWATCH_CRC8_NIBBLE_TABLE picks which one crc8_j1850() uses).
    REQUIRE((crc8_j1850_update_bytewise(kCrc8J1850Init, buf, n) ^ kCrc8J1850XorOut) == ref_crc8(buf, n));
    REQUIRE((crc8_j1850_update_nibblewise(kCrc8J1850Init, buf, n) ^ kCrc8J1850XorOut) == ref_crc8(buf, n));
  }
}

TEST_CASE("protocol.j1939_id: ARI identifier 0CF02AE2 is priority 3, PGN 61482, SA 226", "[protocol][j1939]") {
  // Reference: tshark's J1939 dissector on this ID (ecosystem.md §2.1).
  const J1939Id h = parse_j1939_id(0x0CF02AE2u);
  CHECK(h.priority == 3);
  CHECK(h.pgn == 61482u);
  CHECK(h.source_address == 226);
  CHECK(make_j1939_id(h) == 0x0CF02AE2u);
}

TEST_CASE("protocol.j1939_id: PDU1 keeps the destination out of the PGN", "[protocol][j1939]") {
  // Request PGN 59904 (0xEA00) to destination 0x17 from 0xF9, priority 6: 18EA17F9.
  J1939Id h;
  h.priority = 6;
  h.pgn = 0xEA00;
  h.destination = 0x17;
  h.source_address = 0xF9;
  CHECK(make_j1939_id(h) == 0x18EA17F9u);
  const J1939Id back = parse_j1939_id(0x18EA17F9u);
  CHECK(back.pgn == 0xEA00u);
  CHECK(back.destination == 0x17);
  CHECK(back.source_address == 0xF9);
}

TEST_CASE("protocol.crc8: the 7-byte continuation equals the byte table on every bit and on random payloads", "[protocol][crc]") {
  // crc8_j1850_update7() takes the carry-less multiplication path on an x86-64 CPU with PCLMULQDQ, the table
  // elsewhere. Both sides are linear in (register, bytes 0..6), so the single bits and zero pin it; random
  // payloads (byte 7 random too: it is not read) and registers on top.
  auto check = [](std::uint8_t reg, const std::uint8_t (&bytes)[8]) {
    CAPTURE(reg, bytes[0], bytes[1], bytes[2], bytes[3], bytes[4], bytes[5], bytes[6], bytes[7]);
    REQUIRE(driftwatch::protocol::crc8_j1850_update7(reg, bytes) == driftwatch::protocol::crc8_j1850_update_bytewise(reg, bytes, 7));
  };
  std::uint8_t zero[8] = {};
  check(0, zero);
  for (unsigned b = 0; b < 8; ++b) check(static_cast<std::uint8_t>(1u << b), zero);
  for (unsigned i = 0; i < 7; ++i)
    for (unsigned b = 0; b < 8; ++b) {
      std::uint8_t one[8] = {};
      one[i] = static_cast<std::uint8_t>(1u << b);
      check(0, one);
    }
  std::mt19937 g(20261218);
  for (int n = 0; n < 100000; ++n) {
    std::uint8_t bytes[8];
    for (auto& v : bytes) v = static_cast<std::uint8_t>(g());
    check(static_cast<std::uint8_t>(g()), bytes);
    // From the standard start, against the bitwise reference.
    REQUIRE(static_cast<std::uint8_t>(driftwatch::protocol::crc8_j1850_update7(0xFF, bytes) ^ 0xFF) == ref_crc8(bytes, 7));
  }
}
