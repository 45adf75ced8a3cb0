// The frames the core monitor sends for tests/cross/monitor_scenario.hpp, computed on x86-64 (g++ 12,
// Release): their count and FNV-1a 64 digest. tests/cross/test_golden_monitor.cpp checks them on every Linux
// target, firmware/baremetal/monitor_cm4.cpp on the Cortex-M4. A change of the monitor's output (a new frame,
// another flag decision, another value) changes them on purpose; then re-run test_cross_golden_monitor, which
// prints the new figures, and update both after checking why they changed.
#pragma once

#include <cstdint>

namespace driftwatch::golden_monitor {

inline constexpr std::uint64_t kGoldenFrames = 1009;
inline constexpr std::uint64_t kGoldenDigest = 0x5B787641AF44299BULL;

}  // namespace driftwatch::golden_monitor
