// The daemon's logic (firmware/monitor) without the OS: frames in, health frames out, time injected.
// Data from host-sim/sim with the vcan tests' nominal model; frames from core/protocol's encoder.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "daemon_test_config.hpp"
#include "model/structure_function.hpp"
#include "monitor.hpp"
#include "protocol/ari.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;

namespace {

firmware::DaemonConfig test_config(unsigned axes) {
  firmware::DaemonConfig c = testing::vcan_daemon_config(axes);
  testing::set_vcan_hysteresis(c);
  return c;
}

using testing::nominal_model;

struct Rig {
  firmware::Monitor mon;
  std::vector<protocol::HealthFlags> published;
  sim::Synth synth;
  std::uint32_t seq = 0;
  std::int64_t t_ns = 0;

  explicit Rig(std::uint64_t seed, unsigned axes = 1) : synth(nominal_model(), 1000.0, seed, effects()) {
    const std::string e = mon.init(test_config(axes), nominal_model(), [this](const protocol::CanFrame& f) {
      // Heartbeats and telemetry are tested in test_telemetry.cpp; here only the health frames.
      if (protocol::identify(f) != protocol::MessageKind::kHealth) return;
      protocol::HealthFlags h;
      REQUIRE(protocol::decode(f, h) == protocol::DecodeStatus::kOk);
      published.push_back(h);
    });
    REQUIRE(e.empty());
  }
  static sim::SensorEffects effects() {
    sim::SensorEffects fx;
    fx.lsb_rad_s = 1e-6;
    return fx;
  }
  protocol::CanFrame frame(std::int32_t counts, std::uint32_t sequence, std::uint8_t axis = 0) {
    protocol::NativeSample s;
    s.axis = axis;
    s.rate_counts = counts;
    s.sequence = sequence;
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    return f;
  }
  // n samples of the nominal gyro; a tick every 50 ms of sample time.
  void run(std::uint32_t n) {
    for (std::uint32_t i = 0; i < n; ++i) {
      const auto counts = static_cast<std::int32_t>(synth.next().counts);
      mon.on_frame(frame(counts, seq++), t_ns += 1'000'000);
      if (seq % 50U == 0U) mon.tick(t_ns);
    }
  }
};

// A forged frame was dropped as one outlier: no gap, no resync, and the estimator saw exactly the twin's
// samples (the same live D^N to the last bit).
void check_one_outlier(Rig& r, Rig& twin, std::int64_t next_index) {
  CHECK(r.mon.counters().gaps == 0U);
  CHECK(r.mon.counters().missing == 0U);
  CHECK(r.mon.counters().outliers == 1U);
  CHECK(r.mon.counters().resyncs == 0U);
  CHECK(r.mon.axis_next_index(0) == next_index);
  CHECK(r.mon.last_observation(0).arw_sf.value == twin.mon.last_observation(0).arw_sf.value);
  CHECK(r.mon.last_observation(0).rrw_sf.value == twin.mon.last_observation(0).rrw_sf.value);
}

}  // namespace

TEST_CASE("a nominal gyro stays nominal over 120 s of data", "[monitor]") {
  const std::uint64_t seed = 42;
  CAPTURE(seed);
  Rig r(seed);
  r.run(5000);  // warm-up: the live window fills
  const std::size_t from = r.published.size();
  r.run(115000);
  REQUIRE(r.published.size() > from + 1000);
  for (std::size_t i = from; i < r.published.size(); ++i) {
    INFO("frame " << i << " sample " << r.published[i].sample_index);
    REQUIRE(r.published[i].overall == protocol::Level::kNominal);
  }
  CHECK(r.mon.counters().samples == 120000U);
  CHECK(r.mon.counters().gaps == 0U);
}

