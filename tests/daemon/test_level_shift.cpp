// Level shifts at the long-tau checks (core/health/level_shift.hpp): a bias step or a stuck stretch raises
// bias_range / stuck and explains its own excess of D^2 at long tau; a rate random walk, whose excess is spread
// over the live window, still raises rrw. The daemon's monitor (firmware/monitor) fed with frames, time injected.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "daemon_test_config.hpp"
#include "health/level_shift.hpp"
#include "monitor.hpp"
#include "protocol/native.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;

namespace {

// The vcan tests' configuration (tests/vcan/common.sh), one axis, no telemetry.
firmware::DaemonConfig vcan_config() {
  firmware::DaemonConfig c = testing::vcan_daemon_config(1);
  testing::set_vcan_hysteresis(c);
  c.telemetry.period_s = 0.0;
  return c;
}

using testing::nominal_model;  // tests/vcan/model_nominal.json

// Seeds first .. first + n - 1; n = 3, or DRIFTWATCH_SEEDS (the figures in docs/driftwatch.md: 30 and 40).
std::vector<std::uint64_t> seeds(std::uint64_t first) {
  const char* env = std::getenv("DRIFTWATCH_SEEDS");
  const unsigned long n = env != nullptr ? std::strtoul(env, nullptr, 10) : 3UL;
  std::vector<std::uint64_t> out;
  for (unsigned long i = 0; i < (n > 0UL ? n : 3UL); ++i) out.push_back(first + i);
  return out;
}

enum class Fault { kStep, kStuck };

struct Worst {
  health::Level level[health::kFlagCount] = {};
  health::Level operator[](health::Flag f) const { return level[static_cast<std::size_t>(f)]; }
};

// 2W + 1 000 samples of warm-up, then the fault for `fault_samples`, then 30 000 nominal samples (the fault
// leaves the live window and the flags clear). Worst level of every flag from the fault's start on.
Worst run_fault(const firmware::DaemonConfig& c, Fault fault, std::uint32_t fault_samples, std::uint64_t seed) {
  firmware::Monitor mon;
  REQUIRE(mon.init(c, nominal_model(), [](const protocol::CanFrame&) {}).empty());
  sim::SensorEffects fx;
  fx.lsb_rad_s = 1e-6;
  sim::Synth synth(nominal_model(), 1000.0, seed, fx);
  const std::uint32_t start = 2U * c.live_window_points + 1000U;
  const std::uint32_t end = start + fault_samples;
  Worst worst;
  std::int64_t t = 0;
  std::int32_t held = 0;
  for (std::uint32_t i = 0; i < end + 30000U; ++i) {
    auto counts = static_cast<std::int32_t>(synth.next().counts);
    if (i >= start && i < end) {
      if (fault == Fault::kStep) counts += 10000;  // +0.01 rad/s, the vcan fault test's bias step
      if (fault == Fault::kStuck) counts = held;   // the last good value repeated
    } else {
      held = counts;
    }
    protocol::NativeSample s;
    s.rate_counts = counts;
    s.sequence = i & protocol::kSequenceMask;
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    mon.on_frame(f, t += 1'000'000);
    if (i % 50U == 0U) mon.tick(t);
    if (i >= start)
      for (std::size_t k = 0; k < health::kFlagCount; ++k) worst.level[k] = health::worse(worst.level[k], mon.flags(0).level[k]);
  }
  return worst;
}

}  // namespace

