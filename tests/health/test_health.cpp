// core/health: hysteresis, the rules, the axis and bus monitors. Time is injected, samples are pushed in.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "health/axis_monitor.hpp"
#include "health/bus_monitor.hpp"
#include "health/hysteresis.hpp"
#include "health/rules.hpp"

using namespace driftwatch::health;

namespace {

using driftwatch::stats::Interval;

// A valid interval [lo, hi] around its midpoint (the edf does not enter the rules).
Interval ci(double lo, double hi) { return Interval{10.0, lo, hi, (lo + hi) / 2}; }

}  // namespace

TEST_CASE("hysteresis raises after exactly raise_after evaluations and clears after clear_after", "[health]") {
  const HysteresisConfig c{3, 5};
  FlagState s;
  CHECK(s.update(Level::kFault, c) == Level::kNominal);
  CHECK(s.update(Level::kFault, c) == Level::kNominal);
  CHECK(s.update(Level::kFault, c) == Level::kFault);
  for (int i = 0; i < 4; ++i) CHECK(s.update(Level::kNominal, c) == Level::kFault);
  CHECK(s.update(Level::kNominal, c) == Level::kNominal);
}

TEST_CASE("hysteresis does not chatter on a verdict that alternates", "[health]") {
  const HysteresisConfig c{2, 2};
  FlagState s;
  for (int i = 0; i < 100; ++i) CHECK(s.update(i % 2 == 0 ? Level::kDegraded : Level::kNominal, c) == Level::kNominal);
  // Once raised, an alternating verdict keeps it raised.
  s.update(Level::kDegraded, c);
  s.update(Level::kDegraded, c);
  REQUIRE(s.level() == Level::kDegraded);
  for (int i = 0; i < 100; ++i) CHECK(s.update(i % 2 == 0 ? Level::kNominal : Level::kDegraded, c) == Level::kDegraded);
}

TEST_CASE("hysteresis raises to the lowest level of the run and lowers to the highest", "[health]") {
  const HysteresisConfig c{3, 3};
  FlagState s;
  s.update(Level::kDegraded, c);
  s.update(Level::kFault, c);
  CHECK(s.update(Level::kFault, c) == Level::kDegraded);
  s.update(Level::kFault, c);
  s.update(Level::kFault, c);
  CHECK(s.update(Level::kFault, c) == Level::kFault);
  s.update(Level::kNominal, c);
  s.update(Level::kDegraded, c);
  CHECK(s.update(Level::kNominal, c) == Level::kDegraded);
}

TEST_CASE("excess rule compares the interval's lower bound with the reference", "[health]") {
  const RatioBand b{2.0, 4.0};
  CHECK(classify_excess(ci(0.5, 10.0), 1.0, b) == Level::kNominal);  // wide interval: not proven
  CHECK(classify_excess(ci(2.5, 3.0), 1.0, b) == Level::kDegraded);
  CHECK(classify_excess(ci(4.5, 9.0), 1.0, b) == Level::kFault);
  CHECK(classify_excess(ci(0.0, 0.1), 1.0, b) == Level::kNominal);   // less noise is not flagged
  CHECK(classify_excess(Interval{}, 1.0, b) == Level::kNominal);     // invalid never flags
  CHECK(classify_excess(ci(5.0, 6.0), 0.0, b) == Level::kNominal);   // disabled check
}

TEST_CASE("offset rule uses the distance of the interval from the reference", "[health]") {
  const AbsBand b{1.0, 3.0};
  CHECK(classify_offset(ci(-5.0, 5.0), 0.0, b) == Level::kNominal);
  CHECK(classify_offset(ci(1.5, 2.0), 0.0, b) == Level::kDegraded);
  CHECK(classify_offset(ci(-9.0, -3.5), 0.0, b) == Level::kFault);
  CHECK(classify_offset(ci(10.5, 11.0), 10.0, b) == Level::kNominal);
}

TEST_CASE("count rule: any loss degrades, a fraction above the limit is a fault", "[health]") {
  CHECK(classify_count(0, 1000, 0.01) == Level::kNominal);
  CHECK(classify_count(1, 1000, 0.01) == Level::kDegraded);
  CHECK(classify_count(11, 1000, 0.01) == Level::kFault);
}

namespace {
AxisMonitorConfig small_config() {
  AxisMonitorConfig c;
  for (auto& h : c.hysteresis) h = HysteresisConfig{2, 3};
  c.block_samples = 100;
  c.stuck_samples = 50;
  c.silent_timeout_ns = 100'000'000;
  return c;
}
}  // namespace