TEST_CASE("sequence gaps become missing samples and raise frames_lost; duplicates and late frames are dropped", "[monitor]") {
  Rig r(7);
  r.run(3000);
  r.seq += 25;  // 25 samples never arrive
  r.run(1000);
  CHECK(r.mon.counters().gaps == 1U);
  CHECK(r.mon.counters().missing == 25U);
  CHECK(r.mon.axis_next_index(0) == 4025);
  const protocol::CanFrame dup = r.frame(5, r.seq++);
  r.mon.on_frame(dup, r.t_ns);
  r.mon.on_frame(dup, r.t_ns);  // the same frame again (a repeat with another value is an integrity fault)
  CHECK(r.mon.counters().duplicates == 1U);
  CHECK(r.mon.counters().integrity == 0U);
  r.seq += 1;                               // skip one ...
  r.mon.on_frame(r.frame(1, r.seq++), r.t_ns);
  r.mon.on_frame(r.frame(2, r.seq - 2), r.t_ns);  // ... and deliver it late
  CHECK(r.mon.counters().late == 1U);
  CHECK(r.mon.counters().missing == 26U);
  r.run(1000);  // (data_raise_after + 1) blocks: a single gap raises frames_lost
  CHECK(r.mon.flags(0)[health::Flag::kFramesLost] != health::Level::kNominal);
  r.run(3000);  // (clear_after + 1) clean blocks clear it
  CHECK(r.mon.flags(0)[health::Flag::kFramesLost] == health::Level::kNominal);
}

TEST_CASE("a frame with a bad CRC is rejected and counted as lost", "[monitor]") {
  Rig r(8);
  r.run(100);
  protocol::CanFrame f = r.frame(123, r.seq);
  f.data[2] ^= 0x10U;
  r.mon.on_frame(f, r.t_ns);
  CHECK(r.mon.counters().rejected == 1U);
  CHECK(r.mon.counters().samples == 100U);
}

TEST_CASE("health frames carry the axis, the newest sample index and a rolling counter", "[monitor]") {
  Rig r(9);
  r.run(2000);
  REQUIRE(r.published.size() >= 10U);
  for (std::size_t i = 1; i < r.published.size(); ++i) {
    CHECK(r.published[i].axis == 0U);
    CHECK(r.published[i].counter == ((r.published[i - 1].counter + 1U) & 0x0FU));
    CHECK(r.published[i].sample_index >= r.published[i - 1].sample_index);
  }
  // Published at least every publish period (100 ms = 100 samples here).
  CHECK(r.published.back().sample_index >= 1999U - 100U);
}

TEST_CASE("exported state resumes in a new monitor with identical results", "[monitor]") {
  Rig a(11);
  a.run(6000);
  const std::vector<firmware::AxisState> st = a.mon.export_state();
  Rig b(11);
  REQUIRE(b.mon.import_state(st).empty());
  CHECK(b.mon.axis_samples(0) == 6000U);
  CHECK(b.mon.axis_next_index(0) == 6000);
  // Feed both the same continuation: the same observations come out.
  b.synth = sim::Synth(nominal_model(), 1000.0, 99, Rig::effects());
  a.synth = sim::Synth(nominal_model(), 1000.0, 99, Rig::effects());
  b.seq = a.seq;
  b.t_ns = a.t_ns;
  a.run(2000);
  b.run(2000);
  CHECK(a.mon.last_observation(0).arw_sf.value == b.mon.last_observation(0).arw_sf.value);
  CHECK(a.mon.last_observation(0).bias_rad_s.value == b.mon.last_observation(0).bias_rad_s.value);
  CHECK(a.mon.axis_samples(0) == b.mon.axis_samples(0));
}

TEST_CASE("state of another configuration is refused and nothing is taken", "[monitor]") {
  Rig one(1, 1);
  one.run(1000);
  Rig three(2, 3);
  CHECK_FALSE(three.mon.import_state(one.mon.export_state()).empty());
  CHECK(three.mon.axis_samples(0) == 0U);
  std::vector<firmware::AxisState> st = one.mon.export_state();
  st[0].estimator.resize(st[0].estimator.size() / 2);
  Rig other(3, 1);
  other.run(10);
  CHECK_FALSE(other.mon.import_state(st).empty());
  CHECK(other.mon.axis_samples(0) == 10U);
}

