// The instants of the periodic health frames: a fixed grid first tick + k * period, so that an axis gets
// exactly 1 / period frames per second on average whatever the tick jitter.
//
// Why a grid: publishing when `now - last >= period` on a tick of period / 2 publishes at the tick after the
// period whenever that tick came a little earlier (relative to its own schedule) than the one that published;
// with real timer jitter that is about half the intervals, which then last 1.5 periods (7.6-7.8 Hz instead of
// 10 Hz measured over vcan). On the grid a late tick delays one frame, never the rate.
//
//   due(now)  true when now >= next - tolerance, tolerance = min(tick, period) / 2: the tick nearest each grid
//             instant publishes, also when it fires a little before the instant (jitter of either sign).
//             Then next += period; a loop stalled for more than a whole period restarts the grid at now.
// Time is injected (ns of any monotonic clock). O(1), 32 bytes, no heap.
#pragma once

#include <cstdint>

namespace driftwatch::monitor {

class PublishGrid {
 public:
  // period_ns > 0; tick_ns > 0 (the caller's tick period).
  void configure(std::int64_t period_ns, std::int64_t tick_ns) {
    period_ns_ = period_ns > 0 ? period_ns : 1;
    const std::int64_t t = tick_ns > 0 && tick_ns < period_ns_ ? tick_ns : period_ns_;
    tolerance_ns_ = t / 2;
    started_ = false;
  }

  // Whether the periodic frame is due at this tick (the first call always is; it anchors the grid).
  bool due(std::int64_t now_ns) {
    if (!started_) {
      started_ = true;
      next_ns_ = now_ns + period_ns_;
      return true;
    }
    if (now_ns < next_ns_ - tolerance_ns_) return false;
    next_ns_ += period_ns_;
    if (now_ns >= next_ns_) next_ns_ = now_ns + period_ns_;
    return true;
  }

  std::int64_t next_ns() const { return next_ns_; }

 private:
  std::int64_t period_ns_ = 1;
  std::int64_t tolerance_ns_ = 0;
  std::int64_t next_ns_ = 0;
  bool started_ = false;
};

}  // namespace driftwatch::monitor
