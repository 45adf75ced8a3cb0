// Configured periods (double seconds) as CLOCK_MONOTONIC nanoseconds. Every period key of the configuration
// has a documented range (config.cpp, firmware/driftwatch.ini) whose top is at most kMaxPeriodS, far below the
// 292 years an int64 of nanoseconds holds, so `now_ns + period_ns` cannot overflow in any uptime below 290
// years. A value outside 0 .. kMaxPeriodS (or NaN) is never converted: period_ns() returns -1 for it.
#pragma once

#include <cstdint>

namespace driftwatch::monitor {

inline constexpr double kMaxPeriodS = 7.0 * 86400.0;  // one week

constexpr std::int64_t period_ns(double s) { return s >= 0.0 && s <= kMaxPeriodS ? static_cast<std::int64_t>(s * 1e9) : -1; }

}  // namespace driftwatch::monitor