TEST_CASE("J1939 ARI input feeds all three axes from one frame", "[monitor]") {
  firmware::DaemonConfig c = test_config(3);
  c.input = firmware::InputFormat::kAri;
  firmware::Monitor mon;
  std::size_t sent = 0;
  REQUIRE(mon.init(c, nominal_model(), [&sent](const protocol::CanFrame& f) {
                 if (protocol::identify(f) == protocol::MessageKind::kHealth) ++sent;
               }).empty());
  sim::SensorEffects fx;
  fx.lsb_rad_s = protocol::kAriRateLsbDegS * 3.14159265358979323846 / 180.0;
  sim::MultiSynth synth(nominal_model(), 3, 1000.0, 5, fx);
  std::int64_t t = 0;
  for (int i = 0; i < 3000; ++i) {
    sim::Sample s[3];
    synth.next(s);
    protocol::AngularRateInfo a;
    for (int k = 0; k < 3; ++k) a.rate_counts[k] = static_cast<std::int32_t>(s[k].counts);
    protocol::CanFrame f;
    REQUIRE(protocol::encode(a, f) == protocol::EncodeStatus::kOk);
    mon.on_frame(f, t += 1'000'000);
    if (i % 50 == 0) mon.tick(t);
  }
  for (unsigned k = 0; k < 3; ++k) CHECK(mon.axis_samples(k) == 3000U);
  CHECK(mon.counters().rejected == 0U);
  CHECK(sent >= 3U * 10U);
  // A frame with a wrong DLC is rejected and counted against every axis.
  protocol::AngularRateInfo a;
  protocol::CanFrame f;
  REQUIRE(protocol::encode(a, f) == protocol::EncodeStatus::kOk);
  f.dlc = 7;
  mon.on_frame(f, t);
  CHECK(mon.counters().rejected == 1U);
}

// Sequence jumps (monitor.hpp, docs/driftwatch.md "Sequence jumps"). The reference values are the test's own
// counts of what it sent; the twin rig is the same seed fed without the forged frame.
TEST_CASE("a forged single frame with a far sequence injects no gap and leaves the estimates untouched", "[monitor][sequence]") {
  for (const std::uint32_t offset : {500000U, 65U, 1U << 23, (1U << 24) - 100000U, (1U << 24) - 65U}) {  // the last: newest - 64, just beyond the late window
    CAPTURE(offset);
    Rig r(21);
    Rig twin(21);
    r.run(3000);
    twin.run(3000);
    // A frame that passes its CRC (encoded properly) with a sequence far from the stream's.
    r.mon.on_frame(r.frame(4000000, (r.seq + offset) & protocol::kSequenceMask), r.t_ns);
    r.run(2000);
    twin.run(2000);
    check_one_outlier(r, twin, 5000);
    CHECK(r.mon.counters().late == 0U);
    CHECK(r.mon.counters().samples == 5000U);
    // Exposed: counted as one lost sample (frames_lost rises like for a bad CRC), in the status text and the log.
    CHECK(r.mon.flags(0)[health::Flag::kFramesLost] != health::Level::kNominal);
    CHECK(r.mon.status_text().find("outliers=1 ") != std::string::npos);
    const std::vector<std::string> log = r.mon.take_log();
    REQUIRE(log.size() == 1U);
    CHECK(log[0].find("outlier") != std::string::npos);
    CHECK(r.mon.take_log().empty());
  }
}

TEST_CASE("a real loss of k frames still counts k, at once or after one confirming frame", "[monitor][sequence]") {
  // 63 missing: taken at once; 64 .. kMaxGapSamples: confirmed by the next frame, still counted exactly.
  for (const std::uint32_t k : {1U, 30U, 63U, 64U, 1000U, 40000U, firmware::Monitor::kMaxGapSamples}) {
    CAPTURE(k);
    Rig r(22);
    r.run(3000);
    r.seq += k;
    r.run(2000);
    CHECK(r.mon.counters().gaps == 1U);
    CHECK(r.mon.counters().missing == k);
    CHECK(r.mon.counters().outliers == 0U);
    CHECK(r.mon.counters().resyncs == 0U);
    CHECK(r.mon.counters().samples == 5000U);
    CHECK(r.mon.axis_next_index(0) == 5000 + static_cast<std::int64_t>(k));
    CHECK(r.mon.take_log().empty());
  }
  // A jump confirmed by a frame that itself follows a small gap (two losses in a row) is still one gap + one gap.
  Rig r(23);
  r.run(3000);
  r.seq += 500;
  r.mon.on_frame(r.frame(10, r.seq++), r.t_ns);
  r.seq += 3;
  r.run(1000);
  CHECK(r.mon.counters().gaps == 2U);
  CHECK(r.mon.counters().missing == 503U);
  CHECK(r.mon.counters().outliers == 0U);
  CHECK(r.mon.counters().samples == 4001U);
}

