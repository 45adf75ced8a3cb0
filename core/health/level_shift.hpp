// Attribution of level shifts at a long-tau check: how much of the live D^N(tau) sits in one or two short
// stretches of time (a bias step, the start or end of a stuck output) rather than in every part of the window
// (rate random walk, flicker). docs/driftwatch.md, "Level shifts".
//
// Why D^N alone cannot tell them apart: a rate step of b at t0 adds to the angle b (t - t0)+, so the second
// increment d^2 Phi(t, tau) = Phi(t + 2 tau) - 2 Phi(t + tau) + Phi(t) is a triangle of peak b tau over the
// 2 tau of starts before t0 (zero elsewhere). Summed over increments starting every delta s, it adds
//   sum (d^2)^2 ~= (2/3) b^2 tau^3 / delta      (at most that plus b^2 tau^2: a unimodal function's samples)
// to the live window's sum, i.e. (2/3) b^2 tau^3 / T to D^2(tau) for a window of T s: the tau^3 of rate random
// walk (D^2 = (2/3) K^2 tau^3), as if K^2 = b^2 / T. What differs is WHERE the sum sits: a step puts it into the
// increments completed within N m samples after t0; a walk (or flicker, or white noise) spreads it over the
// whole window.
//
// The rule. Every evaluation block of B samples contributes (sum of (d^N)^2, count) of the increments it
// completed at the check's (N, m) (differences of the cumulative sums, so exact and cheap). Over the blocks
// that cover the live window (newest first until their counts reach its count; of the oldest, the part in the
// window: the live totals minus the newer blocks), a run is k = ceil(N m / B) + 1
// consecutive blocks (a single shift's increments fall in at most k). The largest run by sum is a level shift
// when its mean square per increment exceeds `min_ratio` times that of the rest of the window. Two shifts (a
// stuck stretch's start and end) lift each other's rest, so the largest run and the largest disjoint one are
// first tested together, each against the rest without both; failing that, the largest alone. The
// concentrated part
//   X = sum over accepted runs (S_run - C_run * S_rest / C_rest) / C_live      (rad^2, like D^N)
// is what the level shifts add to the live D^N beyond the rest's level; the long-tau checks add it to their
// expectation (AxisMonitor), so a step or a stuck stretch explains its own excess, and an excess spread over
// the window (a walk, flicker) still raises rrw / bias_instability.
//
// min_ratio: for a stationary noise the run's mean square is a chi-square mean of nu_run degrees of freedom
// over the rest's; at the rrw check (N m ~ B) nu_run is about 4 (k B / (N m) spans of the increment, x 1.5
// for overlap), and P(chi2_4 / 4 > 8) = P(chi2_4 > 32) = 17 e^-16 = 2e-6 per run, so with 8 a walk's run is
// taken for a shift about once in 2.5e4 evaluations of a window of 20 runs (an ideal chi-square; a walk's
// blocks are correlated, and measured the rule cost 13 of 354 raised evaluations with W = 4096, none with
// W = 32 768: docs/driftwatch.md); a shift that lifts D^2 by r times the rest's level over a window
// of n blocks makes the ratio about 1 + r n / k (a step of 0.01 rad/s in the vcan tests: r ~ 150).
// A stuck run's start and end are level shifts whose instants the stuck rule already knows: when the window
// holds such a block, the stretch from it to the k - 1 blocks after the newest one is taken as the shifts'
// part without the ratio test (also a small offset of the stuck value, which the ratio test would miss).
// Limits: a shift smaller than that (ratio < min_ratio) is not attributed; with fewer than k + 1 blocks in the
// window nothing is; blocks beyond kLevelShiftBlocks are forgotten (the window's oldest part then has no runs;
// its sum still counts in the rest). Not persisted: after a resume the window's old part has no blocks.
//
// Fixed size, no heap, no I/O, O(1) stack. Per evaluation O(n k) with n <= kLevelShiftBlocks. State: 13 * kLevelShiftBlocks
// + 16 bytes (1 680 B) per check.
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::health {

// The ring's capacity in evaluation blocks; covers a live window of up to (kLevelShiftBlocks - 2) * B / 2
// angle points (63 * B: W = 63 000 with B = 1 000).
inline constexpr std::size_t kLevelShiftBlocks = 128;

// What one evaluation tells the level-shift rule about one long-tau check.
struct LevelShiftInput {
  bool valid = false;                // false: nothing pushed (the block is skipped, e.g. the first after a resume)
  double block_sumsq = 0.0;          // sum of (d^N)^2 of the increments completed in this block, in rad^2
  std::uint64_t block_count = 0;     // how many
  double live_sumsq = 0.0;           // the live window's sum, rad^2 (= D^N * count)
  std::uint64_t live_count = 0;      // the live window's count
  std::uint32_t span_samples = 0;    // N * m: samples one increment spans
};

class LevelShiftTracker {
 public:
  void reset() { *this = LevelShiftTracker{}; }

  // Records this evaluation's block (if valid) and returns the concentrated part X of the live D^N, rad^2
  // (0 when no run qualifies). block_samples >= 1, min_ratio > 1.
  // `known_shift`: the block holds a level shift found otherwise (a stuck run's start or end, AxisMonitor).
  double update(const LevelShiftInput& in, std::uint32_t block_samples, double min_ratio, bool known_shift = false) {
    if (!in.valid) return 0.0;
    head_ = (head_ + 1U) % kLevelShiftBlocks;
    sumsq_[head_] = in.block_sumsq;
    known_[head_] = known_shift;
    count_[head_] = in.block_count > 0xFFFFFFFFULL ? 0xFFFFFFFFU : static_cast<std::uint32_t>(in.block_count);
    if (size_ < kLevelShiftBlocks) ++size_;
    return concentrated(in, block_samples, min_ratio);
  }

  std::size_t blocks() const { return size_; }

 private:
  struct Run {
    std::size_t first = 0;  // age of its newest block (0 = the newest block)
    double sumsq = 0.0;
    double count = 0.0;
    bool found = false;
  };

  // The live window's blocks: ages [0, n); the oldest one, age n - 1, only in part when `partial` (its live
  // increments are its newest ones: their sum and count are what the live totals leave after the others).
  struct View {
    std::size_t n = 0;
    bool partial = false;
    double partial_sumsq = 0.0;
    double partial_count = 0.0;
  };

  std::size_t at(std::size_t age) const { return (head_ + kLevelShiftBlocks - age) % kLevelShiftBlocks; }
  double sum_of(const View& v, std::size_t age) const { return v.partial && age + 1U == v.n ? v.partial_sumsq : sumsq_[at(age)]; }
  double count_of(const View& v, std::size_t age) const {
    return v.partial && age + 1U == v.n ? v.partial_count : static_cast<double>(count_[at(age)]);
  }

  // The run of k blocks with the largest sum among ages [0, n), not overlapping `avoid` (if found).
  Run largest_run(const View& v, std::size_t k, const Run& avoid) const {
    Run best;
    for (std::size_t first = 0; first + k <= v.n; ++first) {
      if (avoid.found && first < avoid.first + k && avoid.first < first + k) continue;
      Run r;
      r.first = first;
      r.found = true;
      for (std::size_t j = first; j < first + k; ++j) {
        r.sumsq += sum_of(v, j);
        r.count += count_of(v, j);
      }
      if (!best.found || r.sumsq > best.sumsq) best = r;
    }
    return best;
  }

  // Accepted when its mean square per increment exceeds min_ratio times the rest's (sum and count outside
  // the accepted runs, from the live totals).
  static bool accepted(const Run& r, double rest_sumsq, double rest_count, double min_ratio) {
    if (!r.found || !(r.count > 0.0) || !(rest_count > 0.0)) return false;
    const double rest = rest_sumsq > 0.0 ? rest_sumsq / rest_count : 0.0;
    return r.sumsq / r.count > min_ratio * rest;
  }

  double concentrated(const LevelShiftInput& in, std::uint32_t block_samples, double min_ratio) const {
    if (in.live_count == 0U || !(in.live_sumsq > 0.0)) return 0.0;
    const std::uint32_t b = block_samples == 0U ? 1U : block_samples;
    const std::size_t k = static_cast<std::size_t>((in.span_samples + b - 1U) / b) + 1U;
    // The blocks of the live window, newest first; the oldest is usually in it only in part (the window rotates
    // every W points, not at block ends).
    View v;
    std::uint64_t covered = 0;
    double covered_sumsq = 0.0;
    while (v.n < size_ && covered + count_[at(v.n)] <= in.live_count) {
      covered += count_[at(v.n)];
      covered_sumsq += sumsq_[at(v.n)];
      ++v.n;
    }
    if (v.n < size_ && covered < in.live_count) {
      v.partial = true;
      v.partial_count = static_cast<double>(in.live_count - covered);
      const double left = in.live_sumsq - covered_sumsq;
      v.partial_sumsq = left > 0.0 ? (left < sumsq_[at(v.n)] ? left : sumsq_[at(v.n)]) : 0.0;
      ++v.n;
    }
    const std::size_t n = v.n;
    if (n < k + 1U) return 0.0;
    const double live_count = static_cast<double>(in.live_count);
    // Known shifts: the stretch from the oldest marked block (and the one before it: a stuck run is marked when
    // it reaches its length, up to a block after it began) to k - 1 blocks after the newest holds their
    // increments; it is taken without the ratio test.
    // A mark up to k - 1 blocks older than the window still has increments in it.
    const std::size_t reach = n + k - 1U < size_ ? n + k - 1U : size_;
    std::size_t newest_mark = reach;
    std::size_t oldest_mark = reach;
    for (std::size_t age = 0; age < reach; ++age) {
      if (!known_[at(age)]) continue;
      if (newest_mark == reach) newest_mark = age;
      oldest_mark = age;
    }
    const std::size_t first = newest_mark + 1U >= k ? newest_mark + 1U - k : 0U;
    if (newest_mark < reach && first < n) {
      const std::size_t last = oldest_mark + 1U < n ? oldest_mark + 1U : n - 1U;
      double s = 0.0;
      double c = 0.0;
      for (std::size_t age = first; age <= last; ++age) {
        s += sum_of(v, age);
        c += count_of(v, age);
      }
      const double rest_count = live_count - c;
      const double rest_sumsq = in.live_sumsq - s;
      const double rest = rest_count > 0.0 && rest_sumsq > 0.0 ? rest_sumsq / rest_count : 0.0;
      const double x = s - c * rest;
      return x > 0.0 ? x / live_count : 0.0;
    }
    const Run none;
    const Run r1 = largest_run(v, k, none);
    const Run r2 = largest_run(v, k, r1);
    // Two shifts (a stuck stretch's start and end) are judged together against the rest without both: each
    // lifts the other's rest.
    double s = r1.sumsq + r2.sumsq;
    double c = r1.count + r2.count;
    const bool both = accepted(r1, in.live_sumsq - s, live_count - c, min_ratio) && accepted(r2, in.live_sumsq - s, live_count - c, min_ratio);
    if (!both) {
      if (!accepted(r1, in.live_sumsq - r1.sumsq, live_count - r1.count, min_ratio)) return 0.0;
      s = r1.sumsq;
      c = r1.count;
    }
    const double rest_count = live_count - c;
    const double rest_sumsq = in.live_sumsq - s;
    const double rest = rest_count > 0.0 && rest_sumsq > 0.0 ? rest_sumsq / rest_count : 0.0;
    const double x = s - c * rest;
    return x > 0.0 ? x / live_count : 0.0;
  }

  double sumsq_[kLevelShiftBlocks] = {};
  std::uint32_t count_[kLevelShiftBlocks] = {};
  bool known_[kLevelShiftBlocks] = {};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace driftwatch::health
