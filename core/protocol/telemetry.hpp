// Structure-function telemetry (PGN 0xFF30), fitted-model parameters (PGN 0xFF31) and the heartbeat
// (PGN 0xFF3F), sent by the monitor. DLC 8, counter + CRC-8 as every frame of ours (pgn.hpp).
//
// SF telemetry, one frame per (axis, order, tau, window):
//   bits  0-1  axis (0..2)          bits 2-4 order N (1..4)      bit 5 window (0 cumulative, 1 live)
//   bits  6-7  estimate state (Level: 0 valid, 1 degraded = few terms, 2 fault = overflowed, 3 n/a)
//   bits  8-15 tau index (u8: position on the configured ladder, tau = m[index] * tau0)
//   bits 16-47 D^N(tau) (Eq. 5), IEEE-754 binary32 LE, rad^2 (angle squared, SI); finite, >= 0
//   bits 48-51 rolling counter      bits 52-55 reserved (1)      bits 56-63 CRC-8
//
// Fitted-model parameter, one frame per (axis, component, parameter):
//   bits  0-1  axis (0..2)          bits 2-3 parameter index (0..param_count-1 of the component)
//   bits  4-5  state (Level: 0 fitted, 1 poorly constrained, 2 fit failed, 3 component absent)
//   bits  6-7  reserved (1)
//   bits  8-15 component (model::Component numbering, core/model/components.hpp: 0 bias .. 12 resonance)
//   bits 16-47 value, IEEE-754 binary32 LE, SI unit of that parameter (components.hpp); finite
//   bits 48-51 rolling counter      bits 52-55 reserved (1)      bits 56-63 CRC-8
//
// Heartbeat, 1 Hz:
//   bits  0-31 uptime, u32 seconds
//   bits 32-35 mode (0 starting, 1 warming up, 2 monitoring, 3 degraded input, 4 fault; 5..15 undefined)
//   bits 36-37 overall health (Level, worst over axes)    bits 38-39 reserved (1)
//   bits 40-47 protocol version (kProtocolVersion)
//   bits 48-51 rolling counter      bits 52-55 reserved (1)      bits 56-63 CRC-8
#pragma once

#include <cstdint>

#include "protocol/can_frame.hpp"
#include "protocol/pgn.hpp"
#include "protocol/status.hpp"

namespace driftwatch::protocol {

inline constexpr std::uint8_t kProtocolVersion = 1;
inline constexpr std::uint8_t kMaxSfOrder = 4;

enum class SfWindow : std::uint8_t { kCumulative = 0, kLive = 1 };

struct SfTelemetry {
  std::uint8_t axis = 0;       // 0..2
  std::uint8_t order = 1;      // 1..4
  SfWindow window = SfWindow::kCumulative;
  Level state = Level::kNominal;
  std::uint8_t tau_index = 0;
  float value_rad2 = 0.0f;     // finite, >= 0
  std::uint8_t counter = 0;    // 0..15
  std::uint8_t priority = kPrioritySfTelemetry;
  std::uint8_t source_address = kDefaultMonitorAddress;
};

struct ModelParam {
  std::uint8_t axis = 0;         // 0..2
  std::uint8_t component = 0;    // model::Component value, < model::kComponentCount
  std::uint8_t param_index = 0;  // < model::kComponents[component].param_count
  Level state = Level::kNominal;
  float value = 0.0f;            // SI (components.hpp), finite
  std::uint8_t counter = 0;
  std::uint8_t priority = kPriorityModelParam;
  std::uint8_t source_address = kDefaultMonitorAddress;
};

enum class MonitorMode : std::uint8_t { kStarting = 0, kWarmingUp, kMonitoring, kDegradedInput, kFault };
inline constexpr std::uint8_t kMonitorModeMax = 4;

struct Heartbeat {
  std::uint32_t uptime_s = 0;
  MonitorMode mode = MonitorMode::kStarting;
  Level overall = Level::kNominal;
  std::uint8_t version = kProtocolVersion;
  std::uint8_t counter = 0;
  std::uint8_t priority = kPriorityHeartbeat;
  std::uint8_t source_address = kDefaultMonitorAddress;
};

// kOutOfRange as the layouts say (axis, order, component, parameter index, NaN/inf/negative SF, counter > 15,
// undefined mode). Decoders check DLC, PGN, CRC and the same ranges; counters go to a CounterCheck.
[[nodiscard]] EncodeStatus encode(const SfTelemetry& m, CanFrame& out);
[[nodiscard]] DecodeStatus decode(const CanFrame& in, SfTelemetry& m);
[[nodiscard]] EncodeStatus encode(const ModelParam& m, CanFrame& out);
[[nodiscard]] DecodeStatus decode(const CanFrame& in, ModelParam& m);
[[nodiscard]] EncodeStatus encode(const Heartbeat& m, CanFrame& out);
[[nodiscard]] DecodeStatus decode(const CanFrame& in, Heartbeat& m);

}  // namespace driftwatch::protocol
