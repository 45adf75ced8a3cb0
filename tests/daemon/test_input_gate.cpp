// The monitor's input gate for values (firmware/monitor.hpp, docs/driftwatch.md "Implausible and conflicting
// frames"): full scale, the one-sample step rule and repeated sequences with other values. The reference for
// "nothing was pushed" is a twin monitor fed the same stream without the extra frame: its exported state must be
// the same bytes.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "io/recording.hpp"
#include "monitor.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "sim/synth.hpp"
#include "test_data.hpp"

using namespace driftwatch;

namespace {

model::Params nominal_model() {
  model::Params p;
  p.set(model::Component::kBias, 1e-3);
  p.set(model::Component::kArw, 1e-4);
  p.set(model::Component::kRrw, 1e-6);
  return p;
}

// The daemon's defaults except the model file, a shorter ladder and window (faster), and a smaller block.
firmware::DaemonConfig gate_config() {
  firmware::DaemonConfig c;
  c.axes = 1;
  c.model_file = "(in memory)";
  c.max_m = 1024;
  c.live_window_points = 4096;
  c.rrw_m = 512;
  c.ramp_m = 512;
  c.monitor.block_samples = 500;
  return c;
}

struct Feed {
  firmware::Monitor mon;
  sim::Synth synth;
  std::uint32_t seq = 0;
  std::int64_t t_ns = 0;
  std::vector<protocol::HealthFlags> published;

  explicit Feed(std::uint64_t seed, const firmware::DaemonConfig& c = gate_config())
      : synth(nominal_model(), 1000.0, seed, effects()) {
    REQUIRE(mon.init(c, nominal_model(), [this](const protocol::CanFrame& f) {
                 protocol::HealthFlags h;
                 if (protocol::identify(f) == protocol::MessageKind::kHealth && protocol::decode(f, h) == protocol::DecodeStatus::kOk)
                   published.push_back(h);
               }).empty());
  }
  static sim::SensorEffects effects() {
    sim::SensorEffects fx;
    fx.lsb_rad_s = 1e-6;
    return fx;
  }
  static protocol::CanFrame frame(std::int32_t counts, std::uint32_t sequence) {
    protocol::NativeSample s;
    s.rate_counts = counts;
    s.sequence = sequence & protocol::kSequenceMask;
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    return f;
  }
  std::int32_t next_counts() { return static_cast<std::int32_t>(synth.next().counts); }
  void send(const protocol::CanFrame& f) { mon.on_frame(f, t_ns); }
  // One sample of the nominal gyro with the next sequence; a tick every 50 samples.
  void step() {
    mon.on_frame(frame(next_counts(), seq++), t_ns += 1'000'000);
    if (seq % 50U == 0U) mon.tick(t_ns);
  }
  void run(std::uint32_t n) {
    for (std::uint32_t i = 0; i < n; ++i) step();
  }
};

std::vector<unsigned char> state_bytes(const firmware::Monitor& m) {
  std::vector<unsigned char> out;
  for (const firmware::AxisState& s : m.export_state()) out.insert(out.end(), s.estimator.begin(), s.estimator.end());
  return out;
}

bool any_drift_flag_raised(const std::vector<protocol::HealthFlags>& published) {
  for (const protocol::HealthFlags& h : published)
    for (std::size_t i = 0; i < health::kFirstDataFlag; ++i)
      if (h.check[i] != protocol::Level::kNominal) return true;
  return false;
}

}  // namespace

