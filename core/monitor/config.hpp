// What the monitor (monitor.hpp) is configured with: the sensor, the estimator ladder, the health checks and
// the telemetry. Plain values, no strings; the daemon's configuration (firmware/config.hpp) extends it with
// the Linux side (interface, files, GPIO) and fills it from its INI file, where every key is documented
// (firmware/driftwatch.ini).
#pragma once

#include <cstdint>

#include "health/axis_monitor.hpp"
#include "model/components.hpp"

namespace driftwatch::monitor {

enum class InputFormat : std::uint8_t { kNativeRate = 0, kAri = 1 };

// The most axes a monitor watches (the ARI frame's three; a native frame's axis field beyond it is foreign).
inline constexpr unsigned kMaxAxes = 3;

// [telemetry]: what the monitor publishes besides the health frames (docs/driftwatch.md, "Telemetry").
struct TelemetryConfig {
  double period_s = 10.0;          // SF report period, s; 0: no SF telemetry and no model-parameter frames
  std::uint8_t order_mask = 0x3;   // orders reported: bit N-1 set = D^N (default N = 1, 2)
  bool live = true;                // windows reported: the sliding-window estimate ...
  bool cumulative = true;          // ... and the estimate over all samples since the first start
  bool model_params = true;        // the reference model's parameters (PGN 0xFF31) at the start of each report
  double max_frames_per_s = 25.0;  // cap on SF + model frames, frames/s (a report that needs more is an error)
};

struct Config {
  // [can]
  int sensor_address = -1;        // -1: any source address
  std::uint8_t monitor_address = 0x80;
  // [sensor]
  InputFormat input = InputFormat::kNativeRate;
  unsigned axes = 3;              // 1..kMaxAxes
  double rate_hz = 1000.0;        // sample rate of the sensor frames
  double rate_lsb_rad_s = 1e-6;   // rad/s per rate count (native frames; ARI is 1/128 deg/s)
  // Plausibility of native samples (docs/driftwatch.md, "Implausible and conflicting frames"); 0: no check.
  double full_scale_rad_s = 0.0;  // |rate| beyond this is no sample (the sensor saturates below it)
  double max_step_rad_s = 1.0;    // a step beyond this per sample is taken only when the next frame confirms it
  // [estimator]
  std::uint32_t max_m = 4096;     // octave ladder 1, 2, 4, ... max_m (power of two)
  std::uint32_t overlap_p = 0;    // 0: full overlap
  std::uint32_t live_window_points = 8192;
  // [health]
  double publish_period_s = 0.1;  // health frames per axis at this period and on every change
  double tick_period_s = 0.05;    // wall-clock tick: silence, bus, publishing
  std::uint32_t arw_m = 4;        // D^2 at tau = arw_m * tau0 (short tau: white rate dominates)
  std::uint32_t bias_instability_m = 128;
  std::uint32_t rrw_m = 1024;
  std::uint32_t ramp_m = 1024;    // mean of d^2 at this m gives the ramp a2
  std::uint32_t bias_m = 1;       // mean of d^1 at this m gives the bias a1
  double confidence = 0.95;       // of the intervals the rules compare
  health::AxisMonitorConfig monitor{};
  // [telemetry]
  TelemetryConfig telemetry{};
};

// How well the reference model file says each parameter is known; sent in the state field of the
// model-parameter frames (PGN 0xFF31). A parameter is poorly constrained when the fit marked it "unresolved"
// or its standard error is not below its magnitude (|value| <= 1 sigma: the data cannot tell it from zero).
// A plain-shape file carries no uncertainty, so nothing in it is poorly constrained.
struct ReferenceQuality {
  bool poorly_constrained[model::kComponentCount][model::kMaxParams] = {};
};

}  // namespace driftwatch::monitor