TEST_CASE("stuck output raises within (raise_after + 1) * block + stuck_samples samples and clears", "[health]") {
  const AxisMonitorConfig c = small_config();
  AxisMonitor m(c, Reference{});
  std::mt19937 rng(1234);
  CAPTURE(1234);
  std::uniform_int_distribution<int> noise(-100, 100);
  std::int64_t t = 0;
  auto feed = [&](std::int64_t v) {
    if (m.on_sample(v, false, t += 1'000'000)) m.evaluate_block(ModelObservation{});
  };
  for (int i = 0; i < 1000; ++i) feed(noise(rng));
  REQUIRE(m.flags()[Flag::kStuck] == Level::kNominal);
  const std::uint32_t bound = (c.hysteresis[0].raise_after + 1U) * c.block_samples + c.stuck_samples;
  std::uint32_t n = 0;
  while (m.flags()[Flag::kStuck] == Level::kNominal && n < 10 * bound) {
    feed(42);
    ++n;
  }
  CAPTURE(n, bound);
  CHECK(m.flags()[Flag::kStuck] == Level::kFault);
  CHECK(n <= bound);
  n = 0;
  const std::uint32_t clear_bound = (c.hysteresis[0].clear_after + 1U) * c.block_samples;
  while (m.flags()[Flag::kStuck] != Level::kNominal && n < 10 * clear_bound) {
    feed(noise(rng));
    ++n;
  }
  CHECK(m.flags()[Flag::kStuck] == Level::kNominal);
  CHECK(n <= clear_bound);
  // The other data flags never moved.
  CHECK(m.flags()[Flag::kFramesLost] == Level::kNominal);
  CHECK(m.flags()[Flag::kSaturation] == Level::kNominal);
}

TEST_CASE("silence is judged on injected time, not on samples", "[health]") {
  const AxisMonitorConfig c = small_config();
  AxisMonitor m(c, Reference{});
  std::int64_t t = 0;
  for (int i = 0; i < 10; ++i) m.on_sample(i, false, t += 1'000'000);
  m.tick(t + 50'000'000, Level::kNominal);
  CHECK(m.flags()[Flag::kSilent] == Level::kNominal);
  m.tick(t + 150'000'000, Level::kNominal);
  CHECK(m.flags()[Flag::kSilent] == Level::kNominal);  // raise_after = 2
  m.tick(t + 160'000'000, Level::kNominal);
  CHECK(m.flags()[Flag::kSilent] == Level::kFault);
  t += 200'000'000;
  for (int k = 0; k < 3; ++k) {
    m.on_sample(k * 7, false, t += 1'000'000);
    m.tick(t, Level::kNominal);
  }
  CHECK(m.flags()[Flag::kSilent] == Level::kNominal);
}

