// Codec tests: bytes against a naive layout reference written from the documented tables, round trips at every
// field's limits, random round trips (printed seed), and rejection of malformed frames with the right reason.
#include <cfloat>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <limits>
#include <random>

#include <catch2/catch.hpp>

#include "model/components.hpp"
#include "protocol/ari.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/telemetry.hpp"
#include "reference.hpp"

using namespace driftwatch::protocol;
using namespace driftwatch::test;

namespace {

std::uint32_t fbits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float bitsf(std::uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
unsigned lv(Level l) { return static_cast<unsigned>(l); }

// ---- naive reference encoders, straight from the tables in the headers / docs/protocol.md ----
struct RefFrame {
  std::uint32_t id = 0;
  std::uint8_t data[8] = {};
};

RefFrame ref(const AngularRateInfo& m) {
  RefFrame f;
  f.id = ref_id(m.priority, 61482, m.source_address);
  for (unsigned a = 0; a < 3; ++a) {
    std::uint64_t raw = m.rate_state[a] == AriRateState::kValid ? static_cast<std::uint64_t>(m.rate_counts[a] + 32000)
                        : m.rate_state[a] == AriRateState::kError ? 0xFEFF : 0xFFFF;
    ref_set(f.data, 16 * a, 16, raw);
    ref_set(f.data, 48 + 2 * a, 2, lv(m.figure_of_merit[a]));
  }
  ref_set(f.data, 54, 2, 3);
  ref_set(f.data, 56, 8, m.latency_raw);
  return f;
}

RefFrame ref(const NativeSample& m) {
  RefFrame f;
  const std::uint32_t pgn = (m.kind == NativeKind::kRate ? 0xFF10u : 0xFF14u) + m.axis;
  f.id = ref_id(m.priority, pgn, m.source_address);
  const std::uint64_t v = m.kind == NativeKind::kRate ? static_cast<std::uint64_t>(static_cast<std::int64_t>(m.rate_counts) & 0xFFFFFF)
                                                      : (m.angle_counts & 0xFFFFFFu);
  ref_set(f.data, 0, 24, v);
  ref_set(f.data, 24, 24, m.sequence & 0xFFFFFFu);
  ref_set(f.data, 48, 1, m.saturated);
  ref_set(f.data, 49, 1, m.invalid);
  ref_set(f.data, 50, 1, m.initialising);
  ref_set(f.data, 51, 5, 0x1F);
  f.data[7] = ref_e2e(pgn, f.data);
  return f;
}

RefFrame ref(const NativeSensorInfo& m) {
  RefFrame f;
  f.id = ref_id(m.priority, 0xFF18, m.source_address);
  ref_set(f.data, 0, 16, static_cast<std::uint16_t>(m.temperature));
  ref_set(f.data, 16, 24, m.sequence & 0xFFFFFFu);
  ref_set(f.data, 40, 2, lv(m.state));
  ref_set(f.data, 42, 6, 0x3F);
  ref_set(f.data, 48, 4, m.counter);
  ref_set(f.data, 52, 4, 0xF);
  f.data[7] = ref_e2e(0xFF18, f.data);
  return f;
}

RefFrame ref(const HealthFlags& m) {
  RefFrame f;
  const std::uint32_t pgn = 0xFF20u + m.axis;
  f.id = ref_id(m.priority, pgn, m.source_address);
  for (unsigned i = 0; i < 10; ++i) ref_set(f.data, 2 * i, 2, lv(m.check[i]));
  ref_set(f.data, 20, 2, lv(m.overall));
  ref_set(f.data, 22, 2, lv(m.check[10]));  // integrity, in the bits that were reserved
  ref_set(f.data, 24, 24, m.sample_index & 0xFFFFFFu);
  ref_set(f.data, 48, 4, m.counter);
  ref_set(f.data, 52, 4, 0xF);
  f.data[7] = ref_e2e(pgn, f.data);
  return f;
}

RefFrame ref(const SfTelemetry& m) {
  RefFrame f;
  f.id = ref_id(m.priority, 0xFF30, m.source_address);
  ref_set(f.data, 0, 2, m.axis);
  ref_set(f.data, 2, 3, m.order);
  ref_set(f.data, 5, 1, static_cast<unsigned>(m.window));
  ref_set(f.data, 6, 2, lv(m.state));
  ref_set(f.data, 8, 8, m.tau_index);
  ref_set(f.data, 16, 32, fbits(m.value_rad2));
  ref_set(f.data, 48, 4, m.counter);
  ref_set(f.data, 52, 4, 0xF);
  f.data[7] = ref_e2e(0xFF30, f.data);
  return f;
}

RefFrame ref(const ModelParam& m) {
  RefFrame f;
  f.id = ref_id(m.priority, 0xFF31, m.source_address);
  ref_set(f.data, 0, 2, m.axis);
  ref_set(f.data, 2, 2, m.param_index);
  ref_set(f.data, 4, 2, lv(m.state));
  ref_set(f.data, 6, 2, 3);
  ref_set(f.data, 8, 8, m.component);
  ref_set(f.data, 16, 32, fbits(m.value));
  ref_set(f.data, 48, 4, m.counter);
  ref_set(f.data, 52, 4, 0xF);
  f.data[7] = ref_e2e(0xFF31, f.data);
  return f;
}

RefFrame ref(const Heartbeat& m) {
  RefFrame f;
  f.id = ref_id(m.priority, 0xFF3F, m.source_address);
  ref_set(f.data, 0, 32, m.uptime_s);
  ref_set(f.data, 32, 4, static_cast<unsigned>(m.mode));
  ref_set(f.data, 36, 2, lv(m.overall));
  ref_set(f.data, 38, 2, 3);
  ref_set(f.data, 40, 8, m.version);
  ref_set(f.data, 48, 4, m.counter);
  ref_set(f.data, 52, 4, 0xF);
  f.data[7] = ref_e2e(0xFF3F, f.data);
  return f;
}

// ---- field-by-field equality ----
bool same(const AngularRateInfo& a, const AngularRateInfo& b) {
  for (unsigned i = 0; i < 3; ++i) {
    if (a.rate_state[i] != b.rate_state[i] || a.figure_of_merit[i] != b.figure_of_merit[i]) return false;
    if (a.rate_state[i] == AriRateState::kValid && a.rate_counts[i] != b.rate_counts[i]) return false;
  }
  return a.latency_raw == b.latency_raw && a.priority == b.priority && a.source_address == b.source_address;
}
bool same(const NativeSample& a, const NativeSample& b) {
  if (a.kind != b.kind || a.axis != b.axis || a.saturated != b.saturated || a.invalid != b.invalid ||
      a.initialising != b.initialising || a.priority != b.priority || a.source_address != b.source_address) {
    return false;
  }
  if ((a.sequence & 0xFFFFFFu) != b.sequence) return false;
  return a.kind == NativeKind::kRate ? a.rate_counts == b.rate_counts : (a.angle_counts & 0xFFFFFFu) == b.angle_counts;
}
bool same(const NativeSensorInfo& a, const NativeSensorInfo& b) {
  return a.temperature == b.temperature && (a.sequence & 0xFFFFFFu) == b.sequence && a.state == b.state &&
         a.counter == b.counter && a.priority == b.priority && a.source_address == b.source_address;
}
bool same(const HealthFlags& a, const HealthFlags& b) {
  for (std::size_t i = 0; i < kHealthCheckCount; ++i) {
    if (a.check[i] != b.check[i]) return false;
  }
  return a.axis == b.axis && a.overall == b.overall && (a.sample_index & 0xFFFFFFu) == b.sample_index &&
         a.counter == b.counter && a.priority == b.priority && a.source_address == b.source_address;
}
bool same(const SfTelemetry& a, const SfTelemetry& b) {
  return a.axis == b.axis && a.order == b.order && a.window == b.window && a.state == b.state &&
         a.tau_index == b.tau_index && fbits(a.value_rad2) == fbits(b.value_rad2) && a.counter == b.counter &&
         a.priority == b.priority && a.source_address == b.source_address;
}
bool same(const ModelParam& a, const ModelParam& b) {
  return a.axis == b.axis && a.component == b.component && a.param_index == b.param_index && a.state == b.state &&
         fbits(a.value) == fbits(b.value) && a.counter == b.counter && a.priority == b.priority &&
         a.source_address == b.source_address;
}
bool same(const Heartbeat& a, const Heartbeat& b) {
  return a.uptime_s == b.uptime_s && a.mode == b.mode && a.overall == b.overall && a.version == b.version &&
         a.counter == b.counter && a.priority == b.priority && a.source_address == b.source_address;
}

// Encodes, compares with the reference bytes and ID, decodes, compares fields.
template <class M>
void check_roundtrip(const M& m) {
  CanFrame f;
  REQUIRE(encode(m, f) == EncodeStatus::kOk);
  const RefFrame r = ref(m);
  CHECK(f.extended);
  CHECK(f.dlc == 8);
  CHECK(f.id == r.id);
  for (int i = 0; i < 8; ++i) {
    CAPTURE(i);
    CHECK(f.data[i] == r.data[i]);
  }
  M back;
  REQUIRE(decode(f, back) == DecodeStatus::kOk);
  CHECK(same(m, back));
}

template <class M>
void check_rejected(const M& m) {
  CanFrame f;
  CHECK(encode(m, f) == EncodeStatus::kOutOfRange);
}

Level rlevel(std::mt19937_64& g) { return static_cast<Level>(g() % 4); }

AngularRateInfo random_ari(std::mt19937_64& g) {
  AngularRateInfo m;
  for (unsigned a = 0; a < 3; ++a) {
    const unsigned s = static_cast<unsigned>(g() % 8);
    m.rate_state[a] = s == 0 ? AriRateState::kError : s == 1 ? AriRateState::kNotAvailable : AriRateState::kValid;
    m.rate_counts[a] = m.rate_state[a] == AriRateState::kValid ? static_cast<std::int32_t>(g() % 64256) - 32000 : 0;
    m.figure_of_merit[a] = rlevel(g);
  }
  const unsigned lat = static_cast<unsigned>(g() % 253);
  m.latency_raw = static_cast<std::uint8_t>(lat <= 250 ? lat : lat + 3);  // 0..250, 0xFE, 0xFF
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
NativeSample random_native(std::mt19937_64& g) {
  NativeSample m;
  m.kind = (g() & 1) ? NativeKind::kRate : NativeKind::kAngle;
  m.axis = static_cast<std::uint8_t>(g() % 3);
  m.rate_counts = static_cast<std::int32_t>(g() % (1u << 24)) - (1 << 23);
  m.angle_counts = static_cast<std::uint32_t>(g());
  m.sequence = static_cast<std::uint32_t>(g());
  m.saturated = (g() & 1) != 0;
  m.invalid = (g() & 1) != 0;
  m.initialising = (g() & 1) != 0;
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
NativeSensorInfo random_info(std::mt19937_64& g) {
  NativeSensorInfo m;
  m.temperature = static_cast<std::int16_t>(static_cast<std::uint16_t>(g()));
  m.sequence = static_cast<std::uint32_t>(g());
  m.state = rlevel(g);
  m.counter = static_cast<std::uint8_t>(g() % 16);
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
HealthFlags random_health(std::mt19937_64& g) {
  HealthFlags m;
  m.axis = static_cast<std::uint8_t>(g() % 3);
  for (auto& c : m.check) c = rlevel(g);
  m.overall = rlevel(g);
  m.sample_index = static_cast<std::uint32_t>(g());
  m.counter = static_cast<std::uint8_t>(g() % 16);
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
float random_finite(std::mt19937_64& g, bool nonneg) {
  while (true) {
    std::uint32_t u = static_cast<std::uint32_t>(g());
    if (nonneg) u &= 0x7FFFFFFFu;
    if ((u & 0x7F800000u) != 0x7F800000u) return bitsf(u);
  }
}
SfTelemetry random_sf(std::mt19937_64& g) {
  SfTelemetry m;
  m.axis = static_cast<std::uint8_t>(g() % 3);
  m.order = static_cast<std::uint8_t>(1 + g() % 4);
  m.window = (g() & 1) ? SfWindow::kLive : SfWindow::kCumulative;
  m.state = rlevel(g);
  m.tau_index = static_cast<std::uint8_t>(g());
  m.value_rad2 = random_finite(g, true);
  m.counter = static_cast<std::uint8_t>(g() % 16);
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
ModelParam random_mp(std::mt19937_64& g) {
  namespace model = driftwatch::model;
  ModelParam m;
  m.axis = static_cast<std::uint8_t>(g() % 3);
  m.component = static_cast<std::uint8_t>(g() % model::kComponentCount);
  m.param_index = static_cast<std::uint8_t>(g() % model::kComponents[m.component].param_count);
  m.state = rlevel(g);
  m.value = random_finite(g, false);
  m.counter = static_cast<std::uint8_t>(g() % 16);
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}
Heartbeat random_hb(std::mt19937_64& g) {
  Heartbeat m;
  m.uptime_s = static_cast<std::uint32_t>(g());
  m.mode = static_cast<MonitorMode>(g() % 5);
  m.overall = rlevel(g);
  m.version = static_cast<std::uint8_t>(g());
  m.counter = static_cast<std::uint8_t>(g() % 16);
  m.priority = static_cast<std::uint8_t>(g() % 8);
  m.source_address = static_cast<std::uint8_t>(g());
  return m;
}

// Reseals a crafted payload with a correct CRC so that only the field check can reject it.
void reseal(CanFrame& f) {
  const std::uint32_t pgn = (f.id >> 8) & 0x3FFFF;
  f.data[7] = ref_e2e(pgn, f.data);
}

}  // namespace

TEST_CASE("protocol.ari: published example frames decode", "[protocol][ari]") {
  // Honeywell TARS example 0CF02AE2: 00 7D 00 7D 00 7D 00 05 (zero rates), and the canmatrix check of
  // ecosystem.md §2.5: 007D007D107D0005 -> yaw 0.125 deg/s (16 counts), latency raw 5.
  CanFrame f;
  f.id = 0x0CF02AE2;
  f.extended = true;
  f.dlc = 8;
  const std::uint8_t tars[8] = {0x00, 0x7D, 0x00, 0x7D, 0x00, 0x7D, 0x00, 0x05};
  std::memcpy(f.data, tars, 8);
  AngularRateInfo m;
  REQUIRE(decode(f, m) == DecodeStatus::kOk);
  for (unsigned a = 0; a < 3; ++a) {
    CHECK(m.rate_state[a] == AriRateState::kValid);
    CHECK(m.rate_counts[a] == 0);
    CHECK(m.figure_of_merit[a] == Level::kNominal);
  }
  CHECK(m.latency_raw == 5);
  CHECK(m.source_address == 0xE2);
  CHECK(m.priority == 3);
  f.data[4] = 0x10;
  REQUIRE(decode(f, m) == DecodeStatus::kOk);
  CHECK(m.rate_counts[2] == 16);
  CHECK(m.rate_counts[2] * kAriRateLsbDegS == Approx(0.125));
}

TEST_CASE("protocol.ari: round trip at the limits and J1939 indicators", "[protocol][ari]") {
  AngularRateInfo m;
  m.rate_counts[0] = kAriRateCountsMin;  // -250 deg/s, raw 0
  m.rate_counts[1] = kAriRateCountsMax;  // 250.992 deg/s, raw 0xFAFF
  m.rate_counts[2] = 0;
  m.figure_of_merit[0] = Level::kNominal;
  m.figure_of_merit[1] = Level::kFault;
  m.figure_of_merit[2] = Level::kNotAvailable;
  for (std::uint8_t lat : {std::uint8_t{0}, std::uint8_t{250}, std::uint8_t{0xFE}, std::uint8_t{0xFF}}) {
    m.latency_raw = lat;
    check_roundtrip(m);
  }
  m.rate_state[0] = AriRateState::kError;
  m.rate_state[2] = AriRateState::kNotAvailable;
  check_roundtrip(m);

  AngularRateInfo bad;
  bad.rate_counts[1] = kAriRateCountsMax + 1;
  check_rejected(bad);
  bad = AngularRateInfo{};
  bad.rate_counts[0] = kAriRateCountsMin - 1;
  check_rejected(bad);
  for (std::uint8_t lat = 251; lat <= 253; ++lat) {
    bad = AngularRateInfo{};
    bad.latency_raw = lat;
    check_rejected(bad);
  }
}

TEST_CASE("protocol.ari: J1939 error and not-available ranges, undefined codes rejected", "[protocol][ari]") {
  AngularRateInfo m;
  CanFrame f;
  REQUIRE(encode(m, f) == EncodeStatus::kOk);
  auto with_raw = [&](std::uint16_t raw) {
    CanFrame g = f;
    g.data[2] = static_cast<std::uint8_t>(raw);
    g.data[3] = static_cast<std::uint8_t>(raw >> 8);
    return g;
  };
  AngularRateInfo out;
  REQUIRE(decode(with_raw(0xFE00), out) == DecodeStatus::kOk);
  CHECK(out.rate_state[1] == AriRateState::kError);
  REQUIRE(decode(with_raw(0xFFAB), out) == DecodeStatus::kOk);
  CHECK(out.rate_state[1] == AriRateState::kNotAvailable);
  CHECK(decode(with_raw(0xFB00), out) == DecodeStatus::kOutOfRange);
  CHECK(decode(with_raw(0xFDFF), out) == DecodeStatus::kOutOfRange);
  CanFrame lat = f;
  lat.data[7] = 252;
  CHECK(decode(lat, out) == DecodeStatus::kOutOfRange);
}

TEST_CASE("protocol.native: round trip at the limits, wrapping fields", "[protocol][native]") {
  NativeSample m;
  for (std::uint8_t axis = 0; axis < 3; ++axis) {
    m.axis = axis;
    m.kind = NativeKind::kRate;
    for (std::int32_t c : {kNativeRateMin, kNativeRateMax, 0, -1, 1}) {
      m.rate_counts = c;
      for (std::uint32_t seq : {0u, 0xFFFFFFu, 0x1000000u, 0xFFFFFFFFu}) {
        m.sequence = seq;
        CAPTURE(axis, c, seq);
        check_roundtrip(m);
      }
    }
    m.kind = NativeKind::kAngle;
    for (std::uint32_t ang : {0u, 0xFFFFFFu, 0x1000000u, 0xFFFFFFFFu}) {
      m.angle_counts = ang;
      m.saturated = true;
      m.invalid = true;
      m.initialising = true;
      CAPTURE(axis, ang);
      check_roundtrip(m);
    }
  }
  NativeSample bad;
  bad.rate_counts = kNativeRateMax + 1;
  check_rejected(bad);
  bad.rate_counts = kNativeRateMin - 1;
  check_rejected(bad);
  bad = NativeSample{};
  bad.axis = 3;
  check_rejected(bad);

  NativeSensorInfo info;
  for (std::int16_t t : {std::numeric_limits<std::int16_t>::min(), std::numeric_limits<std::int16_t>::max(),
                         std::int16_t{0}, std::int16_t{-1}}) {
    info.temperature = t;
    info.counter = 15;
    info.state = Level::kNotAvailable;
    info.sequence = 0xFFFFFF;
    check_roundtrip(info);
  }
  info.counter = 16;
  check_rejected(info);
}

TEST_CASE("protocol.native: 24-bit unwrap and deltas match 64-bit arithmetic", "[protocol][native][property]") {
  const std::uint64_t seed = test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  std::int64_t truth = static_cast<std::int64_t>(g() % 1000000) - 500000;
  std::int64_t unwrapped = truth;
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t step = static_cast<std::int64_t>(g() % ((1u << 24) - 1)) - ((1 << 23) - 1);  // |step| < 2^23
    truth += step;
    const auto raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(truth) & 0xFFFFFFu);
    unwrapped = unwrap_angle24(unwrapped, raw);
    CAPTURE(i, step);
    REQUIRE(unwrapped == truth);
  }
}

TEST_CASE("protocol.health: round trip at the limits", "[protocol][health]") {
  HealthFlags m;
  for (std::uint8_t axis = 0; axis < 3; ++axis) {
    for (unsigned l = 0; l < 4; ++l) {
      m.axis = axis;
      for (std::size_t i = 0; i < kHealthCheckCount; ++i) m.check[i] = static_cast<Level>((l + i) % 4);
      m.overall = static_cast<Level>(l);
      m.sample_index = l == 0 ? 0 : 0xFFFFFFu;
      m.counter = static_cast<std::uint8_t>(l == 0 ? 0 : 15);
      m.source_address = static_cast<std::uint8_t>(l == 0 ? 0 : 0xFF);
      m.priority = static_cast<std::uint8_t>(l == 0 ? 0 : 7);
      CAPTURE(axis, l);
      check_roundtrip(m);
    }
  }
  HealthFlags bad;
  bad.axis = 3;
  check_rejected(bad);
  bad = HealthFlags{};
  bad.counter = 16;
  check_rejected(bad);
  bad = HealthFlags{};
  bad[HealthCheck::kBusErrors] = static_cast<Level>(4);
  check_rejected(bad);
}

TEST_CASE("protocol.health: integrity in bits 22-23; a sender without the check (11b) reads as not available", "[protocol][health]") {
  HealthFlags m;
  m[HealthCheck::kIntegrity] = Level::kFault;
  CanFrame f;
  REQUIRE(encode(m, f) == EncodeStatus::kOk);
  CHECK(((f.data[2] >> 6) & 0x3U) == 2U);  // bits 22-23 (byte 2, bits 6-7)
  CHECK((f.data[2] & 0x3FU) == 0U);         // the other checks and overall untouched
  // A frame of a sender without the check: bits 22-23 are 11b (reserved, sent 1), the CRC over them valid.
  HealthFlags without_check;
  REQUIRE(encode(without_check, f) == EncodeStatus::kOk);
  f.data[2] = static_cast<std::uint8_t>(f.data[2] | 0xC0U);
  f.data[7] = ref_e2e(0xFF20u, f.data);
  HealthFlags out;
  REQUIRE(decode(f, out) == DecodeStatus::kOk);
  CHECK(out[HealthCheck::kIntegrity] == Level::kNotAvailable);
  for (std::size_t i = 0; i + 1U < kHealthCheckCount; ++i) CHECK(out.check[i] == Level::kNominal);
  CHECK(out.overall == Level::kNominal);
}

TEST_CASE("protocol.telemetry: SF, model and heartbeat round trip at the limits", "[protocol][telemetry]") {
  SfTelemetry sf;
  const float values[] = {0.0f, FLT_MAX, FLT_MIN, std::numeric_limits<float>::denorm_min(), 1.25e-20f};
  for (std::uint8_t order = 1; order <= 4; ++order) {
    for (float v : values) {
      sf.order = order;
      sf.value_rad2 = v;
      sf.axis = static_cast<std::uint8_t>(order % 3);
      sf.tau_index = order == 4 ? 255 : 0;
      sf.window = order % 2 ? SfWindow::kLive : SfWindow::kCumulative;
      sf.state = static_cast<Level>(order - 1);
      sf.counter = order == 4 ? 15 : 0;
      CAPTURE(order, v);
      check_roundtrip(sf);
    }
  }
  for (float bad_value : {-1.0f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    SfTelemetry bad;
    bad.value_rad2 = bad_value;
    check_rejected(bad);
  }
  for (std::uint8_t bad_order : {std::uint8_t{0}, std::uint8_t{5}, std::uint8_t{7}}) {
    SfTelemetry bad;
    bad.order = bad_order;
    check_rejected(bad);
  }

  namespace model = driftwatch::model;
  for (std::size_t c = 0; c < model::kComponentCount; ++c) {
    for (std::size_t p = 0; p < model::kComponents[c].param_count; ++p) {
      for (float v : {-FLT_MAX, FLT_MAX, 0.0f, -2.5e-7f}) {
        ModelParam mp;
        mp.axis = 2;
        mp.component = static_cast<std::uint8_t>(c);
        mp.param_index = static_cast<std::uint8_t>(p);
        mp.value = v;
        mp.state = Level::kNotAvailable;
        mp.counter = 15;
        CAPTURE(c, p, v);
        check_roundtrip(mp);
      }
    }
    ModelParam bad;
    bad.component = static_cast<std::uint8_t>(c);
    bad.param_index = static_cast<std::uint8_t>(model::kComponents[c].param_count);  // one past
    check_rejected(bad);
  }
  ModelParam bad;
  bad.component = static_cast<std::uint8_t>(model::kComponentCount);
  check_rejected(bad);
  bad = ModelParam{};
  bad.value = std::numeric_limits<float>::quiet_NaN();
  check_rejected(bad);

  Heartbeat hb;
  for (std::uint8_t mode = 0; mode <= kMonitorModeMax; ++mode) {
    hb.mode = static_cast<MonitorMode>(mode);
    hb.uptime_s = mode % 2 ? 0xFFFFFFFFu : 0;
    hb.overall = static_cast<Level>(mode % 4);
    hb.version = mode == 4 ? 255 : kProtocolVersion;
    hb.counter = mode == 4 ? 15 : 0;
    check_roundtrip(hb);
  }
  Heartbeat bad_hb;
  bad_hb.mode = static_cast<MonitorMode>(5);
  check_rejected(bad_hb);
}

TEST_CASE("protocol.codecs: random messages round trip against the reference layout", "[protocol][property]") {
  const std::uint64_t seed = test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  for (int i = 0; i < 500; ++i) {
    CAPTURE(i);
    check_roundtrip(random_ari(g));
    check_roundtrip(random_native(g));
    check_roundtrip(random_info(g));
    check_roundtrip(random_health(g));
    check_roundtrip(random_sf(g));
    check_roundtrip(random_mp(g));
    check_roundtrip(random_hb(g));
  }
}

namespace {
// Every single-bit error in the payload, a wrong DLC, an 11-bit frame, a foreign PGN: rejected with the reason.
template <class M>
void check_malformed(const M& m, bool has_crc) {
  CanFrame f;
  REQUIRE(encode(m, f) == EncodeStatus::kOk);
  M out;
  if (has_crc) {
    for (unsigned bit = 0; bit < 64; ++bit) {
      CanFrame g = f;
      g.data[bit / 8] = static_cast<std::uint8_t>(g.data[bit / 8] ^ (1u << (bit % 8)));
      CAPTURE(bit);
      CHECK(decode(g, out) == DecodeStatus::kBadCrc);
    }
  }
  for (std::uint8_t dlc = 0; dlc <= 15; ++dlc) {
    if (dlc == 8) continue;
    CanFrame g = f;
    g.dlc = dlc;
    CAPTURE(dlc);
    CHECK(decode(g, out) == DecodeStatus::kWrongDlc);
  }
  CanFrame sff = f;
  sff.extended = false;
  sff.id &= kSffMask;
  CHECK(decode(sff, out) == DecodeStatus::kUnknownId);
  CanFrame other = f;
  other.id = (f.id & ~0x3FFFF00u) | (0xFF13u << 8);  // the unused PGN between native rate and angle
  CHECK(decode(other, out) == DecodeStatus::kUnknownId);
  other.id = (f.id & ~0x3FFFF00u) | (0xFEF1u << 8);  // a standard J1939 PGN (CCVS)
  CHECK(decode(other, out) == DecodeStatus::kUnknownId);
  CHECK(identify(other) == MessageKind::kUnknown);
  CanFrame big = f;
  big.id = 0x20000000u | f.id;  // beyond 29 bits
  CHECK(decode(big, out) == DecodeStatus::kUnknownId);
  // Any priority and source address decode: J1939 receivers ignore the priority, the SA is reported.
  CanFrame moved = f;
  moved.id = (f.id & 0x03FFFF00u) | (7u << 26) | 0x42u;
  REQUIRE(decode(moved, out) == DecodeStatus::kOk);
  CHECK(out.priority == 7);
  CHECK(out.source_address == 0x42);
}
}  // namespace

TEST_CASE("protocol.codecs: malformed frames are rejected with a reason", "[protocol][malformed][property]") {
  const std::uint64_t seed = test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  for (int i = 0; i < 20; ++i) {
    CAPTURE(i);
    check_malformed(random_ari(g), false);
    check_malformed(random_native(g), true);
    check_malformed(random_info(g), true);
    check_malformed(random_health(g), true);
    check_malformed(random_sf(g), true);
    check_malformed(random_mp(g), true);
    check_malformed(random_hb(g), true);
  }
}

TEST_CASE("protocol.codecs: a frame with a corrupted PGN fails its CRC (data ID in the CRC)", "[protocol][malformed]") {
  HealthFlags h;
  h.axis = 0;
  CanFrame f;
  REQUIRE(encode(h, f) == EncodeStatus::kOk);
  f.id = (f.id & ~0x3FFFF00u) | ((kPgnHealth + 1) << 8);  // now claims to be axis Y
  HealthFlags out;
  CHECK(decode(f, out) == DecodeStatus::kBadCrc);
  NativeSample n;
  REQUIRE(encode(n, f) == EncodeStatus::kOk);
  f.id = (f.id & ~0x3FFFF00u) | ((kPgnNativeAngle) << 8);  // rate X read as angle X
  NativeSample nout;
  CHECK(decode(f, nout) == DecodeStatus::kBadCrc);
}

TEST_CASE("protocol.codecs: undefined field values inside a well-sealed frame are out of range", "[protocol][malformed]") {
  CanFrame f;
  SfTelemetry sf;
  REQUIRE(encode(sf, f) == EncodeStatus::kOk);
  SfTelemetry sf_out;
  CanFrame g = f;
  ref_set(g.data, 2, 3, 0);  // order 0
  reseal(g);
  CHECK(decode(g, sf_out) == DecodeStatus::kOutOfRange);
  g = f;
  ref_set(g.data, 0, 2, 3);  // axis 3
  reseal(g);
  CHECK(decode(g, sf_out) == DecodeStatus::kOutOfRange);
  g = f;
  ref_set(g.data, 16, 32, 0x7FC00000u);  // NaN
  reseal(g);
  CHECK(decode(g, sf_out) == DecodeStatus::kOutOfRange);
  g = f;
  ref_set(g.data, 16, 32, fbits(-1.0f));
  reseal(g);
  CHECK(decode(g, sf_out) == DecodeStatus::kOutOfRange);

  ModelParam mp;
  REQUIRE(encode(mp, f) == EncodeStatus::kOk);
  ModelParam mp_out;
  g = f;
  ref_set(g.data, 8, 8, static_cast<std::uint32_t>(driftwatch::model::kComponentCount));  // one past the table
  reseal(g);
  CHECK(decode(g, mp_out) == DecodeStatus::kOutOfRange);
  g = f;
  ref_set(g.data, 2, 2, 1);  // bias has one parameter
  reseal(g);
  CHECK(decode(g, mp_out) == DecodeStatus::kOutOfRange);

  Heartbeat hb;
  REQUIRE(encode(hb, f) == EncodeStatus::kOk);
  Heartbeat hb_out;
  g = f;
  ref_set(g.data, 32, 4, 5);  // undefined mode
  reseal(g);
  CHECK(decode(g, hb_out) == DecodeStatus::kOutOfRange);

  HealthFlags hf;
  REQUIRE(encode(hf, f) == EncodeStatus::kOk);
  f.id = (f.id & ~0x3FFFF00u) | ((kPgnHealth + 3) << 8);  // no axis 3 health PGN
  reseal(f);
  HealthFlags hf_out;
  CHECK(decode(f, hf_out) == DecodeStatus::kUnknownId);
}

TEST_CASE("protocol.message: identify dispatches every PGN of the table", "[protocol]") {
  std::mt19937_64 g(1);
  CanFrame f;
  REQUIRE(encode(random_ari(g), f) == EncodeStatus::kOk);
  CHECK(identify(f) == MessageKind::kAri);
  for (std::uint8_t axis = 0; axis < 3; ++axis) {
    NativeSample n;
    n.axis = axis;
    REQUIRE(encode(n, f) == EncodeStatus::kOk);
    CHECK(identify(f) == MessageKind::kNativeRate);
    CHECK(axis_of(f) == axis);
    n.kind = NativeKind::kAngle;
    REQUIRE(encode(n, f) == EncodeStatus::kOk);
    CHECK(identify(f) == MessageKind::kNativeAngle);
    CHECK(axis_of(f) == axis);
    HealthFlags h;
    h.axis = axis;
    REQUIRE(encode(h, f) == EncodeStatus::kOk);
    CHECK(identify(f) == MessageKind::kHealth);
    CHECK(axis_of(f) == axis);
  }
  REQUIRE(encode(NativeSensorInfo{}, f) == EncodeStatus::kOk);
  CHECK(identify(f) == MessageKind::kNativeSensorInfo);
  REQUIRE(encode(SfTelemetry{}, f) == EncodeStatus::kOk);
  CHECK(identify(f) == MessageKind::kSfTelemetry);
  REQUIRE(encode(ModelParam{}, f) == EncodeStatus::kOk);
  CHECK(identify(f) == MessageKind::kModelParam);
  REQUIRE(encode(Heartbeat{}, f) == EncodeStatus::kOk);
  CHECK(identify(f) == MessageKind::kHeartbeat);
  CHECK(axis_of(f) == 0xFF);
  f.extended = false;
  CHECK(identify(f) == MessageKind::kUnknown);
}
