// Health of one gyro axis: the drift flags (live estimates against the reference model) and the data
// flags (lost frames, silence, stuck output, saturation, bus errors, integrity), each with hysteresis.
//
// Fed, never calling out (STYLE 5): samples and lost-frame counts arrive as they are decoded, time arrives
// as an argument (CLOCK_MONOTONIC ns in the daemon, any clock in tests). Fixed size, no heap, no I/O.
//
// The long-tau checks (bias_instability, rrw) compare against the reference corrected for what the shorter taus
// observed (attribute()) and for level shifts in the live window (level_shift.hpp: a bias step or a stuck
// output explains its own excess of D^2 at long tau).
//
// Two cadences:
//  - evaluate_block(obs): every `block_samples` samples of this axis (sample-driven, so an accelerated
//    replay gives the same verdicts as real time). Updates arw, bias_instability, rrw, ramp, bias_range
//    from `obs`, and frames_lost, stuck, saturation, integrity from the counts of the block.
//  - tick(now_ns, bus): on the daemon's wall-clock timer. Updates silent (no sample for longer than
//    silent_timeout_ns) and bus_errors (the bus-level verdict, the same for every axis).
//
// Detection bound in samples, for a fault that starts at sample s0 and is large enough to cross its band
// (raise_after of the flag in question; defaults: 3 for drift flags, 1 for data flags):
//   data flags (frames_lost, stuck, saturation):  (raise_after + 1) * block_samples
//     (stuck: plus stuck_samples, the run that defines it)
//   drift flags: 2 * live_window_points + (raise_after + 1) * block_samples, where live_window_points is
//     the estimator's sliding window (the window is entirely post-fault after 2W points).
//   silent: silent_timeout_ns + raise_after ticks (wall time).
// Clearing after recovery takes clear_after evaluations more (plus the window refill for drift flags).
// Cost: O(1) per sample (on_samples(): a compare per sample while no neighbours repeat); per evaluation
// O(kFlagCount) plus the level-shift runs, O(n k) (level_shift.hpp).
// State: sizeof(AxisMonitor), about 3.8 KB (two LevelShiftTrackers of 1 680 B and ~ 400 B of flags, config).
#pragma once

#include <cstddef>
#include <cstdint>

#include "health/flags.hpp"
#include "health/hysteresis.hpp"
#include "health/level_shift.hpp"
#include "health/rules.hpp"

