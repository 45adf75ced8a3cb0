// The monitor's buffered estimator input (Monitor::set_push_batch): one frame stream with gaps, duplicates,
// saturated and invalid samples, a confirmed resync, a rate step, telemetry reports and state exports,
// through the per-sample path (push() at once) and through buffers of several sizes. Every frame sent, the
// status text and the exported estimator bytes must be the same, byte for byte.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "daemon_test_config.hpp"
#include "monitor.hpp"
#include "protocol/native.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;

namespace {

firmware::DaemonConfig batch_config() {
  firmware::DaemonConfig c = testing::vcan_daemon_config(3);
  c.telemetry.period_s = 2.0;  // reports read the estimates between evaluations
  c.telemetry.max_frames_per_s = 200.0;
  return c;
}

model::Params batch_model() { return testing::nominal_model(); }

struct Run {
  std::vector<protocol::CanFrame> sent;
  std::vector<std::string> snapshots;  // status text and state bytes, taken during the stream and at its end
};

std::string state_bytes(const firmware::Monitor& m) {
  std::string out;
  for (const firmware::AxisState& s : m.export_state()) {
    out += std::to_string(s.axis) + ":" + std::to_string(s.next_index) + ":" + std::to_string(s.samples) + ":";
    out.append(reinterpret_cast<const char*>(s.estimator.data()), s.estimator.size());
  }
  return out;
}

Run run_stream(std::size_t batch) {
  Run run;
  firmware::Monitor mon;
  REQUIRE(mon.init(batch_config(), batch_model(), [&](const protocol::CanFrame& f) { run.sent.push_back(f); }).empty());
  mon.set_push_batch(batch);
  sim::SensorEffects fx;
  fx.lsb_rad_s = 1e-6;
  sim::Synth synth[3] = {sim::Synth(batch_model(), 1000.0, 11, fx), sim::Synth(batch_model(), 1000.0, 12, fx),
                         sim::Synth(batch_model(), 1000.0, 13, fx)};
  std::uint32_t seq[3] = {0, 0, 0};
  std::int64_t t_ns = 0;
  auto send = [&](std::uint8_t axis, std::int32_t counts, std::uint32_t sequence, bool saturated, bool invalid) {
    protocol::NativeSample s;
    s.axis = axis;
    s.rate_counts = counts;
    s.sequence = sequence & protocol::kSequenceMask;
    s.saturated = saturated;
    s.invalid = invalid;
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    mon.on_frame(f, t_ns);
  };
  for (std::uint32_t i = 0; i < 30000; ++i) {
    t_ns += 1'000'000;
    for (std::uint8_t ax = 0; ax < 3; ++ax) {
      auto counts = static_cast<std::int32_t>(synth[ax].next().counts);
      if (ax == 2 && i >= 15000) counts += 10000;  // a rate step of 0.01 rad/s
      if (ax == 1 && i % 7919U == 100U) seq[ax] += 5;          // gaps of 5 samples
      if (ax == 0 && i % 4001U == 17U) send(ax, counts, seq[ax] - 1U, false, false);  // a duplicate sequence
      if (ax == 0 && i == 21000) seq[ax] += 200000;            // a far jump, confirmed by the next frame: a resync
      send(ax, counts, seq[ax], ax == 1 && i % 3001U == 5U, ax == 2 && i % 2003U == 9U);
      ++seq[ax];
    }
    if (i % 50U == 49U) mon.tick(t_ns);
    if (i % 6007U == 3000U) run.snapshots.push_back(mon.status_text() + state_bytes(mon));
  }
  mon.tick(t_ns + 50'000'000);
  run.snapshots.push_back(mon.status_text() + state_bytes(mon));
  return run;
}

}  // namespace

TEST_CASE("buffered estimator input: the same frames, status and state bytes as one push() per sample", "[monitor]") {
  const Run ref = run_stream(0);
  REQUIRE(ref.sent.size() > 1000U);
  REQUIRE(ref.snapshots.size() == 6U);
  // The stream did what it is meant to exercise.
  REQUIRE(ref.snapshots.back().find("resyncs=1 ") != std::string::npos);
  REQUIRE(ref.snapshots.back().find("gaps=4 ") != std::string::npos);
  for (const std::size_t batch : {std::size_t{1}, std::size_t{7}, std::size_t{64}, firmware::Monitor::kPushBatchMax}) {
    CAPTURE(batch);
    const Run r = run_stream(batch);
    REQUIRE(r.sent.size() == ref.sent.size());
    for (std::size_t i = 0; i < r.sent.size(); ++i) {
      INFO("frame " << i);
      REQUIRE(r.sent[i].id == ref.sent[i].id);
      REQUIRE(r.sent[i].dlc == ref.sent[i].dlc);
      REQUIRE(std::memcmp(r.sent[i].data, ref.sent[i].data, sizeof r.sent[i].data) == 0);
    }
    REQUIRE(r.snapshots.size() == ref.snapshots.size());
    for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
      INFO("snapshot " << k);
      REQUIRE(r.snapshots[k] == ref.snapshots[k]);
    }
  }
}
