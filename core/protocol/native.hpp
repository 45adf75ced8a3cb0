// The native high-resolution sensor frames of driftwatch, for drift work where ARI's 1/128 deg/s is far too
// coarse. One frame per axis per sample; DLC 8; Proprietary B PGNs (pgn.hpp).
//
// Native sample (PGN 0xFF10 + axis: rate counts; 0xFF14 + axis: angle counts), 1 kHz per axis:
//   bits  0-23  value     rate: int24 two's complement rate counts (rate_lsb, configuration)
//                         angle: u24 wrapping angle counter (angle_lsb, configuration); unwrap with
//                         unwrap_angle24(); exact while consecutive samples differ by < 2^23 counts
//   bits 24-47  sequence  u24 sample index modulo 2^24 (4.66 h at 1 kHz; SequenceTracker extends it)
//   bit  48     saturated value clipped at full scale
//   bit  49     invalid   sensor fault: value must not be used
//   bit  50     initialising (start-up, self-test): value must not be used
//   bits 51-55  reserved, sent 1, ignored on receipt
//   bits 56-63  CRC-8 J1850 over [PGN & 0xFF, PGN >> 8 & 0xFF, data 0..6]
// The LSB is not on the bus: sensor and daemon share it as configuration (docs/driftwatch.dbc decodes with the
// default LSBs below; edit the factor there for another sensor).
//
// Native sensor info (PGN 0xFF18), 10 Hz:
//   bits  0-15  temperature int16, 1/128 degC per bit (-255.99..+255.99 degC); 0x8000 = not available
//   bits 16-39  sequence of the sample the temperature belongs to (u24, as above)
//   bits 40-41  sensor state (Level)
//   bits 42-47  reserved (1)
//   bits 48-51  rolling counter (4 bits)     bits 52-55 reserved (1)
//   bits 56-63  CRC-8 as above
//
// Bus budget (classic CAN, 29-bit ID, 8 data bytes): 131 bits per frame without stuff bits, at most 160 with
// worst-case stuffing. 3 axes x 1 kHz + 10 Hz info = 3010 frames/s = 394 kbit/s (481 kbit/s worst case):
// 39 % (48 %) of a 1 Mbit/s bus. 500 kbit/s carries at most about 3 x 1 kHz x 131 / 500 k = 79 % (96 %)
// and is not recommended; at 500 kbit/s use <= 500 Hz. J1939's 250 kbit/s cannot carry it.
#pragma once

#include <cstdint>

#include "protocol/bits.hpp"
#include "protocol/can_frame.hpp"
#include "protocol/crc8.hpp"
#include "protocol/pgn.hpp"
#include "protocol/status.hpp"

