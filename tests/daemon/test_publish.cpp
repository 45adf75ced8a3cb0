// The periodic health frames (firmware/publish_grid.hpp): publish_period_s per axis on a fixed grid plus one
// frame at every change, with ticks that jitter as a real timer's do. Time injected.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "daemon_test_config.hpp"
#include "monitor.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "monitor/publish_grid.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;

namespace {

firmware::DaemonConfig publish_config(unsigned axes) {
  firmware::DaemonConfig c = testing::vcan_daemon_config(axes);
  c.max_m = 512;
  c.publish_period_s = 0.1;
  c.tick_period_s = 0.05;
  c.telemetry.period_s = 0.0;
  return c;
}

using testing::nominal_model;

struct Published {
  std::int64_t t_ns;
  protocol::HealthFlags h;
};

// 3 axes of the nominal gyro at 1 kHz; ticks every 50 ms, each `latency` late (a timerfd is never early, but
// its wake-up latency varies from tick to tick).
struct JitterRig {
  firmware::Monitor mon;
  std::vector<Published> health;
  std::vector<sim::Synth> synth;
  std::mt19937_64 rng;
  std::int64_t t_ns = 0;
  std::uint32_t seq = 0;
  std::int64_t next_tick_ns = 50'000'000;
  std::int64_t next_nominal_tick_ns = 50'000'000;
  std::int64_t max_latency_ns;
  std::uint32_t skip_at = 0xFFFFFFFFU;  // axis 0 loses 3 frames from this sequence on

  JitterRig(std::uint64_t seed, std::int64_t max_latency) : rng(seed), max_latency_ns(max_latency) {
    const std::string e = mon.init(publish_config(3), nominal_model(), [this](const protocol::CanFrame& f) {
      if (protocol::identify(f) != protocol::MessageKind::kHealth) return;
      protocol::HealthFlags h;
      REQUIRE(protocol::decode(f, h) == protocol::DecodeStatus::kOk);
      health.push_back({t_ns, h});
    });
    REQUIRE(e.empty());
    sim::SensorEffects fx;
    fx.lsb_rad_s = 1e-6;
    for (unsigned a = 0; a < 3; ++a) synth.emplace_back(nominal_model(), 1000.0, seed + a, fx);
  }
  void run_until(std::int64_t end_ns) {
    std::uniform_int_distribution<std::int64_t> latency(0, max_latency_ns);
    while (t_ns < end_ns) {
      const std::int64_t sample_ns = t_ns + 1'000'000;
      if (next_tick_ns <= sample_ns) {
        t_ns = next_tick_ns;
        mon.tick(t_ns);
        next_nominal_tick_ns += 50'000'000;
        next_tick_ns = next_nominal_tick_ns + latency(rng);
        continue;
      }
      t_ns = sample_ns;
      for (unsigned a = 0; a < 3; ++a) {
        protocol::NativeSample s;
        s.axis = static_cast<std::uint8_t>(a);
        s.rate_counts = static_cast<std::int32_t>(synth[a].next().counts);
        s.sequence = seq;
        if (a == 0 && seq >= skip_at && seq < skip_at + 3U) continue;
        protocol::CanFrame f;
        REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
        mon.on_frame(f, t_ns);
      }
      ++seq;
    }
  }
  std::vector<Published> of_axis(unsigned axis, std::int64_t from_ns, std::int64_t to_ns) const {
    std::vector<Published> out;
    for (const Published& p : health)
      if (p.h.axis == axis && p.t_ns >= from_ns && p.t_ns < to_ns) out.push_back(p);
    return out;
  }
};

}  // namespace

TEST_CASE("health frames come at 10 Hz per axis on jittered ticks: 100 frames in 10 s, none more than 1.5 ticks apart",
          "[monitor][publish]") {
  for (const std::int64_t latency_ns : {std::int64_t{0}, std::int64_t{3'000'000}, std::int64_t{20'000'000}}) {
    const std::uint64_t seed = 7;
    CAPTURE(seed, latency_ns);
    JitterRig r(seed, latency_ns);
    r.run_until(12'000'000'000LL);
    for (const Published& p : r.health) {
      INFO("frame at " << p.t_ns << " ns, axis " << unsigned(p.h.axis));
      REQUIRE(p.h.overall == protocol::Level::kNominal);  // no change: every frame is a periodic one
    }
    for (unsigned a = 0; a < 3; ++a) {
      CAPTURE(a);
      // 10 s of grid instants from 1 s on: 100 of them; a frame near an instant may fall on either side of
      // the interval's ends, hence +-1.
      const auto frames = r.of_axis(a, 1'000'000'000, 11'000'000'000LL);
      CHECK(frames.size() >= 99U);
      CHECK(frames.size() <= 101U);
      std::int64_t longest = 0;
      for (std::size_t i = 1; i < frames.size(); ++i) longest = std::max(longest, frames[i].t_ns - frames[i - 1].t_ns);
      // The tick nearest each instant publishes: consecutive frames at most one period plus the jitter apart.
      CHECK(longest <= 100'000'000 + latency_ns);
    }
  }
}

TEST_CASE("a flag change is published at its tick, off the grid, and the grid keeps its rate", "[monitor][publish]") {
  JitterRig r(9, 3'000'000);
  r.skip_at = 5100;  // frames_lost at the evaluation after sample 5 100
  r.run_until(12'000'000'000LL);
  const auto frames = r.of_axis(0, 1'000'000'000, 11'000'000'000LL);
  std::size_t changes = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const bool changed = frames[i].h.check[static_cast<std::size_t>(health::Flag::kFramesLost)] !=
                         frames[i - 1].h.check[static_cast<std::size_t>(health::Flag::kFramesLost)];
    if (changed) ++changes;
  }
  CHECK(changes == 2U);  // raised, then cleared
  // The grid's 100 frames plus at most one extra per change.
  CHECK(frames.size() >= 99U);
  CHECK(frames.size() <= 103U);
  CHECK(r.of_axis(1, 1'000'000'000, 11'000'000'000LL).size() >= 99U);
}

TEST_CASE("PublishGrid: exactly one frame per period on average, and a stalled loop restarts the grid", "[monitor][publish]") {
  monitor::PublishGrid g;
  g.configure(100, 50);
  CHECK(g.due(1000));  // the first tick anchors the grid
  // Ticks at 50-unit steps, alternately 0 and 20 late: exactly every other tick publishes.
  unsigned n = 0;
  for (int k = 1; k <= 200; ++k)
    if (g.due(1000 + 50 * k + ((k % 2) != 0 ? 20 : 0))) ++n;
  CHECK(n == 100U);
  // A tick 10 units before its grid instant (jitter of the other sign) still publishes that instant.
  monitor::PublishGrid h;
  h.configure(100, 50);
  CHECK(h.due(0));
  CHECK_FALSE(h.due(50));
  CHECK(h.due(90));
  CHECK(h.next_ns() == 200);
  // A stall of 350: one frame, then the grid restarts from the late tick.
  CHECK(h.due(550));
  CHECK(h.next_ns() == 650);
}