TEST_CASE("a sensor restart (sequence back to 0) or a jump beyond kMaxGapSamples resyncs with a bounded break", "[monitor][sequence]") {
  SECTION("restart") {
    Rig r(24);
    r.run(5000);
    r.seq = 0;  // the sensor rebooted
    r.run(3000);
    CHECK(r.mon.counters().resyncs == 1U);
    CHECK(r.mon.counters().gaps == 0U);
    CHECK(r.mon.counters().missing == 0U);
    CHECK(r.mon.counters().late == 0U);
    CHECK(r.mon.counters().outliers == 0U);
    CHECK(r.mon.counters().samples == 8000U);  // every frame after the restart used
    CHECK(r.mon.axis_next_index(0) == 3000);   // the index follows the sensor's sequence again
    const std::vector<std::string> log = r.mon.take_log();
    REQUIRE(log.size() == 1U);
    CHECK(log[0].find("resync") != std::string::npos);
    CHECK(r.mon.status_text().find("resyncs=1 ") != std::string::npos);
  }
  SECTION("far ahead, confirmed") {
    Rig r(25);
    r.run(5000);
    r.seq += firmware::Monitor::kMaxGapSamples + 1U;
    r.run(3000);
    CHECK(r.mon.counters().resyncs == 1U);
    CHECK(r.mon.counters().gaps == 0U);
    CHECK(r.mon.counters().missing == 0U);
    CHECK(r.mon.counters().samples == 8000U);
    CHECK(r.mon.axis_next_index(0) == 8000 + static_cast<std::int64_t>(firmware::Monitor::kMaxGapSamples) + 1);
  }
}

// Cross-tau attribution of the long-tau flags (core/health/axis_monitor.hpp attribute(), docs/driftwatch.md).
// The expected verdicts come from the closed forms of the feed's and the reference's models (core/model), with the
// true scale factors of the changed components: a check is expected raised when the true D^2 at its tau exceeds
// the attributed expectation (reference plus the true white / flicker change) by kRaised or more, nominal when
// by at most kNominal; every case is built so that no ratio falls in between. (Fault is not asserted: at the rrw
// tau a true ratio of 11.4 reached fault for one seed of three, degraded for two, the EDF there being small.)
// The health rule itself is not called.
namespace {

struct DriftCase {
  const char* name;
  model::Params reference;
  model::Params feed;
  double white_scale;    // the feed's white-rate PSD / the reference's
  double flicker_scale;  // the feed's flicker PSD / the reference's
};

constexpr double kRaised = 2.5;   // 1.25 x degraded_ratio: expected raised (at least degraded)
constexpr double kNominal = 1.3;  // well below degraded_ratio = 2: expected never raised

double sf2(const model::Params& p, std::uint32_t m) { return model::model_sf(p, 2, m / 1000.0).value; }
double part(const model::Params& p, model::Component c, std::uint32_t m) {
  return p.has(c) ? model::component_sf(c, &p.value[static_cast<std::size_t>(c)][0], 2, m / 1000.0).value : 0.0;
}

}  // namespace

