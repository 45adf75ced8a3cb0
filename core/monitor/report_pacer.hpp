// Paces a telemetry report so that it never crowds out the health frames: the F frames of one report are
// spread evenly over the report period, and a token bucket caps what any tick may send.
//
//   even spread   frame i (0-based) of a report started at s is due at s + i * period / F
//                 (the first goes out at the start, the last at s + (F - 1) / F * period)
//   token bucket  rate r = max_frames_per_s, depth b = max(1, r * tick_period_s) frames: a tick sends a due
//                 frame only while it holds a whole token. Over ANY interval of length L the sender emits at
//                 most b + r * L frames, also when ticks were delayed and the schedule is behind (it then
//                 catches up at r, not in one burst).
// With F / period <= r (Monitor::init refuses anything else) the bucket never binds while ticks are on time,
// and a report always ends within its period. Time is injected (ns of any monotonic clock); O(1), no heap.
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::monitor {

class ReportPacer {
 public:
  // period_ns > 0, rate > 0 frames/s, depth >= 1 frame.
  void configure(std::int64_t period_ns, double rate_frames_per_s, double depth_frames) {
    period_ns_ = period_ns > 0 ? period_ns : 1;
    rate_ = rate_frames_per_s > 0.0 ? rate_frames_per_s : 1.0;
    depth_ = depth_frames >= 1.0 ? depth_frames : 1.0;
    tokens_ = depth_;
    have_last_ = false;
    frames_ = 0;
    sent_ = 0;
  }

  // Begins a report of `frames` frames at now_ns (the previous one is forgotten).
  void start(std::int64_t now_ns, std::size_t frames) {
    start_ns_ = now_ns;
    frames_ = frames;
    sent_ = 0;
  }

  // How many frames of the report may go now; they are counted as sent.
  std::size_t take(std::int64_t now_ns) {
    if (!have_last_) {
      have_last_ = true;
      last_ns_ = now_ns;
    }
    if (now_ns > last_ns_) {
      tokens_ += rate_ * static_cast<double>(now_ns - last_ns_) * 1e-9;
      if (tokens_ > depth_) tokens_ = depth_;
      last_ns_ = now_ns;
    }
    const std::size_t due = due_by(now_ns);
    std::size_t n = 0;
    while (sent_ < due && tokens_ >= 1.0) {
      tokens_ -= 1.0;
      ++sent_;
      ++n;
    }
    return n;
  }

  // Frames of the report due by now_ns under the even spread (ignoring the bucket).
  std::size_t due_by(std::int64_t now_ns) const {
    if (frames_ == 0 || now_ns < start_ns_) return 0;
    const std::int64_t elapsed = now_ns - start_ns_;
    if (elapsed >= period_ns_) return frames_;
    // elapsed < period (<= 86 400 s in ns < 2^47) times F (< 2^16): no overflow in 64 bits.
    const auto due = static_cast<std::size_t>(static_cast<std::uint64_t>(elapsed) * frames_ / static_cast<std::uint64_t>(period_ns_)) + 1U;
    return due < frames_ ? due : frames_;
  }

  bool done() const { return sent_ >= frames_; }
  std::size_t sent() const { return sent_; }
  std::size_t frames() const { return frames_; }
  std::int64_t started_ns() const { return start_ns_; }
  double depth() const { return depth_; }

 private:
  std::int64_t period_ns_ = 1;
  double rate_ = 1.0;
  double depth_ = 1.0;
  double tokens_ = 1.0;
  std::int64_t last_ns_ = 0;
  bool have_last_ = false;
  std::int64_t start_ns_ = 0;
  std::size_t frames_ = 0;
  std::size_t sent_ = 0;
};

}  // namespace driftwatch::monitor