namespace driftwatch::health {

// The reference model's values at the checked (order, tau), in the units of the observations.
struct Reference {
  double arw_sf = 0.0;               // D^N at the ARW tau; <= 0 disables the check
  double bias_instability_sf = 0.0;  // D^N at the flicker-floor tau; <= 0 disables
  double rrw_sf = 0.0;               // D^N at the long tau; <= 0 disables
  // Cross-tau attribution (docs/driftwatch.md, "Attribution of the long-tau flags"): the reference model's
  // white-rate (arw component) and flicker-rate (bias_instability component) parts of D^N at the three taus.
  // All 0 (the default): no attribution, every check against its total reference as before.
  double arw_white_sf = 0.0;
  double bias_instability_white_sf = 0.0;
  double bias_instability_flicker_sf = 0.0;
  double rrw_white_sf = 0.0;
  double rrw_flicker_sf = 0.0;
  double ramp_rad_s2 = 0.0;          // a2 of the model (0 when the model has no ramp)
  double bias_rad_s = 0.0;           // a1 of the model
  bool check_ramp = true;
  bool check_bias = true;
};

// Default hysteresis: drift flags raise after 3 evaluations (an estimate near its band must stay beyond it),
// data flags after 1 (their condition is already a count over a block, a run length or a timeout, and a single
// lost frame must be reported); every flag clears after 5.
constexpr HysteresisConfig default_hysteresis(std::size_t flag) {
  return flag < kFirstDataFlag ? HysteresisConfig{3, 5} : HysteresisConfig{1, 5};
}

struct AxisMonitorConfig {
  HysteresisConfig hysteresis[kFlagCount] = {default_hysteresis(0), default_hysteresis(1), default_hysteresis(2),
                                             default_hysteresis(3), default_hysteresis(4), default_hysteresis(5),
                                             default_hysteresis(6), default_hysteresis(7), default_hysteresis(8),
                                             default_hysteresis(9), default_hysteresis(10)};
  RatioBand arw{};
  RatioBand bias_instability{};
  RatioBand rrw{};
  AbsBand ramp_rad_s2{1e-6, 4e-6};
  AbsBand bias_rad_s{1e-3, 4e-3};
  double lost_fault_fraction = 0.01;        // of the block's expected samples
  double saturation_fault_fraction = 0.01;  // of the block's samples
  std::uint32_t block_samples = 1000;       // >= 1
  std::uint32_t stuck_samples = 200;        // a run of identical raw values this long is "stuck"; >= 2
  std::int64_t silent_timeout_ns = 250'000'000;
  // Level shifts (level_shift.hpp): a run of blocks is a shift when its mean square per increment at a
  // long-tau check exceeds this many times the rest of the live window's; > 1.
  double level_shift_ratio = 8.0;
};

// The expectations the long-tau checks compare against, given what the shorter taus observed.
// Scale factors of the reference components (upper / lower confidence bounds, clamped to >= 1 / >= 0):
//   white:   rho_w = (D_a - (ref_a - W_a)) / W_a       from the arw tau (everything else there at its reference)
//   flicker: rho_b = (D_b - (ref_b - W_b - B_b) - rho_w W_b) / B_b   from the bias_instability tau
// Expected D^N when only the white (and, for rrw, the flicker) level changed:
//   E_b = ref_b + (rho_w,hi - 1) W_b
//   E_r = ref_r + (rho_w,hi - 1) W_r + (rho_b,hi - 1) B_r,  rho_b,hi from hi_b and rho_w,lo
// Upper bounds of the explaining scales make the expectation as large as the shorter taus allow, so a long-tau
// flag needs an excess that the observed white / flicker level cannot explain at the intervals' confidence.
// Level shifts: the concentrated part X of the live D^N at each long-tau check (level_shift.hpp) is added too,
//   E_b += X_b, E_r += X_r,
// so a bias step or a stuck stretch explains its own excess; an excess spread over the window does not.
struct AttributedReference {
  double bias_instability_sf = 0.0;
  double rrw_sf = 0.0;
  double white_ratio_hi = 1.0;
  double flicker_ratio_hi = 1.0;
  double bias_instability_shift_sf = 0.0;  // X_b, included in bias_instability_sf
  double rrw_shift_sf = 0.0;               // X_r, included in rrw_sf
};

// The live estimates of one evaluation, as confidence intervals for the true values.
struct ModelObservation {
  stats::Interval arw_sf;
  stats::Interval bias_instability_sf;
  stats::Interval rrw_sf;
  stats::Interval ramp_rad_s2;
  stats::Interval bias_rad_s;
  // This block's increments and the live totals at the bias_instability and rrw checks (level shifts).
  LevelShiftInput bias_instability_shift;
  LevelShiftInput rrw_shift;
};

inline AttributedReference attribute(const Reference& r, const ModelObservation& obs) {
  AttributedReference a;
  a.bias_instability_sf = r.bias_instability_sf;
  a.rrw_sf = r.rrw_sf;
  double white_lo = 1.0;
  if (stats::interval_valid(obs.arw_sf) && r.arw_white_sf > 0.0) {
    const double rest = r.arw_sf - r.arw_white_sf;
    const double hi = (obs.arw_sf.high - rest) / r.arw_white_sf;
    const double lo = (obs.arw_sf.low - rest) / r.arw_white_sf;
    a.white_ratio_hi = hi > 1.0 ? hi : 1.0;
    white_lo = lo > 0.0 ? lo : 0.0;
  }
  if (stats::interval_valid(obs.bias_instability_sf) && r.bias_instability_flicker_sf > 0.0) {
    const double rest = r.bias_instability_sf - r.bias_instability_white_sf - r.bias_instability_flicker_sf;
    const double hi = (obs.bias_instability_sf.high - rest - white_lo * r.bias_instability_white_sf) / r.bias_instability_flicker_sf;
    a.flicker_ratio_hi = hi > 1.0 ? hi : 1.0;
  }
  a.bias_instability_sf += (a.white_ratio_hi - 1.0) * r.bias_instability_white_sf;
  a.rrw_sf += (a.white_ratio_hi - 1.0) * r.rrw_white_sf + (a.flicker_ratio_hi - 1.0) * r.rrw_flicker_sf;
  return a;
}

struct AxisMonitorCounters {
  std::uint64_t samples = 0;
  std::uint64_t lost = 0;
  std::uint64_t saturated = 0;
  std::uint64_t stuck_runs = 0;  // runs that reached stuck_samples
  std::uint64_t integrity_faults = 0;
  std::uint64_t evaluations = 0;
  std::uint64_t changes = 0;     // evaluations or ticks that changed any flag
};

class AxisMonitor {
 public:
  AxisMonitor() = default;
  AxisMonitor(const AxisMonitorConfig& config, const Reference& reference) : config_(config), reference_(reference) {}

