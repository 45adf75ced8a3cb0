// libFuzzer target: the daemon's monitor (firmware/monitor) driven by arbitrary frame sequences and tick times on
// a fake clock. Input: byte 0 picks the configuration (axes 1..3, native or ARI input, telemetry on or off), then
// records of one opcode byte and its operands:
//   0 a well-formed native rate frame (valid CRC): axis, a sequence step (next, a small or large jump, backwards,
//     a one-off forged value, or the stream moving to 0 or anywhere), rate counts, status bits;
//   1 a raw frame: 4-byte identifier, DLC, 8 data bytes (garbage, mostly failing the CRC);
//   2 a tick: the clock advances by a 16-bit number of 0.1 ms steps (0 included);
//   3 bus events: socket drops, an error frame, link up / down;
//   4 an ARI frame (valid encoding) with three rate values.
// Properties checked after every record (any violation aborts):
//   - every frame the monitor sends decodes (health, heartbeat, SF telemetry, model parameter), from its own
//     source address, and the numbers sent match its counters (health_frames, heartbeats, sf_frames, model_frames);
//   - every native-rate frame is accounted for exactly once (rejected, duplicate, late, outlier, implausible,
//     conflicting, a sample, an invalid sample, or held awaiting confirmation: at most one per axis);
//   - per-axis samples sum to the total; levels are valid; mode() and status_text() do not fail;
//   - at the end, exported state imports into a second monitor and exports the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "monitor.hpp"
#include "protocol/ari.hpp"
#include "protocol/health.hpp"
#include "protocol/j1939_id.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/telemetry.hpp"

using namespace driftwatch;

namespace {

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool more() const { return n > 0; }
  std::uint8_t u8() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  std::uint32_t u16() { return static_cast<std::uint32_t>(u8()) | (static_cast<std::uint32_t>(u8()) << 8U); }
  std::uint32_t u24() { return u16() | (static_cast<std::uint32_t>(u8()) << 16U); }
  std::uint32_t u32() { return u24() | (static_cast<std::uint32_t>(u8()) << 24U); }
};

void check(bool ok) {
  if (!ok) std::abort();
}

struct Sent {
  std::uint64_t health = 0, heartbeat = 0, sf = 0, model = 0;
};

firmware::DaemonConfig make_config(std::uint8_t sel) {
  firmware::DaemonConfig c;
  c.axes = 1U + (sel % 3U);
  c.input = (sel & 0x08U) != 0U ? firmware::InputFormat::kAri : firmware::InputFormat::kNativeRate;
  c.rate_hz = 1000.0;
  c.max_m = 64;
  c.live_window_points = 256;
  c.arw_m = 2;
  c.bias_instability_m = 16;
  c.rrw_m = 64;
  c.ramp_m = 64;
  c.bias_m = 1;
  c.monitor.block_samples = 50;
  c.monitor.stuck_samples = 20;
  c.monitor.silent_timeout_ns = 250'000'000;
  c.telemetry.period_s = (sel & 0x10U) != 0U ? 0.0 : 1.0;
  c.telemetry.order_mask = (sel & 0x20U) != 0U ? 0x7U : 0x3U;
  c.telemetry.max_frames_per_s = 1000.0;
  if ((sel & 0x40U) != 0U) c.sensor_address = protocol::kDefaultSensorAddress;
  return c;
}

