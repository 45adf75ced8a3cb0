// The monitor's buffered estimator input (Monitor::set_push_batch): one frame stream with gaps, duplicates,
// saturated and invalid samples, a confirmed resync, a rate step, telemetry reports and state exports,
// through the per-sample path (push() at once) and through buffers of several sizes. Every frame sent, the
// status text and the exported estimator bytes must be the same, byte for byte. The common frame's own
// decode (Monitor::on_frame) against the classification and decode of every other frame: frames near its
// identifier and data pattern, judged the same with the common path (buffered) and without it (batch 0).
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "daemon_test_config.hpp"
#include "monitor.hpp"
#include "protocol/crc8.hpp"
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

namespace {

// The native rate frame of `axis` with the CRC recomputed over its identifier's PGN and the data bytes as set.
protocol::CanFrame with_crc(protocol::CanFrame f) {
  const std::uint32_t pgn = (f.id >> 8) & 0x3FFFFU;
  std::uint8_t bytes[9] = {static_cast<std::uint8_t>(pgn & 0xFFU), static_cast<std::uint8_t>((pgn >> 8) & 0xFFU)};
  std::memcpy(bytes + 2, f.data, 7);
  f.data[7] = protocol::crc8_j1850(bytes, 9);
  return f;
}

// One 3-axis stream with, every few frames, a variant of the next common frame that is close to the common
// frame's identifier pattern or data (other source address, priority, PGN, identifier beyond 29 bits, standard
// identifier, DLC, CRC, status and reserved bits); the status text after every variant and the frames sent.
std::vector<std::string> run_variants(std::size_t batch, int sensor_address, double max_step_rad_s,
                                      std::vector<protocol::CanFrame>& sent) {
  firmware::DaemonConfig c = batch_config();
  c.sensor_address = sensor_address;
  c.full_scale_rad_s = 4.0;  // the far step (4.2 rad/s) lands beyond full scale
  c.max_step_rad_s = max_step_rad_s;  // 0: no step check, so that full scale alone drops the far step
  firmware::Monitor mon;
  REQUIRE(mon.init(c, batch_model(), [&](const protocol::CanFrame& f) { sent.push_back(f); }).empty());
  mon.set_push_batch(batch);
  std::vector<std::string> out;
  sim::SensorEffects fx;
  fx.lsb_rad_s = 1e-6;
  sim::Synth synth(batch_model(), 1000.0, 21, fx);
  std::uint32_t seq[3] = {0, 0, 0};
  std::int64_t t_ns = 0;
  const std::uint8_t sa = sensor_address >= 0 ? static_cast<std::uint8_t>(sensor_address) : protocol::kDefaultSensorAddress;
  for (std::uint32_t i = 0; i < 6000; ++i) {
    t_ns += 1'000'000;
    for (std::uint8_t ax = 0; ax < 3; ++ax) {
      protocol::NativeSample s;
      s.axis = ax;
      s.rate_counts = static_cast<std::int32_t>(synth.next().counts);
      s.sequence = seq[ax] & protocol::kSequenceMask;
      s.source_address = sa;
      protocol::CanFrame f;
      REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
      if (i % 5U == 2U) {
        protocol::CanFrame v = f;
        switch ((i / 5U + ax) % 14U) {
          case 0: v.id = (v.id & ~0xFFU) | static_cast<std::uint8_t>(sa + 1U); break;  // another source address
          case 1: v.id ^= 0x1CU << 24; break;                                          // another priority
          case 2: v.id |= 1U << 29; break;                                             // beyond 29 bits
          case 3: v.extended = false; break;
          case 4: v.dlc = 7; break;
          case 5: v.data[7] ^= 0x10U; break;                                           // bad CRC
          case 6: v = with_crc([&] { protocol::CanFrame w = v; w.id = (w.id & ~0x3FF00U) | (0xFF13U << 8 & 0x3FF00U); return w; }()); break;
          case 7: v = with_crc([&] { protocol::CanFrame w = v; w.id += 4U << 8; return w; }()); break;   // angle PGN
          case 8: v = with_crc([&] { protocol::CanFrame w = v; w.id ^= 0x10U << 16; return w; }()); break;  // PF 0xEF: PDU1
          case 9: v = with_crc([&] { protocol::CanFrame w = v; w.data[6] |= 0x01U; return w; }()); break;   // saturated
          case 10: v = with_crc([&] { protocol::CanFrame w = v; w.data[6] = static_cast<std::uint8_t>(w.data[6] & 0x07U); return w; }()); break;  // reserved bits 0
          case 11: v = with_crc([&] { protocol::CanFrame w = v; w.data[6] |= 0x04U; return w; }()); break;  // initialising
          case 12: v = with_crc([&] { protocol::CanFrame w = v; w.data[2] ^= 0x10U; return w; }()); break;  // step of 1.05 rad/s
          default: v = with_crc([&] { protocol::CanFrame w = v; w.data[2] ^= 0x40U; return w; }()); break;  // step of 4.2 rad/s
        }
        mon.on_frame(v, t_ns);
        out.push_back(mon.status_text());
      }
      mon.on_frame(f, t_ns);
      ++seq[ax];
    }
    if (i % 50U == 49U) mon.tick(t_ns);
  }
  mon.tick(t_ns + 50'000'000);
  out.push_back(mon.status_text() + state_bytes(mon));
  return out;
}

}  // namespace

TEST_CASE("common frame path: frames near its identifier and data pattern are judged as one push() per sample judges them", "[monitor]") {
  for (const int sensor_address : {-1, 0x42}) {
    const double max_step_rad_s = sensor_address < 0 ? 1.0 : 0.0;
    CAPTURE(sensor_address, max_step_rad_s);
    std::vector<protocol::CanFrame> ref_sent;
    const std::vector<std::string> ref = run_variants(0, sensor_address, max_step_rad_s, ref_sent);
    std::vector<protocol::CanFrame> sent;
    const std::vector<std::string> got = run_variants(firmware::Monitor::kPushBatchMax, sensor_address, max_step_rad_s, sent);
    REQUIRE(got.size() == ref.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
      INFO("after variant " << k);
      REQUIRE(got[k] == ref[k]);
    }
    REQUIRE(sent.size() == ref_sent.size());
    for (std::size_t i = 0; i < sent.size(); ++i) REQUIRE(sent[i] == ref_sent[i]);  // field by field: CanFrame has padding
    // Every kind of variant reached its counter (the stream exercises what it is meant to).
    const std::string& last = ref.back();
    for (const char* key : {"rejected=", "saturated=", "invalid=", "implausible="}) {
      INFO(key);
      const std::size_t at = last.find(key);
      REQUIRE(at != std::string::npos);
      REQUIRE(last.compare(at + std::strlen(key), 2, "0 ") != 0);
    }
  }
}
