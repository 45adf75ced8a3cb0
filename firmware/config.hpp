// The daemon's configuration: one INI (or flat TOML) file read with CLI11's config reader, validated at
// start. Every error names the key ("[section] key") and the problem. Unknown sections and keys are
// errors (a typo must not silently fall back to a default). firmware/driftwatch.ini is the annotated example.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "health_line.hpp"
#include "monitor/config.hpp"
#include "monitor/period.hpp"

namespace driftwatch::firmware {

using monitor::InputFormat;
using monitor::TelemetryConfig;
using monitor::kMaxPeriodS;
using monitor::period_ns;

// The monitor's configuration (core/monitor/config.hpp: sensor, estimator, health, telemetry) and the Linux
// side around it.
struct DaemonConfig : monitor::Config {
  // [can]
  std::string iface = "can0";
  int rcvbuf_bytes = 1 << 20;     // socket receive buffer request (the kernel doubles it)
  double rx_coalesce_s = 0.002;   // after a short drain, wait this long before the next (0: none)
  // [model]
  std::string model_file;         // reference model JSON (driftlab fit --json, or the plain shape)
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