model::Params make_model() {
  model::Params p;
  p.set(model::Component::kBias, 1e-3);
  p.set(model::Component::kArw, 1e-4);
  p.set(model::Component::kBiasInstability, 1e-5);
  p.set(model::Component::kRrw, 1e-6);
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  Reader in{data, size};
  const firmware::DaemonConfig config = make_config(in.u8());
  Sent sent;
  firmware::Monitor mon;
  const std::string err = mon.init(config, make_model(), [&](const protocol::CanFrame& f) {
    check(f.extended);
    check(protocol::parse_j1939_id(f.id).source_address == config.monitor_address);
    switch (protocol::identify(f)) {
      case protocol::MessageKind::kHealth: {
        protocol::HealthFlags h;
        check(protocol::decode(f, h) == protocol::DecodeStatus::kOk);
        check(h.axis < config.axes);
        ++sent.health;
        break;
      }
      case protocol::MessageKind::kHeartbeat: {
        protocol::Heartbeat h;
        check(protocol::decode(f, h) == protocol::DecodeStatus::kOk);
        ++sent.heartbeat;
        break;
      }
      case protocol::MessageKind::kSfTelemetry: {
        protocol::SfTelemetry t;
        check(protocol::decode(f, t) == protocol::DecodeStatus::kOk);
        check(t.axis < config.axes);
        ++sent.sf;
        break;
      }
      case protocol::MessageKind::kModelParam: {
        protocol::ModelParam m;
        check(protocol::decode(f, m) == protocol::DecodeStatus::kOk);
        ++sent.model;
        break;
      }
      default: check(false);
    }
  });
  check(err.empty());

  std::int64_t now_ns = 1'000'000'000;
  std::uint32_t seq[3] = {0, 0, 0};
  std::uint64_t native_frames = 0;  // native-rate frames of a configured axis handed in (native input only)
  while (in.more()) {
    const std::uint8_t op = in.u8();
    protocol::CanFrame f;
    switch (op % 5U) {
      case 0: {
        protocol::NativeSample s;
        const std::uint8_t b = in.u8();
        s.axis = static_cast<std::uint8_t>(b % 3U);
        std::uint32_t& q = seq[s.axis];
        bool forged = false;
        switch ((b >> 2U) & 7U) {
          case 0: case 1: case 2: q += 1U; break;
          case 3: q += 1U + in.u8(); break;                 // a small gap
          case 4: q += in.u16() * 16U; break;               // a large jump (up to 2^20)
          case 5: q -= in.u8(); break;                      // backwards (duplicates, late, stale)
          case 6: forged = true; break;                     // anywhere, once (a forged frame); the stream goes on
          default: q = (op & 0x80U) != 0U ? in.u24() : 0U; break;  // the stream moves (restart to 0 or anywhere)
        }
        s.sequence = (forged ? in.u24() : q) & protocol::kSequenceMask;
        s.rate_counts = static_cast<std::int32_t>(in.u24() << 8U) >> 8;  // int24
        s.saturated = (b & 0x20U) != 0U;
        s.invalid = (b & 0x40U) != 0U && (b & 0x80U) != 0U;
        s.initialising = (b & 0x80U) != 0U && (b & 0x40U) == 0U && (op & 0x80U) != 0U;
        check(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
        break;
      }
      case 1: {
        f.id = in.u32() & protocol::kEffMask;
        f.extended = (op & 0x80U) == 0U;
        if (!f.extended) f.id &= protocol::kSffMask;
        f.dlc = static_cast<std::uint8_t>(in.u8() % 9U);
        for (std::uint8_t& d : f.data) d = in.u8();
        break;
      }
      case 2:
        now_ns += static_cast<std::int64_t>(in.u16()) * 100'000;
        mon.tick(now_ns);
        break;
      case 3: {
        const std::uint8_t b = in.u8();
        if ((b & 3U) == 0U) mon.on_socket_drops(in.u8());
        if ((b & 3U) == 1U) mon.on_error_frame(in.u16(), in.u8());
        if ((b & 3U) == 2U) mon.set_link((b & 4U) != 0U);
        break;
      }
      default: {
        protocol::AngularRateInfo a;
        for (std::int32_t& r : a.rate_counts) r = static_cast<std::int32_t>(in.u16() % 0xFB00U) - protocol::kAriRateOffsetCounts;
        if (protocol::encode(a, f) != protocol::EncodeStatus::kOk) continue;
        break;
      }
    }
    if (op % 5U == 2U || op % 5U == 3U) {
      // fall through to the invariants
    } else {
      if (config.input == firmware::InputFormat::kNativeRate && f.extended &&
          protocol::identify(f) == protocol::MessageKind::kNativeRate && protocol::axis_of(f) < config.axes &&
          (config.sensor_address < 0 || protocol::parse_j1939_id(f.id).source_address == config.sensor_address))
        ++native_frames;
      mon.on_frame(f, now_ns);
    }
    // Invariants.
    const firmware::MonitorCounters& c = mon.counters();
    check(sent.health == c.health_frames && sent.heartbeat == c.heartbeats && sent.sf == c.sf_frames && sent.model == c.model_frames);
    if (config.input == firmware::InputFormat::kNativeRate) {
      // Rejected frames of a configured axis's PGN are native frames too; everything else is foreign.
      const std::uint64_t accounted =
          c.rejected + c.duplicates + c.late + c.outliers + c.implausible + c.integrity + c.samples + c.invalid;
      check(mon.held_frames() <= config.axes && accounted + mon.held_frames() == native_frames);
    }
    std::uint64_t per_axis = 0;
    for (unsigned a = 0; a < mon.axes(); ++a) {
      per_axis += mon.axis_samples(a);
      for (std::size_t i = 0; i < health::kFlagCount; ++i) check(static_cast<unsigned>(mon.flags(a).level[i]) <= 2U);
    }
    check(per_axis == c.samples);
    check(static_cast<unsigned>(mon.mode()) <= protocol::kMonitorModeMax);
  }
  check(!mon.status_text().empty());
  (void)mon.take_log();
  // Exported state round-trips through a second monitor of the same configuration.
  const std::vector<firmware::AxisState> st = mon.export_state();
  firmware::Monitor other;
  check(other.init(config, make_model(), nullptr).empty());
  check(other.import_state(st).empty());
  const std::vector<firmware::AxisState> st2 = other.export_state();
  check(st2.size() == st.size());
  for (std::size_t i = 0; i < st.size(); ++i) check(st2[i].estimator == st[i].estimator && st2[i].next_index == st[i].next_index);
  return 0;
}
