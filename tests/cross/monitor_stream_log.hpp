// The golden frame stream of monitor_scenario.hpp as a `candump -L` log: the recorded stream that
// `driftwatch --replay` (tests/daemon/test_replay.cpp) and the Cortex-M4 image (firmware/baremetal, the log
// converted at build time into an array linked into the image) both replay, and whose output frames must be
// the ones recorded in golden_monitor_digest.hpp. Written with hal::format_candump(), read back only through
// hal::parse_candump_line(). Hosted (std::string).
//
// The log file: write_monitor_stream_log OUT (tests/cross/write_monitor_stream_log.cpp; built for the host by
// the Cortex-M4 tree, firmware/baremetal/host/CMakeLists.txt). 35 702 lines, 12 s.
#pragma once

#include <cstdint>
#include <string>

#include "candump.hpp"
#include "monitor_scenario.hpp"

namespace driftwatch::golden_monitor {

inline std::string stream_log(const std::string& iface = "vcan0") {
  std::string out;
  Stream().run(
      [&](const protocol::CanFrame& f, std::int64_t t_ns) {
        out += hal::format_candump(hal::candump_record(static_cast<std::uint64_t>(t_ns), iface, f));
        out += '\n';
      },
      [](std::int64_t) {});
  return out;
}

// The daemon configuration of config() (tests/daemon/test_replay.cpp writes it with a model file holding
// reference()): every key that differs from the daemon's defaults.
inline const char* stream_daemon_config() {
  return "[can]\niface = vcan0\n[sensor]\naxes = 3\nrate_hz = 1000\nrate_lsb_rad_s = 1e-6\n"
         "[estimator]\nmax_m = 512\noverlap_p = 16\nlive_window_points = 2048\n"
         "[health]\narw_m = 4\nbias_instability_m = 64\nrrw_m = 256\nramp_m = 256\nbias_m = 1\nblock_samples = 500\ntick_period_s = 0.05\n"
         "[telemetry]\nperiod_s = 2\nmax_frames_per_s = 200\n";
}
inline const char* stream_reference_json() { return R"({"bias": {"a1": 1e-3}, "arw": {"N": 1e-4}})"; }

}  // namespace driftwatch::golden_monitor