TEST_CASE("long-tau flags are raised only by an excess the observed white and flicker levels do not explain", "[monitor][attribution]") {
  firmware::DaemonConfig c = test_config(1);
  c.max_m = 1024;
  c.live_window_points = 32768;  // enough terms at m = 512 for intervals of a few x
  model::Params nominal = nominal_model();  // white rate dominates D^2 at every checked tau
  model::Params strong;                     // flicker at the bias_instability tau, rate random walk at the rrw tau
  strong.set(model::Component::kBias, 1e-3);
  strong.set(model::Component::kArw, 1e-4);
  strong.set(model::Component::kBiasInstability, 8e-4);
  strong.set(model::Component::kRrw, 2e-3);
  auto with = [](model::Params p, model::Component comp, double factor) {
    p.set(comp, p.get(comp) * factor);
    return p;
  };
  const DriftCase cases[] = {
      {"ARW x4 (PSD), white-dominated model", nominal, with(nominal, model::Component::kArw, 2.0), 4.0, 1.0},
      {"ARW x4 (PSD), model with flicker and rrw", strong, with(strong, model::Component::kArw, 2.0), 4.0, 1.0},
      {"RRW x16 (PSD)", strong, with(strong, model::Component::kRrw, 4.0), 1.0, 1.0},
      {"bias instability x16 (PSD)", strong, with(strong, model::Component::kBiasInstability, 4.0), 1.0, 16.0},
  };
  const std::uint32_t ms[3] = {c.arw_m, c.bias_instability_m, c.rrw_m};
  const health::Flag flags[3] = {health::Flag::kArw, health::Flag::kBiasInstability, health::Flag::kRrw};
  for (const DriftCase& dc : cases) {
    CAPTURE(dc.name);
    // Independent expectation: true D^2 over (reference + the true change of the explaining components).
    double ratio[3];
    for (int k = 0; k < 3; ++k) {
      const double ref = sf2(dc.reference, ms[k]);
      double explained = ref;
      if (k > 0) explained += (dc.white_scale - 1.0) * part(dc.reference, model::Component::kArw, ms[k]);
      if (k > 1) explained += (dc.flicker_scale - 1.0) * part(dc.reference, model::Component::kBiasInstability, ms[k]);
      ratio[k] = sf2(dc.feed, ms[k]) / explained;
    }
    sim::SensorEffects fx;
    fx.lsb_rad_s = 1e-6;
    for (const std::uint64_t seed : {31U, 32U, 33U}) {
    CAPTURE(seed);
    firmware::Monitor mon;
    REQUIRE(mon.init(c, dc.reference, [](const protocol::CanFrame&) {}).empty());
    sim::Synth synth(dc.feed, 1000.0, seed, fx);
    std::int64_t t = 0;
    health::Level worst[3] = {};
    const std::uint32_t warm = 2U * c.live_window_points + 1000U;
    for (std::uint32_t i = 0; i < warm + 40000U; ++i) {
      protocol::NativeSample s;
      s.rate_counts = static_cast<std::int32_t>(synth.next().counts);
      s.sequence = i & protocol::kSequenceMask;
      protocol::CanFrame f;
      REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
      mon.on_frame(f, t += 1'000'000);
      if (i % 50U == 0U) mon.tick(t);
      if (i >= warm)
        for (int k = 0; k < 3; ++k) worst[k] = health::worse(worst[k], mon.flags(0)[flags[k]]);
    }
    for (int k = 0; k < 3; ++k) {
      INFO(health::name(flags[k]) << ": true / attributed expectation " << ratio[k] << ", worst level " << health::name(worst[k])
                                  << ", last observation " << mon.status_text());
      if (ratio[k] >= kRaised) CHECK(worst[k] != health::Level::kNominal);
      if (ratio[k] <= kNominal) CHECK(worst[k] == health::Level::kNominal);
      CHECK((ratio[k] >= kRaised || ratio[k] <= kNominal));  // every case decides every flag
    }
    }
  }
}

