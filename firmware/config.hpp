// The daemon's configuration: one INI (or flat TOML) file read with CLI11's config reader, validated at
// start. Every error names the key ("[section] key") and the problem. Unknown sections and keys are
// errors (a typo must not silently fall back to a default). firmware/driftwatch.ini is the annotated example.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "health/axis_monitor.hpp"
#include "health_line.hpp"

namespace driftwatch::firmware {

enum class InputFormat : std::uint8_t { kNativeRate = 0, kAri = 1 };

// [telemetry]: what the daemon publishes besides the health frames (docs/driftwatch.md, "Telemetry").
struct TelemetryConfig {
  double period_s = 10.0;          // SF report period, s; 0: no SF telemetry and no model-parameter frames
  std::uint8_t order_mask = 0x3;   // orders reported: bit N-1 set = D^N (default N = 1, 2)
  bool live = true;                // windows reported: the sliding-window estimate ...
  bool cumulative = true;          // ... and the estimate over all samples since the first start
  bool model_params = true;        // the reference model's parameters (PGN 0xFF31) at the start of each report
  double max_frames_per_s = 25.0;  // cap on SF + model frames, frames/s (a report that needs more is an error)
};

struct DaemonConfig {
  // [can]
  std::string iface = "can0";
  int sensor_address = -1;        // -1: any source address
  std::uint8_t monitor_address = 0x80;
  int rcvbuf_bytes = 1 << 20;     // socket receive buffer request (the kernel doubles it)
  double rx_coalesce_s = 0.002;   // after a short drain, wait this long before the next (0: none)
  // [sensor]
  InputFormat input = InputFormat::kNativeRate;
  unsigned axes = 3;              // 1..3
  double rate_hz = 1000.0;        // sample rate of the sensor frames
  double rate_lsb_rad_s = 1e-6;   // rad/s per rate count (native frames; ARI is 1/128 deg/s)
  // Plausibility of native samples (docs/driftwatch.md, "Implausible and conflicting frames"); 0: no check.
  double full_scale_rad_s = 0.0;  // |rate| beyond this is no sample (the sensor saturates below it)
  double max_step_rad_s = 1.0;    // a step beyond this per sample is taken only when the next frame confirms it
  // [model]
  std::string model_file;         // reference model JSON (driftlab fit --json, or the plain shape)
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
  // [state]
  std::string state_file;         // empty: no persistence
  double state_period_s = 60.0;
  bool reset_cumulative = false;  // start with empty estimates, keeping the state's sample indices
  // [gpio]
  std::string gpio_chip;          // empty: no health line
  std::string gpio_line;
  bool gpio_active_low = false;
  hal::HealthLineMode gpio_mode = hal::HealthLineMode::kLevel;
  // [log]
  std::string status_file;        // optional: counters and flags written here periodically and at exit
  double status_period_s = 1.0;
  bool verbose = false;
};

// Parses INI/TOML text (CLI11 ConfigINI). Returns "" on success, else "config <where>: [section] key:
// <problem>". `where` is used in messages (the file name).
std::string parse_config(const std::string& text, const std::string& where, DaemonConfig& out);
// The largest configuration file read (the example is ~5 KiB).
inline constexpr std::size_t kMaxConfigBytes = 1U << 20;
// Reads a file and parses it; a missing or unreadable file, one that is not a regular file (a FIFO, a device,
// a directory) or one larger than kMaxConfigBytes is an error naming the path.
std::string load_config(const std::string& path, DaemonConfig& out);

}  // namespace driftwatch::firmware