TEST_CASE("a sensor that never sent anything becomes silent", "[health]") {
  AxisMonitor m(small_config(), Reference{});
  for (std::int64_t t = 0; t < 1'000'000'000; t += 50'000'000) m.tick(t, Level::kNominal);
  CHECK(m.flags()[Flag::kSilent] == Level::kFault);
}

TEST_CASE("lost frames: one lost sample degrades, more than 1% is a fault, both clear", "[health]") {
  const AxisMonitorConfig c = small_config();
  AxisMonitor m(c, Reference{});
  std::int64_t t = 0;
  std::int64_t v = 0;
  auto block = [&](std::uint64_t lost) {
    m.on_lost(lost);
    for (std::uint32_t i = 0; i < c.block_samples; ++i) {
      if (m.on_sample(v++, false, ++t)) m.evaluate_block(ModelObservation{});
    }
  };
  block(1);
  block(1);
  CHECK(m.flags()[Flag::kFramesLost] == Level::kDegraded);
  block(5);
  block(5);
  CHECK(m.flags()[Flag::kFramesLost] == Level::kFault);
  for (int i = 0; i < 3; ++i) block(0);
  CHECK(m.flags()[Flag::kFramesLost] == Level::kNominal);
  CHECK(m.counters().lost == 12U);
}

TEST_CASE("saturated samples raise saturation", "[health]") {
  const AxisMonitorConfig c = small_config();
  AxisMonitor m(c, Reference{});
  std::int64_t t = 0;
  for (int b = 0; b < 2; ++b)
    for (std::uint32_t i = 0; i < c.block_samples; ++i)
      if (m.on_sample(i, i % 10 == 0, ++t)) m.evaluate_block(ModelObservation{});
  CHECK(m.flags()[Flag::kSaturation] == Level::kFault);
}

TEST_CASE("drift flags follow the interval against the reference with hysteresis", "[health]") {
  Reference ref;
  ref.arw_sf = 1.0;
  ref.bias_instability_sf = 2.0;
  ref.rrw_sf = 3.0;
  ref.bias_rad_s = 0.01;
  ref.ramp_rad_s2 = 0.0;
  AxisMonitorConfig c = small_config();
  c.bias_rad_s = AbsBand{0.001, 0.004};
  c.ramp_rad_s2 = AbsBand{1e-5, 4e-5};
  AxisMonitor m(c, ref);
  ModelObservation ok;
  ok.arw_sf = ci(0.8, 1.3);
  ok.bias_instability_sf = ci(1.5, 2.5);
  ok.rrw_sf = ci(2.0, 5.0);
  ok.bias_rad_s = ci(0.0095, 0.0105);
  ok.ramp_rad_s2 = ci(-1e-6, 1e-6);
  for (int i = 0; i < 10; ++i) m.evaluate_block(ok);
  CHECK(m.flags().overall() == Level::kNominal);
  ModelObservation bad = ok;
  bad.arw_sf = ci(4.2, 5.0);        // ARW doubled: D^2 x 4
  bad.bias_rad_s = ci(0.016, 0.017);  // bias step of 6 mrad/s
  m.evaluate_block(bad);
  CHECK(m.flags()[Flag::kArw] == Level::kNominal);
  m.evaluate_block(bad);
  CHECK(m.flags()[Flag::kArw] == Level::kFault);
  CHECK(m.flags()[Flag::kBiasRange] == Level::kFault);
  CHECK(m.flags()[Flag::kRrw] == Level::kNominal);
  CHECK(m.flags()[Flag::kRamp] == Level::kNominal);
  for (int i = 0; i < 3; ++i) m.evaluate_block(ok);
  CHECK(m.flags().overall() == Level::kNominal);
}

TEST_CASE("bus monitor: bus-off and link down are faults, passive degrades, restart clears", "[health]") {
  BusMonitor b;
  CHECK(b.verdict() == Level::kNominal);
  b.on_error_frame(BusMonitor::kErrCrtl, 0x10);
  CHECK(b.verdict() == Level::kDegraded);
  b.on_error_frame(BusMonitor::kErrBusOff, 0);
  CHECK(b.verdict() == Level::kFault);
  b.on_error_frame(BusMonitor::kErrRestarted, 0);
  CHECK(b.verdict() == Level::kNominal);
  b.set_link(false);
  CHECK(b.verdict() == Level::kFault);
  b.set_link(true);
  CHECK(b.verdict() == Level::kNominal);
}

TEST_CASE("on_samples leaves the monitor as the same samples through on_sample, one by one", "[health]") {
  // Streams with stuck stretches around stuck_samples, chance repeats and plain noise, fed one by one to one
  // monitor and in chunks of random length (never past the block's end) to another: every evaluation must see
  // the same flags, counters and level-shift attribution.
  const std::uint64_t seed = 20261218;
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  for (const std::uint32_t stuck : {2U, 3U, 200U}) {
    AxisMonitorConfig c;
    c.block_samples = 100;
    c.stuck_samples = stuck;
    Reference ref;
    ref.arw_sf = ref.bias_instability_sf = ref.rrw_sf = 1.0;
    AxisMonitor one(c, ref);
    AxisMonitor chunked(c, ref);
    std::vector<std::int64_t> xs;
    while (xs.size() < 20000U) {
      const std::uint64_t kind = rng() % 4U;
      const auto len = static_cast<std::size_t>(kind == 0U ? stuck - 1U + rng() % 3U : (kind == 1U ? 1U + rng() % 500U : 1U + rng() % 50U));
      const auto v = static_cast<std::int64_t>(rng() % 1000U) - 500;
      for (std::size_t i = 0; i < len; ++i)
        xs.push_back(kind == 0U ? v : (kind == 1U ? static_cast<std::int64_t>(rng() % 100000U) : static_cast<std::int64_t>(rng() % 3U)));
    }
    ModelObservation obs;
    obs.bias_instability_shift = LevelShiftInput{true, 1.0, 100, 40.0, 4000, 10};
    obs.rrw_shift = obs.bias_instability_shift;
    std::size_t i = 0;
    std::int64_t t_ns = 0;
    std::size_t evaluations = 0;
    while (i < xs.size()) {
      const std::size_t room = chunked.samples_to_block_end();
      const std::size_t n = std::min<std::size_t>({static_cast<std::size_t>(1U + rng() % 80U), room, xs.size() - i});
      bool done_one = false;
      for (std::size_t k = 0; k < n; ++k) done_one = one.on_sample(xs[i + k], false, t_ns + static_cast<std::int64_t>(k));
      const bool done_chunked = chunked.on_samples(xs.data() + i, n, t_ns + static_cast<std::int64_t>(n) - 1);
      i += n;
      t_ns += static_cast<std::int64_t>(n);
      REQUIRE(done_one == done_chunked);
      CHECK(one.counters().samples == chunked.counters().samples);
      CHECK(one.counters().stuck_runs == chunked.counters().stuck_runs);
      if (!done_one) continue;
      ++evaluations;
      CHECK(one.evaluate_block(obs) == chunked.evaluate_block(obs));
      CHECK(one.flags() == chunked.flags());
      CHECK(one.attributed().bias_instability_shift_sf == chunked.attributed().bias_instability_shift_sf);
      CHECK(one.attributed().rrw_shift_sf == chunked.attributed().rrw_shift_sf);
    }
    CHECK(evaluations >= 190U);
    CHECK(one.counters().stuck_runs > 0U);
    // Silence is judged from the last sample's time in both.
    CHECK(one.tick(t_ns + c.silent_timeout_ns, Level::kNominal) == chunked.tick(t_ns + c.silent_timeout_ns, Level::kNominal));
    CHECK(one.flags() == chunked.flags());
  }
}