TEST_CASE("the first frame after a resume is judged against the state: a forged one injects nothing, a real gap or restart is confirmed", "[monitor][sequence]") {
  Rig src(31);
  src.run(6000);
  const std::vector<firmware::AxisState> st = src.mon.export_state();
  // A resumed monitor whose first frame is forged (far ahead), then the true continuation, against a twin
  // resumed the same way without the forged frame.
  for (const std::uint32_t offset : {500000U, 1U << 22, (1U << 24) - 100000U}) {
    CAPTURE(offset);
    Rig r(32);
    Rig twin(32);
    REQUIRE(r.mon.import_state(st).empty());
    REQUIRE(twin.mon.import_state(st).empty());
    r.seq = twin.seq = src.seq;
    r.t_ns = twin.t_ns = src.t_ns;
    r.mon.on_frame(r.frame(4000000, (r.seq + offset) & protocol::kSequenceMask), r.t_ns);
    r.run(2000);
    twin.run(2000);
    check_one_outlier(r, twin, 8000);
  }
  // A real outage while the daemon was down: 1000 samples missing, confirmed by the next frame, counted exactly.
  {
    Rig r(33);
    REQUIRE(r.mon.import_state(st).empty());
    r.seq = src.seq + 1000U;
    r.t_ns = src.t_ns;
    r.run(500);
    CHECK(r.mon.counters().gaps == 1U);
    CHECK(r.mon.counters().missing == 1000U);
    CHECK(r.mon.counters().outliers == 0U);
    CHECK(r.mon.axis_next_index(0) == 6000 + 1000 + 500);
  }
  // The sensor restarted meanwhile (sequence from 0): a resync with a break, no gap.
  {
    Rig r(34);
    REQUIRE(r.mon.import_state(st).empty());
    r.seq = 0;
    r.t_ns = src.t_ns;
    r.run(500);
    CHECK(r.mon.counters().resyncs == 1U);
    CHECK(r.mon.counters().gaps == 0U);
    CHECK(r.mon.counters().outliers == 0U);
    CHECK(r.mon.counters().samples == 500U);
  }
}

TEST_CASE("after a run of in-order frames the sequence window knows every one of them", "[monitor][sequence]") {
  // The common path tells the sequence tracker of its frames in bulk; a repeat of any of the last 64 must still
  // be a duplicate, one further back a far frame (held, then an outlier), whatever the run's length around the
  // window and the bulk span.
  for (const std::uint32_t n : {1U, 2U, 63U, 64U, 65U, 3000U, 4095U, 4096U, 4097U, 9000U}) {
    for (const std::uint32_t j : {1U, 2U, 62U, 63U, 64U, 200U}) {
      if (j >= n) continue;
      Rig r(5);
      std::vector<protocol::CanFrame> taken;
      for (std::uint32_t i = 0; i < n; ++i) {
        taken.push_back(r.frame(static_cast<std::int32_t>(r.synth.next().counts), r.seq++));
        r.mon.on_frame(taken.back(), r.t_ns += 1'000'000);
      }
      r.mon.on_frame(taken[n - 1U - j], r.t_ns);  // the frame taken j before the newest, byte for byte
      INFO("run of " << n << ", repeat of newest - " << j);
      CHECK(r.mon.counters().duplicates == (j < 64U ? 1U : 0U));
      CHECK(r.mon.held_frames() == (j < 64U ? 0U : 1U));
      CHECK(r.mon.counters().late == 0U);
      CHECK(r.mon.counters().integrity == 0U);
      r.mon.on_frame(r.frame(3, r.seq++), r.t_ns += 1'000'000);  // the stream goes on
      CHECK(r.mon.counters().outliers == (j < 64U ? 0U : 1U));
      CHECK(r.mon.axis_next_index(0) == static_cast<std::int64_t>(n) + 1);
      CHECK(r.mon.counters().samples == n + 1U);
      CHECK(r.mon.counters().gaps == 0U);
    }
  }
}

TEST_CASE("a ramp whose total exceeds max_step is judged step by step against the previous sample", "[monitor][sequence]") {
  // Each frame moves 5 000 counts (5 mrad/s), far below max_step (1 rad/s = 10^6 counts); after 1 000 frames the
  // rate is 5 rad/s from where it started. No frame may be held or dropped: the step check's base is the last
  // sample taken, on the common path as on the judged one.
  Rig r(3);
  REQUIRE(r.mon.counters().implausible == 0U);
  for (std::int32_t i = 0; i < 1000; ++i) {
    r.mon.on_frame(r.frame(5000 * i, r.seq++), r.t_ns += 1'000'000);
    REQUIRE(r.mon.held_frames() == 0U);
  }
  CHECK(r.mon.counters().implausible == 0U);
  CHECK(r.mon.counters().samples == 1000U);
  // A real spike at the end is still held (and dropped when the next frame does not confirm it).
  r.mon.on_frame(r.frame(5000 * 999 + 2'000'000, r.seq++), r.t_ns += 1'000'000);
  CHECK(r.mon.held_frames() == 1U);
  r.mon.on_frame(r.frame(5000 * 1000, r.seq++), r.t_ns += 1'000'000);
  CHECK(r.mon.counters().implausible == 1U);
}
