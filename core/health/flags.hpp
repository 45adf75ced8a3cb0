// Health levels and the flags the daemon publishes per axis (one table: names used in config keys, logs,
// docs and the CAN health frame's field order).
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::health {

enum class Level : std::uint8_t { kNominal = 0, kDegraded = 1, kFault = 2 };

enum class Flag : std::uint8_t {
  kArw = 0,          // white rate: D^2 at a short tau above the reference model's
  kBiasInstability,  // flicker floor: D^2 at the floor's tau above the reference
  kRrw,              // rate random walk: D^2 at a long tau above the reference
  kRamp,             // rate ramp: mean of d^2 / tau^2 outside the reference a2 +- tolerance
  kBiasRange,        // bias: mean of d^1 / tau outside the reference a1 +- tolerance
  kFramesLost,       // sequence gaps, socket overflow, rejected (malformed / bad CRC) frames
  kSilent,           // no sensor frame for longer than the timeout
  kStuck,            // the same raw output for too many consecutive samples
  kSaturation,       // samples at or beyond full scale
  kBusErrors,        // controller error frames (bus-off, error-passive), interface down or gone
  kIntegrity,        // frames repeating a recent sample's sequence with another value (a second sender)
  kCount
};

inline constexpr std::size_t kFlagCount = static_cast<std::size_t>(Flag::kCount);
// Flags from here on judge the data path (counts over a block, a timeout, a run length), the ones before it
// the drift estimates; they get separate raise_after defaults (AxisMonitorConfig).
inline constexpr std::size_t kFirstDataFlag = static_cast<std::size_t>(Flag::kFramesLost);

inline constexpr const char* kFlagNames[kFlagCount] = {"arw",         "bias_instability", "rrw",    "ramp",
                                                       "bias_range",  "frames_lost",      "silent", "stuck",
                                                       "saturation",  "bus_errors",       "integrity"};

constexpr const char* name(Flag f) { return kFlagNames[static_cast<std::size_t>(f)]; }
constexpr const char* name(Level l) {
  return l == Level::kNominal ? "nominal" : (l == Level::kDegraded ? "degraded" : "fault");
}
constexpr Level worse(Level a, Level b) { return static_cast<std::uint8_t>(a) >= static_cast<std::uint8_t>(b) ? a : b; }

// All flags of one axis.
struct AxisFlags {
  Level level[kFlagCount] = {};

  Level& operator[](Flag f) { return level[static_cast<std::size_t>(f)]; }
  Level operator[](Flag f) const { return level[static_cast<std::size_t>(f)]; }
  Level overall() const {
    Level w = Level::kNominal;
    for (Level l : level) w = worse(w, l);
    return w;
  }
  bool operator==(const AxisFlags& o) const {
    for (std::size_t i = 0; i < kFlagCount; ++i)
      if (level[i] != o.level[i]) return false;
    return true;
  }
  bool operator!=(const AxisFlags& o) const { return !(*this == o); }
};

}  // namespace driftwatch::health