TEST_CASE("the forged next-sequence frame at 2^23-1 counts is dropped: no flag, counted, the estimates untouched", "[monitor][gate]") {
  // The frame of the report, byte for byte: PGN 0xFF10 (axis 0) from 0xE2, value 0x7FFFFF, sequence 15001.
  protocol::CanFrame forged;
  forged.id = 0x0CFF10E2U;
  forged.extended = true;
  forged.dlc = 8;
  const unsigned char bytes[8] = {0xFF, 0xFF, 0x7F, 0x99, 0x3A, 0x00, 0xF8, 0xE5};
  for (int i = 0; i < 8; ++i) forged.data[i] = bytes[i];
  protocol::NativeSample decoded;
  REQUIRE(protocol::decode(forged, decoded) == protocol::DecodeStatus::kOk);
  REQUIRE(decoded.rate_counts == protocol::kNativeRateMax);
  REQUIRE(decoded.sequence == 15001U);

  Feed r(51);
  Feed twin(51);
  r.run(15001);
  twin.run(15001);
  r.send(forged);  // just before the real frame of sequence 15001
  r.run(30000 - 15001);
  twin.run(30000 - 15001);
  // Held for its step; the real frame of that sequence came next with another value: the held frame is dropped
  // as a conflict (counted once), the real one taken.
  CHECK(r.mon.counters().integrity == 1U);
  CHECK(r.mon.counters().implausible == 0U);
  CHECK(r.mon.counters().samples == 30000U);
  CHECK(r.mon.counters().duplicates == 0U);
  CHECK(r.mon.counters().gaps == 0U);
  CHECK(r.mon.counters().outliers == 0U);
  CHECK(r.mon.status_text().find("implausible=0 integrity=1 ") != std::string::npos);
  // Live and cumulative windows the twin's, to the byte; no drift flag ever raised; the integrity flag raised.
  CHECK(state_bytes(r.mon) == state_bytes(twin.mon));
  CHECK_FALSE(any_drift_flag_raised(r.published));
  bool integrity_raised = false;
  for (const protocol::HealthFlags& h : r.published) integrity_raised |= h[protocol::HealthCheck::kIntegrity] == protocol::Level::kFault;
  CHECK(integrity_raised);
  const std::vector<std::string> log = r.mon.take_log();
  REQUIRE(log.size() == 1U);
  CHECK(log[0].find("conflicting frame dropped: sequence 15001 with value 8388607") != std::string::npos);
}

TEST_CASE("the same forged frame in place of the real one is implausible, its sample a gap", "[monitor][gate]") {
  Feed r(50);
  r.run(15001);
  (void)r.next_counts();  // the real frame of 15001 never arrives
  r.send(Feed::frame(protocol::kNativeRateMax, r.seq++));
  r.run(1000);
  CHECK(r.mon.counters().implausible == 1U);
  CHECK(r.mon.counters().integrity == 0U);
  CHECK(r.mon.counters().gaps == 1U);
  CHECK(r.mon.counters().missing == 1U);
  CHECK_FALSE(any_drift_flag_raised(r.published));
}

TEST_CASE("a repeated sequence with another value raises integrity; the same bytes again are a duplicate", "[monitor][gate]") {
  Feed r(52);
  r.run(3000);
  const std::int32_t real = r.next_counts();
  const protocol::CanFrame f = Feed::frame(real, r.seq++);
  r.send(f);
  r.send(f);
  CHECK(r.mon.counters().duplicates == 1U);
  CHECK(r.mon.counters().integrity == 0U);
  // A plausible value (a few counts off) for an already taken sequence, also one 10 back.
  r.send(Feed::frame(real + 3, r.seq - 1));
  r.send(Feed::frame(7, r.seq - 10));
  CHECK(r.mon.counters().integrity == 2U);
  CHECK(r.mon.counters().duplicates == 1U);
  CHECK(r.mon.counters().samples == 3001U);
  r.run(1000);  // (data_raise_after + 1) blocks
  CHECK(r.mon.flags(0)[health::Flag::kIntegrity] == health::Level::kFault);
  CHECK(r.published.back()[protocol::HealthCheck::kIntegrity] == protocol::Level::kFault);
  r.run(3500);  // clear_after (5) clean blocks
  CHECK(r.mon.flags(0)[health::Flag::kIntegrity] == health::Level::kNominal);
}

TEST_CASE("a value beyond full scale is dropped; its sequence is a gap unless the real frame brings it", "[monitor][gate]") {
  firmware::DaemonConfig c = gate_config();
  c.full_scale_rad_s = 0.5;  // 500000 counts
  Feed r(53, c);
  Feed twin(53, c);
  r.run(2000);
  twin.run(2000);
  r.send(Feed::frame(500001, r.seq));  // one count beyond, with the next sequence
  r.send(Feed::frame(-500001, r.seq));
  r.run(1000);
  twin.run(1000);
  CHECK(r.mon.counters().implausible == 2U);
  CHECK(r.mon.counters().integrity == 0U);  // never taken, so nothing to conflict with
  CHECK(state_bytes(r.mon) == state_bytes(twin.mon));
  // Exactly at full scale is a sample; beyond it with no real frame for the sequence: a gap of one.
  r.send(Feed::frame(500000, r.seq++));
  r.send(Feed::frame(-600000, r.seq++));
  r.run(10);
  CHECK(r.mon.counters().implausible == 3U);
  CHECK(r.mon.counters().gaps == 1U);
  CHECK(r.mon.counters().missing == 1U);
}