  void configure(const AxisMonitorConfig& config, const Reference& reference) {
    config_ = config;
    reference_ = reference;
    shift_bi_.reset();
    shift_rrw_.reset();
  }

  // One decoded sample of this axis. Returns true when a block is complete (call evaluate_block()).
  bool on_sample(std::int64_t raw_counts, bool saturated, std::int64_t now_ns) {
    ++counters_.samples;
    last_sample_ns_ = now_ns;
    have_sample_ = true;
    if (saturated) {
      ++block_saturated_;
      ++counters_.saturated;
    }
    run_step(raw_counts);
    ++block_count_;
    return block_count_ >= block_samples();
  }

  // n unsaturated samples in order, the last one at now_ns: the state n calls of on_sample() leave, at O(1)
  // per sample with no branch per sample when no two neighbours are equal (the common case: a stuck run needs
  // equal values). n must not go past the block's end (samples_to_block_end()); returns true when it reaches
  // it (call evaluate_block()).
  bool on_samples(const std::int64_t* raw_counts, std::size_t n, std::int64_t now_ns) {
    if (n == 0U) return false;
    counters_.samples += n;
    last_sample_ns_ = now_ns;
    have_sample_ = true;
    bool repeats = run_length_ > 0 && raw_counts[0] == last_raw_;
    for (std::size_t i = 1; i < n; ++i) repeats |= raw_counts[i] == raw_counts[i - 1U];
    if (repeats || config_.stuck_samples < 2U) {
      for (std::size_t i = 0; i < n; ++i) run_step(raw_counts[i]);
    } else {
      // Every sample starts a run of 1, below stuck_samples: only the run before the first one can end stuck.
      if (run_length_ >= config_.stuck_samples) block_shift_ = true;
      run_length_ = 1;
      last_raw_ = raw_counts[n - 1U];
    }
    block_count_ += static_cast<std::uint32_t>(n);
    return block_count_ >= block_samples();
  }

  // Samples until the current block is complete (>= 1).
  std::uint32_t samples_to_block_end() const {
    return block_count_ < block_samples() ? block_samples() - block_count_ : 1U;
  }

  // Samples this axis should have had but did not (sequence gaps, overflow, rejected frames).
  void on_lost(std::uint64_t n) {
    block_lost_ += n;
    counters_.lost += n;
  }

  // A frame that contradicts one already taken for the same sample (same sequence, another value): the
  // integrity flag is at fault for the block it falls in.
  void on_integrity_fault() {
    ++block_integrity_;
    ++counters_.integrity_faults;
  }