TEST_CASE("a bias step raises bias_range, not rrw or bias_instability (without the level-shift rule it raises rrw)",
          "[monitor][attribution][level_shift]") {
  for (const std::uint32_t window : {4096U, 32768U}) {
    firmware::DaemonConfig c = vcan_config();
    c.live_window_points = window;
    if (window > 4096U) c.monitor.block_samples = 1000;
    for (const std::uint64_t seed : seeds(100)) {
      CAPTURE(window, seed);
      const Worst w = run_fault(c, Fault::kStep, 20000, seed);
      CHECK(w[health::Flag::kBiasRange] == health::Level::kFault);
      CHECK(w[health::Flag::kRrw] == health::Level::kNominal);
      CHECK(w[health::Flag::kBiasInstability] == health::Level::kNominal);
      CHECK(w[health::Flag::kArw] == health::Level::kNominal);
    }
    // The control: the same step with the rule off (no run is ever a shift) raises rrw, so the check above
    // can fail.
    firmware::DaemonConfig off = c;
    off.monitor.level_shift_ratio = 1e300;
    CAPTURE(window);
    CHECK(run_fault(off, Fault::kStep, 20000, 11)[health::Flag::kRrw] != health::Level::kNominal);
  }
}

TEST_CASE("a stuck stretch raises stuck, not rrw or bias_instability", "[monitor][attribution][level_shift]") {
  const firmware::DaemonConfig c = vcan_config();
  // 10 s (the vcan fault test's) and 3 s (shorter than the live window: both shifts in it at once).
  for (const std::uint32_t len : {10000U, 3000U}) {
    for (const std::uint64_t seed : seeds(200)) {
      CAPTURE(len, seed);
      const Worst w = run_fault(c, Fault::kStuck, len, seed);
      CHECK(w[health::Flag::kStuck] == health::Level::kFault);
      CHECK(w[health::Flag::kRrw] == health::Level::kNominal);
      CHECK(w[health::Flag::kBiasInstability] == health::Level::kNominal);
    }
  }
}

TEST_CASE("LevelShiftTracker: one concentrated run is a shift, measured exactly, and the same excess spread is not",
          "[health][level_shift]") {
  // 20 blocks of 500 samples at a check with N m = 1024 (runs of k = ceil(1024 / 500) + 1 = 4 blocks). Each block
  // holds 500 increments of mean square 1; a shift adds 600 to the sum of blocks 10..12.
  health::LevelShiftTracker t;
  health::LevelShiftInput in;
  double live = 0.0;
  double x = 0.0;
  for (int b = 0; b < 20; ++b) {
    in.valid = true;
    in.block_count = 500;
    in.block_sumsq = 500.0 + (b >= 10 && b <= 12 ? 200.0 : 0.0);
    live += in.block_sumsq;
    in.live_sumsq = live;
    in.live_count = 500U * static_cast<std::uint64_t>(b + 1);
    in.span_samples = 1024;
    x = t.update(in, 500, 8.0);
  }
  // The best run of 4 blocks holds the 3 shifted ones and one at 500: ratio (1500 + 600 + 500) / 2000 = 1.3:
  // not a shift at min_ratio 8 ...
  CHECK(x == 0.0);
  // ... but at min_ratio 1.2 it is: X = (2600 - 2000 * (10600 - 2600) / 8000) / 10000 = 0.06 (the 600 added, per
  // increment of the window).
  health::LevelShiftTracker t2;
  live = 0.0;
  for (int b = 0; b < 20; ++b) {
    in.block_count = 500;
    in.block_sumsq = 500.0 + (b >= 10 && b <= 12 ? 200.0 : 0.0);
    live += in.block_sumsq;
    in.live_sumsq = live;
    in.live_count = 500U * static_cast<std::uint64_t>(b + 1);
    x = t2.update(in, 500, 1.2);
  }
  CHECK(x == Approx(0.06).epsilon(1e-6));
  // A large shift: 50 000 in one block (a step lifting D^2 about 5x over the window) is one at min_ratio 8; the
  // run holds blocks 9..12 (the largest sum, ties to the newer), the rest is 16 blocks at 1.
  health::LevelShiftTracker t3;
  live = 0.0;
  for (int b = 0; b < 20; ++b) {
    in.block_count = 500;
    in.block_sumsq = 500.0 + (b == 11 ? 50000.0 : 0.0);
    live += in.block_sumsq;
    in.live_sumsq = live;
    in.live_count = 500U * static_cast<std::uint64_t>(b + 1);
    x = t3.update(in, 500, 8.0);
  }
  CHECK(x == Approx(50000.0 / 10000.0).epsilon(1e-6));
  // The same 50 000 spread evenly over all 20 blocks (a walk's excess): no run stands out.
  health::LevelShiftTracker t4;
  live = 0.0;
  for (int b = 0; b < 20; ++b) {
    in.block_count = 500;
    in.block_sumsq = 500.0 + 2500.0;
    live += in.block_sumsq;
    in.live_sumsq = live;
    in.live_count = 500U * static_cast<std::uint64_t>(b + 1);
    x = t4.update(in, 500, 8.0);
  }
  CHECK(x == 0.0);
  // Only the blocks covering the live window are searched: with a live count of 8 blocks the shift 9 blocks
  // back is outside it.
  in.block_sumsq = 3000.0;
  in.live_count = 4000;
  in.live_sumsq = 8 * 3000.0;
  health::LevelShiftTracker t5;
  for (int b = 0; b < 20; ++b) {
    in.block_sumsq = b == 10 ? 200000.0 : 3000.0;
    x = t5.update(in, 500, 8.0);
  }
  CHECK(x == 0.0);
}

