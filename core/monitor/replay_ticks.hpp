// The wall-clock ticks of a recorded frame stream, so that a replay drives Monitor::tick() exactly as the
// daemon's timer would have: on the grid first frame + k * tick_period, each tick before the first frame
// stamped at or after it, and one more after the last frame (so that the last block's verdicts are
// published). Shared by `driftwatch --replay` (firmware/replay.cpp) and the Cortex-M4 image's recorded stream
// (firmware/baremetal/monitor_cm4.cpp), so that both send the same frames for the same log. O(1) per frame
// plus one call per due tick; 24 bytes; frames must come in time order (the caller checks).
#pragma once

#include <cstdint>

namespace driftwatch::monitor {

class ReplayTicks {
 public:
  // tick_period_ns: period_ns(config.tick_period_s), > 0 for every configuration Monitor::init() takes (a
  // non-positive one is taken as 1 ns rather than looping forever).
  explicit ReplayTicks(std::int64_t tick_period_ns) : period_ns_(tick_period_ns > 0 ? tick_period_ns : 1) {}

  // Before the frame stamped t_ns: tick(t) for every tick due at or before it.
  template <typename Tick>
  void before_frame(std::int64_t t_ns, Tick&& tick) {
    if (!started_) {
      started_ = true;
      next_ns_ = t_ns;  // the daemon's timer runs before the first frame arrives
    }
    while (next_ns_ <= t_ns) {
      tick(next_ns_);
      next_ns_ += period_ns_;
    }
  }
  // After the last frame: the one tick that follows it (none for an empty stream).
  template <typename Tick>
  void finish(Tick&& tick) {
    if (started_) tick(next_ns_);
  }

 private:
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;
  bool started_ = false;
};

}  // namespace driftwatch::monitor