  // Returns true if any flag changed.
  bool evaluate_block(const ModelObservation& obs) {
    const AxisFlags before = flags_;
    set(Flag::kArw, classify_excess(obs.arw_sf, reference_.arw_sf, config_.arw));
    // The long-tau checks against the reference corrected for the white / flicker level seen at shorter taus.
    attributed_ = attribute(reference_, obs);
    const std::uint32_t block = config_.block_samples == 0 ? 1U : config_.block_samples;
    attributed_.bias_instability_shift_sf = shift_bi_.update(obs.bias_instability_shift, block, config_.level_shift_ratio, block_shift_);
    attributed_.rrw_shift_sf = shift_rrw_.update(obs.rrw_shift, block, config_.level_shift_ratio, block_shift_);
    block_shift_ = false;
    attributed_.bias_instability_sf += attributed_.bias_instability_shift_sf;
    attributed_.rrw_sf += attributed_.rrw_shift_sf;
    set(Flag::kBiasInstability, classify_excess(obs.bias_instability_sf, attributed_.bias_instability_sf, config_.bias_instability));
    set(Flag::kRrw, classify_excess(obs.rrw_sf, attributed_.rrw_sf, config_.rrw));
    set(Flag::kRamp, reference_.check_ramp ? classify_offset(obs.ramp_rad_s2, reference_.ramp_rad_s2, config_.ramp_rad_s2) : Level::kNominal);
    set(Flag::kBiasRange, reference_.check_bias ? classify_offset(obs.bias_rad_s, reference_.bias_rad_s, config_.bias_rad_s) : Level::kNominal);
    set(Flag::kFramesLost, classify_count(block_lost_, block_count_ + block_lost_, config_.lost_fault_fraction));
    set(Flag::kSaturation, classify_count(block_saturated_, block_count_, config_.saturation_fault_fraction));
    // A run still going at the end of the block keeps counting into the next one.
    set(Flag::kStuck, block_stuck_ ? Level::kFault : Level::kNominal);
    block_stuck_ = run_length_ >= config_.stuck_samples;
    set(Flag::kIntegrity, block_integrity_ > 0U ? Level::kFault : Level::kNominal);
    block_integrity_ = 0;
    block_count_ = 0;
    block_lost_ = 0;
    block_saturated_ = 0;
    ++counters_.evaluations;
    return note_change(before);
  }

  // Wall-clock tick. `bus` is the bus verdict of this tick. Returns true if any flag changed.
  bool tick(std::int64_t now_ns, Level bus) {
    const AxisFlags before = flags_;
    if (!have_sample_) {
      have_sample_ = true;  // silence is measured from the first tick if no sample ever came
      last_sample_ns_ = now_ns;
    }
    const bool silent = now_ns - last_sample_ns_ > config_.silent_timeout_ns;
    set(Flag::kSilent, silent ? Level::kFault : Level::kNominal);
    set(Flag::kBusErrors, bus);
    return note_change(before);
  }

  const AxisFlags& flags() const { return flags_; }
  const AxisMonitorCounters& counters() const { return counters_; }
  const AxisMonitorConfig& config() const { return config_; }
  const Reference& reference() const { return reference_; }
  // The expectations of the last evaluation's long-tau checks (for logs and tests).
  const AttributedReference& attributed() const { return attributed_; }

 private:
  std::uint32_t block_samples() const { return config_.block_samples == 0 ? 1U : config_.block_samples; }
  // The stuck-run bookkeeping of one sample.
  void run_step(std::int64_t raw_counts) {
    if (run_length_ > 0 && raw_counts == last_raw_) {
      if (run_length_ < 0xFFFFFFFFU) ++run_length_;
    } else {
      if (run_length_ >= config_.stuck_samples) block_shift_ = true;  // a stuck run ended: a level shift
      run_length_ = 1;
      last_raw_ = raw_counts;
    }
    if (run_length_ == config_.stuck_samples) {
      ++counters_.stuck_runs;
      block_shift_ = true;  // a stuck run began (in this block or the one before): a level shift
    }
    if (run_length_ >= config_.stuck_samples) block_stuck_ = true;
  }
  void set(Flag f, Level instant) {
    const auto i = static_cast<std::size_t>(f);
    flags_.level[i] = state_[i].update(instant, config_.hysteresis[i]);
  }
  bool note_change(const AxisFlags& before) {
    if (before == flags_) return false;
    ++counters_.changes;
    return true;
  }

  AxisMonitorConfig config_{};
  Reference reference_{};
  AttributedReference attributed_{};
  LevelShiftTracker shift_bi_{};
  LevelShiftTracker shift_rrw_{};
  FlagState state_[kFlagCount] = {};
  AxisFlags flags_{};
  AxisMonitorCounters counters_{};
  std::int64_t last_raw_ = 0;
  std::int64_t last_sample_ns_ = 0;
  std::uint32_t run_length_ = 0;
  std::uint32_t block_count_ = 0;
  std::uint64_t block_lost_ = 0;
  std::uint64_t block_saturated_ = 0;
  std::uint64_t block_integrity_ = 0;
  bool block_stuck_ = false;
  bool block_shift_ = false;  // a stuck run began or ended in this block
  bool have_sample_ = false;
};

}  // namespace driftwatch::health