TEST_CASE("a step beyond max_step_rad_s is taken only when the next frame confirms it", "[monitor][gate]") {
  SECTION("a lone spike is dropped (a conflict with the real frame of its sequence) and the real frame taken") {
    Feed r(54);
    Feed twin(54);
    r.run(2000);
    twin.run(2000);
    r.send(Feed::frame(3000000, r.seq));  // 3 rad/s from about 0.001: beyond the default 1 rad/s per sample
    r.run(1000);
    twin.run(1000);
    CHECK(r.mon.counters().implausible == 0U);
    CHECK(r.mon.counters().integrity == 1U);
    CHECK(r.mon.counters().samples == 3000U);
    CHECK(state_bytes(r.mon) == state_bytes(twin.mon));
  }
  SECTION("a lone spike in place of the real frame: dropped, its sample a gap of one") {
    Feed r(55);
    r.run(2000);
    (void)r.next_counts();
    r.send(Feed::frame(-3000000, r.seq++));
    r.run(100);
    CHECK(r.mon.counters().implausible == 1U);
    CHECK(r.mon.counters().gaps == 1U);
    CHECK(r.mon.counters().missing == 1U);
    CHECK(r.mon.counters().samples == 2100U);
  }
  SECTION("a real step of the rate (the following frames stay there) is taken, one frame late") {
    Feed r(56);
    r.run(2000);
    for (int i = 0; i < 100; ++i) r.send(Feed::frame(2000000 + r.next_counts(), r.seq++));
    CHECK(r.mon.counters().implausible == 0U);
    CHECK(r.mon.counters().samples == 2100U);
    CHECK(r.mon.held_frames() == 0U);
  }
  SECTION("after a gap of k samples the bound is k + 1 steps") {
    firmware::DaemonConfig c = gate_config();
    c.max_step_rad_s = 0.01;  // 10000 counts
    Feed r(57, c);
    for (int i = 0; i < 10; ++i) r.send(Feed::frame(0, r.seq++));
    r.seq += 4;  // 4 samples lost
    r.send(Feed::frame(49000, r.seq++));  // within 5 x 10000 of 0: taken at once
    CHECK(r.mon.held_frames() == 0U);
    CHECK(r.mon.counters().gaps == 1U);
    r.seq += 4;
    r.send(Feed::frame(49000 + 51000, r.seq++));  // beyond 5 x 10000: held ...
    CHECK(r.mon.held_frames() == 1U);
    r.send(Feed::frame(49000, r.seq++));  // ... and not confirmed by a frame back near 49000
    CHECK(r.mon.held_frames() == 0U);
    CHECK(r.mon.counters().implausible == 1U);
    CHECK(r.mon.counters().samples == 12U);
    CHECK(r.mon.counters().missing == 4U + 5U);  // the dropped frame's sample is missing too
  }
  SECTION("0 turns the rule off") {
    firmware::DaemonConfig c = gate_config();
    c.max_step_rad_s = 0.0;
    Feed r(58, c);
    r.run(2000);
    r.send(Feed::frame(3000000, r.seq++));
    CHECK(r.mon.counters().implausible == 0U);
    CHECK(r.mon.counters().samples == 2001U);
  }
}

TEST_CASE("reset_estimates empties both windows and keeps the sample index", "[monitor][gate]") {
  Feed r(59);
  r.run(5000);
  r.mon.reset_estimates();
  CHECK(r.mon.axis_next_index(0) == 5000);
  CHECK(r.mon.status_text().find("estimator_samples=0 ") != std::string::npos);
  // From here the same estimates as a monitor that never saw the first 5000 samples.
  Feed fresh(60);
  r.synth = sim::Synth(nominal_model(), 1000.0, 60, Feed::effects());
  fresh.seq = r.seq;
  fresh.t_ns = r.t_ns;
  r.run(6000);
  fresh.run(6000);
  CHECK(r.mon.counters().gaps == 0U);
  CHECK(r.mon.last_observation(0).arw_sf.value == fresh.mon.last_observation(0).arw_sf.value);
  CHECK(r.mon.last_observation(0).rrw_sf.value == fresh.mon.last_observation(0).rrw_sf.value);
  CHECK(r.mon.last_observation(0).bias_rad_s.value == fresh.mon.last_observation(0).bias_rad_s.value);
}