TEST_CASE("a real rate random walk increase still raises rrw: its excess is spread over the window",
          "[monitor][attribution][level_shift]") {
  // The attribution test's model with flicker and rate random walk (test_monitor.cpp), rrw PSD x 16: true D^2 at
  // the rrw tau 11.4 x the attributed expectation (closed forms, computed there).
  model::Params strong;
  strong.set(model::Component::kBias, 1e-3);
  strong.set(model::Component::kArw, 1e-4);
  strong.set(model::Component::kBiasInstability, 8e-4);
  strong.set(model::Component::kRrw, 2e-3);
  model::Params feed = strong;
  feed.set(model::Component::kRrw, 8e-3);
  for (const std::uint32_t window : {4096U, 32768U}) {
    firmware::DaemonConfig c = vcan_config();
    c.live_window_points = window;
    if (window > 4096U) c.monitor.block_samples = 1000;
    unsigned raised_all = 0;
    unsigned evaluations_all = 0;
    for (const std::uint64_t seed : seeds(31)) {
      CAPTURE(window, seed);
      firmware::Monitor mon;
      REQUIRE(mon.init(c, strong, [](const protocol::CanFrame&) {}).empty());
      sim::SensorEffects fx;
      fx.lsb_rad_s = 1e-6;
      sim::Synth synth(feed, 1000.0, seed, fx);
      std::int64_t t = 0;
      unsigned raised = 0;
      unsigned evaluations = 0;
      const std::uint32_t warm = 2U * c.live_window_points + 1000U;
      for (std::uint32_t i = 0; i < warm + 40000U; ++i) {
        protocol::NativeSample s;
        s.rate_counts = static_cast<std::int32_t>(synth.next().counts);
        s.sequence = i & protocol::kSequenceMask;
        protocol::CanFrame f;
        REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
        mon.on_frame(f, t += 1'000'000);
        if (i % 50U == 0U) mon.tick(t);
        if (i >= warm && i % c.monitor.block_samples == 0U) {
          ++evaluations;
          if (mon.flags(0)[health::Flag::kRrw] != health::Level::kNominal) ++raised;
        }
      }
      // Raised in most evaluations (measured over 10 seeds: 400 of 400 with W = 32 768, 341 of 800 with W = 4 096,
      // against 400 and 354 without the rule: the live D^2 of a 4 s window of a walk sometimes sits in one stretch).
      CHECK(raised > 0U);
      if (window > 4096U) CHECK(raised * 10U >= evaluations * 8U);
      raised_all += raised;
      evaluations_all += evaluations;
    }
    WARN("W = " << window << ": rrw raised in " << raised_all << " of " << evaluations_all << " evaluations");
  }
}
