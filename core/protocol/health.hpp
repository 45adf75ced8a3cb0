// Health flags of one axis (PGN 0xFF20 + axis), DLC 8, sent by the monitor (default 10 Hz per axis and on every
// change). Every check is a J1939-style 2-bit Level (0 nominal, 1 degraded, 2 fault, 3 not available):
//   bits  0-1  ARW                     bits  2-3  bias instability     bits  4-5  rate random walk
//   bits  6-7  rate ramp               bits  8-9  bias out of range    bits 10-11 frames lost
//   bits 12-13 sensor silent           bits 14-15 stuck output         bits 16-17 saturation
//   bits 18-19 bus errors              bits 20-21 overall (the monitor's verdict for the axis)
//   bits 22-23 integrity (conflicting frames for one sample; a sender without this check sends 3, not
//              available: the bits were reserved, sent 1)
//   bits 24-47 sample index (u24, the newest sample this verdict covers)
//   bits 48-51 rolling counter (4 bits, +1 per frame of this PGN, wraps 15 -> 0)
//   bits 52-55 reserved (1)
//   bits 56-63 CRC-8 SAE J1850 over [PGN & 0xFF, PGN >> 8 & 0xFF, data 0..6]
#pragma once

#include <cstddef>
#include <cstdint>

#include "protocol/can_frame.hpp"
#include "protocol/pgn.hpp"
#include "protocol/status.hpp"

namespace driftwatch::protocol {

enum class HealthCheck : std::uint8_t {
  kArw = 0,
  kBiasInstability,
  kRateRandomWalk,
  kRateRamp,
  kBiasOutOfRange,
  kFramesLost,
  kSensorSilent,
  kStuckOutput,
  kSaturation,
  kBusErrors,
  kIntegrity,
  kCount
};
inline constexpr std::size_t kHealthCheckCount = static_cast<std::size_t>(HealthCheck::kCount);
// First bit of check i: 2 i, except integrity, added after the overall field (bits 22-23).
constexpr unsigned health_check_bit(std::size_t i) {
  return i == static_cast<std::size_t>(HealthCheck::kIntegrity) ? 22U : static_cast<unsigned>(2U * i);
}

// Signal names as in docs/driftwatch.dbc (suffix _X/_Y/_Z there).
constexpr const char* health_check_name(HealthCheck c) {
  switch (c) {
    case HealthCheck::kArw: return "arw";
    case HealthCheck::kBiasInstability: return "bias_instability";
    case HealthCheck::kRateRandomWalk: return "rate_random_walk";
    case HealthCheck::kRateRamp: return "rate_ramp";
    case HealthCheck::kBiasOutOfRange: return "bias_out_of_range";
    case HealthCheck::kFramesLost: return "frames_lost";
    case HealthCheck::kSensorSilent: return "sensor_silent";
    case HealthCheck::kStuckOutput: return "stuck_output";
    case HealthCheck::kSaturation: return "saturation";
    case HealthCheck::kBusErrors: return "bus_errors";
    case HealthCheck::kIntegrity: return "integrity";
    case HealthCheck::kCount: break;
  }
  return "?";
}

struct HealthFlags {
  std::uint8_t axis = 0;  // 0..2 (in the PGN)
  Level check[kHealthCheckCount] = {};
  Level overall = Level::kNominal;
  std::uint32_t sample_index = 0;  // low 24 bits sent
  std::uint8_t counter = 0;        // 0..15
  std::uint8_t priority = kPriorityHealth;
  std::uint8_t source_address = kDefaultMonitorAddress;

  Level& operator[](HealthCheck c) { return check[static_cast<std::size_t>(c)]; }
  Level operator[](HealthCheck c) const { return check[static_cast<std::size_t>(c)]; }
};

// kOutOfRange: axis > 2, counter > 15, a Level > 3.
[[nodiscard]] EncodeStatus encode(const HealthFlags& m, CanFrame& out);
// Checks DLC, PGN, CRC. The counter is returned, not judged: feed it to a CounterCheck (counter.hpp).
[[nodiscard]] DecodeStatus decode(const CanFrame& in, HealthFlags& m);

}  // namespace driftwatch::protocol