namespace driftwatch::protocol {

inline constexpr std::int32_t kNativeRateMin = -(1 << 23);     // counts
inline constexpr std::int32_t kNativeRateMax = (1 << 23) - 1;  // counts
inline constexpr std::uint32_t kSequenceModulus = 1u << 24;
inline constexpr std::uint32_t kSequenceMask = kSequenceModulus - 1;
inline constexpr double kDefaultNativeRateLsbRadS = 1e-6;  // rad/s per count: +-8.39 rad/s (+-480 deg/s)
inline constexpr double kDefaultNativeAngleLsbRad = 1e-7;  // rad per count (DBC default)
inline constexpr std::int16_t kTemperatureNotAvailable = INT16_MIN;
inline constexpr double kTemperatureLsbDegC = 1.0 / 128.0;

enum class NativeKind : std::uint8_t { kRate = 0, kAngle = 1 };

struct NativeSample {
  NativeKind kind = NativeKind::kRate;
  std::uint8_t axis = 0;        // 0..2
  std::int32_t rate_counts = 0; // kRate: kNativeRateMin..kNativeRateMax
  std::uint32_t angle_counts = 0;  // kAngle: only the low 24 bits are sent; decode gives 0..2^24-1
  std::uint32_t sequence = 0;   // only the low 24 bits are sent; decode gives 0..2^24-1
  bool saturated = false;
  bool invalid = false;
  bool initialising = false;
  std::uint8_t priority = kPriorityNativeSample;
  std::uint8_t source_address = kDefaultSensorAddress;
};

struct NativeSensorInfo {
  std::int16_t temperature = kTemperatureNotAvailable;  // 1/128 degC
  std::uint32_t sequence = 0;                           // low 24 bits sent
  Level state = Level::kNominal;
  std::uint8_t counter = 0;                             // 0..15
  std::uint8_t priority = kPriorityNativeSensorInfo;
  std::uint8_t source_address = kDefaultSensorAddress;
};

// kOutOfRange: axis > 2, rate outside int24, counter > 15, unknown kind. Higher bits of sequence and angle
// are dropped by definition (wrapping fields).
[[nodiscard]] EncodeStatus encode(const NativeSample& m, CanFrame& out);
// Accepts both kinds and all three axes (the PGN says which). Inline: every received frame is decoded, and in
// the receiver's frame path the fields it does not read are not written. Cost (g++ 12 -O3, x86-64): about 40
// instructions for a frame that decodes, 7 of the 9 CRC-8 steps as table lookups (the data ID's two are one
// lookup, kNativeIdCrc).
[[nodiscard]] DecodeStatus decode(const CanFrame& in, NativeSample& m);
[[nodiscard]] EncodeStatus encode(const NativeSensorInfo& m, CanFrame& out);
[[nodiscard]] DecodeStatus decode(const CanFrame& in, NativeSensorInfo& m);

namespace detail {
// The CRC-8 register after the data ID (PGN low byte, PGN bits 8..15; e2e.hpp) of PGN 0xFF10 + k, k = 0..6
// (the native rate and angle PGNs; k = 3 is none): the first two of a native sample's CRC steps, done once.
struct NativeIdCrc {
  std::uint8_t v[kPgnNativeAngle + kAxisCount - kPgnNativeRate];
};
constexpr NativeIdCrc make_native_id_crc() {
  NativeIdCrc t{};
  for (std::uint32_t k = 0; k < sizeof t.v; ++k) {
    const std::uint32_t pgn = kPgnNativeRate + k;
    const std::uint8_t id[2] = {static_cast<std::uint8_t>(pgn & 0xFFu), static_cast<std::uint8_t>((pgn >> 8) & 0xFFu)};
    t.v[k] = crc8_j1850_update(kCrc8J1850Init, id, 2);
  }
  return t;
}
inline constexpr NativeIdCrc kNativeIdCrc = make_native_id_crc();
}  // namespace detail

// The native sample's fields from its data bytes read little-endian (bits::load_le64), for decode() and for a
// receiver's common path that reads only these (native_crc_ok()).
constexpr std::int32_t native_rate_counts(std::uint64_t w) { return static_cast<std::int32_t>(bits::sign_extend(bits::get(w, 0, 24), 24)); }
constexpr std::uint32_t native_sequence(std::uint64_t w) { return static_cast<std::uint32_t>(bits::get(w, 24, 24)); }
// The saturated, invalid and initialising bits (48..50) in place: zero for a plain sample.
inline constexpr std::uint64_t kNativeStatusBits = std::uint64_t{7} << 48;

// The CRC-8 of a native sample frame of PGN 0xFF10 + k (k = 0..6, not 3; the caller has checked the PGN, the
// extended flag and the DLC): decode()'s last check. A receiver's common path reads a rate frame (k = axis) with
// this and the two fields above, without decode()'s structure: decode() of such a frame is kOk with those fields.
inline bool native_crc_ok(const CanFrame& in, std::uint32_t k) {
  const std::uint8_t reg = crc8_j1850_update7(detail::kNativeIdCrc.v[k], in.data);
  return static_cast<std::uint8_t>(reg ^ kCrc8J1850XorOut) == in.data[7];
}

inline DecodeStatus decode(const CanFrame& in, NativeSample& m) {
  if (!in.extended || in.id > kEffMask) return DecodeStatus::kUnknownId;
  // PGN - 0xFF10 without the J1939 PDU1 masking: a PDU1 identifier (PF < 240) is outside 0xFF10..0xFF16 either way.
  const std::uint32_t k = ((in.id >> 8) & 0x3FFFFu) - kPgnNativeRate;
  if (k >= sizeof detail::kNativeIdCrc.v) return DecodeStatus::kUnknownId;
  if (in.dlc != 8) return DecodeStatus::kWrongDlc;
  if (k == kPgnNativeAngle - 1 - kPgnNativeRate) return DecodeStatus::kUnknownId;  // 0xFF13: between rate and angle
  if (!native_crc_ok(in, k)) return DecodeStatus::kBadCrc;
  // Every field written once, straight into `m` (untouched on every error return above).
  const std::uint64_t w = bits::load_le64(in.data);
  const bool rate = k < kAxisCount;
  m.kind = rate ? NativeKind::kRate : NativeKind::kAngle;
  m.axis = static_cast<std::uint8_t>(rate ? k : k - (kPgnNativeAngle - kPgnNativeRate));
  m.rate_counts = rate ? native_rate_counts(w) : 0;
  m.angle_counts = rate ? 0U : static_cast<std::uint32_t>(bits::get(w, 0, 24));
  m.sequence = native_sequence(w);
  m.saturated = bits::get(w, 48, 1) != 0;
  m.invalid = bits::get(w, 49, 1) != 0;
  m.initialising = bits::get(w, 50, 1) != 0;
  m.priority = static_cast<std::uint8_t>((in.id >> 26) & 0x7u);
  m.source_address = static_cast<std::uint8_t>(in.id & 0xFFu);
  return DecodeStatus::kOk;
}

// Difference of two 24-bit wrapping values as a signed count in -2^23..2^23-1 (angle deltas, sequence deltas).
constexpr std::int32_t wrap_delta24(std::uint32_t newer, std::uint32_t older) {
  const std::uint32_t d = (newer - older) & kSequenceMask;
  return d >= (1u << 23) ? static_cast<std::int32_t>(d) - static_cast<std::int32_t>(kSequenceModulus)
                         : static_cast<std::int32_t>(d);
}

// Extends a 24-bit wrapping angle counter into a 64-bit running angle: previous + wrap_delta24(raw, previous).
constexpr std::int64_t unwrap_angle24(std::int64_t previous, std::uint32_t raw24) {
  const std::uint32_t prev24 = static_cast<std::uint32_t>(previous) & kSequenceMask;
  return previous + wrap_delta24(raw24, prev24);
}

}  // namespace driftwatch::protocol