// The ADIS16405 recordings (PROVENANCE.md of the data set: +-300 deg/s, 0.05 deg/s per LSB, 100 Hz) hold the
// largest one-sample steps of real data we have, about 2.5 deg/s. With the sensor's full scale and the default
// step rule every sample of every axis of the three files passes.
TEST_CASE("ADIS16405: every real sample passes the full-scale and step rules", "[monitor][gate][reference][adis]") {
  for (const char* file : {"imudata-adis16405/adis16405_imu1.csv.gz", "imudata-adis16405/adis16405_imu2.csv.gz",
                           "imudata-adis16405/adis16405_imu3.csv.gz"}) {
    DRIFTWATCH_REQUIRE_DATA(path, file);
    CAPTURE(path);
    io::TextOptions t;
    t.columns = {"gyro_x_dps", "gyro_y_dps", "gyro_z_dps"};
    t.integrate = true;  // rates as they are (no mid-range offset removed)
    t.max_order = 2;
    const io::Recording rec = io::read_text(path, t);
    REQUIRE(rec.columns.size() == 3U);
    const double lsb_dps = rec.columns[0].quant.lsb;
    firmware::DaemonConfig c = gate_config();
    c.axes = 3;
    c.rate_hz = 100.0;
    c.rate_lsb_rad_s = lsb_dps * M_PI / 180.0;
    c.full_scale_rad_s = 300.0 * M_PI / 180.0;
    c.max_m = 64;
    c.live_window_points = 1024;
    c.bias_instability_m = 16;
    c.rrw_m = 64;
    c.ramp_m = 64;
    firmware::Monitor mon;
    REQUIRE(mon.init(c, nominal_model(), nullptr).empty());
    for (const io::Column& col : rec.columns) REQUIRE(col.offset == 0.0);
    std::int64_t largest_step = 0;
    std::size_t encoded = 0;
    for (std::size_t i = 0; i < rec.rows; ++i) {
      for (std::uint8_t ax = 0; ax < 3; ++ax) {
        const io::Column& col = rec.columns[ax];
        if (i > 0) largest_step = std::max<std::int64_t>(largest_step, std::llabs(col.counts[i] - col.counts[i - 1]));
        protocol::NativeSample s;
        s.axis = ax;
        s.rate_counts = static_cast<std::int32_t>(col.counts[i]);
        s.sequence = static_cast<std::uint32_t>(i) & protocol::kSequenceMask;
        protocol::CanFrame f;
        if (protocol::encode(s, f) == protocol::EncodeStatus::kOk) ++encoded;
        mon.on_frame(f, static_cast<std::int64_t>(i) * 10'000'000);
      }
    }
    REQUIRE(encoded == 3U * rec.rows);
    INFO("largest one-sample step " << static_cast<double>(largest_step) * lsb_dps << " deg/s");
    CHECK(largest_step > 0);
    CHECK(mon.counters().implausible == 0U);
    CHECK(mon.counters().integrity == 0U);
    CHECK(mon.counters().samples == 3U * rec.rows);
  }
}

TEST_CASE("init refuses periods that cannot be nanoseconds (a configuration not from the parser)", "[monitor][periods]") {
  for (const double bad : {1e300, 1e10, -1.0, std::nan("")}) {
    CAPTURE(bad);
    firmware::DaemonConfig c = gate_config();
    c.publish_period_s = bad;
    firmware::Monitor m;
    CHECK(m.init(c, nominal_model(), nullptr).find("[health] publish_period_s") != std::string::npos);
    c = gate_config();
    c.telemetry.period_s = bad;
    CHECK(m.init(c, nominal_model(), nullptr).find("[telemetry] period_s") != std::string::npos);
  }
}

TEST_CASE("a reference model without noise at the checks' taus is refused, naming the checks", "[monitor][model]") {
  model::Params empty;
  firmware::Monitor m;
  const std::string e = m.init(gate_config(), empty, nullptr);
  INFO(e);
  CHECK(e.find("no noise at the tau of the arw, bias_instability, rrw check(s)") != std::string::npos);
  CHECK(e.find("arw.N") != std::string::npos);
  model::Params deterministic;  // a bias and a ramp only: still no noise
  deterministic.set(model::Component::kBias, 1e-3);
  deterministic.set(model::Component::kRamp, 1e-6);
  CHECK(m.init(gate_config(), deterministic, nullptr).find("no noise") != std::string::npos);
  model::Params white;  // white rate alone gives D^2 > 0 at every tau
  white.set(model::Component::kArw, 1e-4);
  CHECK(m.init(gate_config(), white, nullptr).empty());
}
