// docs/driftwatch.dbc decodes what the C++ codecs encode: frames of every message type (limits and random, with
// non-default priorities and source addresses) are written with the physical value of every signal, computed
// here from the struct fields and the documented scaling, then tests/protocol/dbc_check.py decodes them with
// Debian's python3-canmatrix (/usr/bin/python3) and compares every signal.
#include <cfloat>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "model/components.hpp"
#include "protocol/ari.hpp"
#include "protocol/health.hpp"
#include "protocol/native.hpp"
#include "protocol/telemetry.hpp"
#include "reference.hpp"

using namespace driftwatch::protocol;
using namespace driftwatch::test;

namespace {

using Signals = std::vector<std::pair<std::string, double>>;

const char* const kAxis = "XYZ";
double lvd(Level l) { return static_cast<double>(static_cast<unsigned>(l)); }

Signals signals_of(const AngularRateInfo& m) {
  Signals s;
  const char* names[3] = {"PitchRate", "RollRate", "YawRate"};
  const char* foms[3] = {"PitchRateFoM", "RollRateFoM", "YawRateFoM"};
  for (unsigned a = 0; a < 3; ++a) {
    const double raw = m.rate_state[a] == AriRateState::kValid ? m.rate_counts[a] + 32000.0
                       : m.rate_state[a] == AriRateState::kError ? 0xFEFF : 0xFFFF;
    s.emplace_back(names[a], raw / 128.0 - 250.0);
    s.emplace_back(foms[a], lvd(m.figure_of_merit[a]));
  }
  s.emplace_back("AngularRateLatency", m.latency_raw * 0.0005);
  return s;
}

Signals signals_of(const NativeSample& m, std::uint8_t crc) {
  const std::string ax(1, kAxis[m.axis]);
  Signals s;
  const std::string p = m.kind == NativeKind::kRate ? "Rate" : "Angle";
  if (m.kind == NativeKind::kRate) {
    s.emplace_back("Rate" + ax, m.rate_counts * 1e-6);
  } else {
    s.emplace_back("Angle" + ax, (m.angle_counts & 0xFFFFFFu) * 1e-7);
  }
  s.emplace_back(p + "Seq" + ax, m.sequence & 0xFFFFFFu);
  s.emplace_back(p + "Saturated" + ax, m.saturated);
  s.emplace_back(p + "Invalid" + ax, m.invalid);
  s.emplace_back(p + "Initialising" + ax, m.initialising);
  s.emplace_back(p + "Crc" + ax, crc);
  return s;
}

Signals signals_of(const NativeSensorInfo& m, std::uint8_t crc) {
  return {{"Temperature", m.temperature / 128.0},
          {"TemperatureSeq", m.sequence & 0xFFFFFFu},
          {"SensorState", lvd(m.state)},
          {"InfoCounter", m.counter},
          {"InfoCrc", crc}};
}

Signals signals_of(const HealthFlags& m, std::uint8_t crc) {
  const char* names[kHealthCheckCount] = {"ARW", "BiasInstability", "RateRandomWalk", "RateRamp", "BiasOutOfRange",
                                          "FramesLost", "SensorSilent", "StuckOutput", "Saturation", "BusErrors", "Integrity"};
  const std::string ax = std::string("_") + kAxis[m.axis];
  Signals s;
  for (std::size_t i = 0; i < kHealthCheckCount; ++i) s.emplace_back(names[i] + ax, lvd(m.check[i]));
  s.emplace_back("Overall" + ax, lvd(m.overall));
  s.emplace_back("HealthSampleIndex" + ax, m.sample_index & 0xFFFFFFu);
  s.emplace_back("HealthCounter" + ax, m.counter);
  s.emplace_back("HealthCrc" + ax, crc);
  return s;
}

Signals signals_of(const SfTelemetry& m, std::uint8_t crc) {
  return {{"SfAxis", m.axis},
          {"SfOrder", m.order},
          {"SfWindow", static_cast<double>(static_cast<unsigned>(m.window))},
          {"SfState", lvd(m.state)},
          {"SfTauIndex", m.tau_index},
          {"SfValue", static_cast<double>(m.value_rad2)},
          {"SfCounter", m.counter},
          {"SfCrc", crc}};
}

Signals signals_of(const ModelParam& m, std::uint8_t crc) {
  return {{"MpAxis", m.axis},
          {"MpParamIndex", m.param_index},
          {"MpState", lvd(m.state)},
          {"MpComponent", m.component},
          {"MpValue", static_cast<double>(m.value)},
          {"MpCounter", m.counter},
          {"MpCrc", crc}};
}

Signals signals_of(const Heartbeat& m, std::uint8_t crc) {
  return {{"Uptime", m.uptime_s},
          {"Mode", static_cast<double>(static_cast<unsigned>(m.mode))},
          {"HbOverall", lvd(m.overall)},
          {"ProtocolVersion", m.version},
          {"HbCounter", m.counter},
          {"HbCrc", crc}};
}

struct Writer {
  std::ostringstream out;
  int frames = 0;

  void line(const CanFrame& f, const std::string& name, const Signals& s) {
    char head[64];
    std::snprintf(head, sizeof head, "%08X ", static_cast<unsigned>(f.id));
    out << head;
    for (int i = 0; i < 8; ++i) {
      char b[4];
      std::snprintf(b, sizeof b, "%02X", f.data[i]);
      out << b;
    }
    out << ' ' << name;
    for (const auto& kv : s) out << ' ' << kv.first << '=' << fmt17(kv.second);
    out << '\n';
    ++frames;
  }

  template <class M>
  CanFrame enc(const M& m) {
    CanFrame f;
    REQUIRE(encode(m, f) == EncodeStatus::kOk);
    return f;
  }
  void add(const AngularRateInfo& m) { line(enc(m), "ARI", signals_of(m)); }
  void add(const NativeSample& m) {
    const CanFrame f = enc(m);
    const std::uint32_t pgn = (m.kind == NativeKind::kRate ? 0xFF10u : 0xFF14u) + m.axis;
    line(f, std::string(m.kind == NativeKind::kRate ? "DW_NativeRate" : "DW_NativeAngle") + kAxis[m.axis],
         signals_of(m, ref_e2e(pgn, f.data)));
  }
  void add(const NativeSensorInfo& m) {
    const CanFrame f = enc(m);
    line(f, "DW_SensorInfo", signals_of(m, ref_e2e(0xFF18, f.data)));
  }
  void add(const HealthFlags& m) {
    const CanFrame f = enc(m);
    line(f, std::string("DW_Health") + kAxis[m.axis], signals_of(m, ref_e2e(0xFF20u + m.axis, f.data)));
  }
  void add(const SfTelemetry& m) {
    const CanFrame f = enc(m);
    line(f, "DW_SfTelemetry", signals_of(m, ref_e2e(0xFF30, f.data)));
  }
  void add(const ModelParam& m) {
    const CanFrame f = enc(m);
    line(f, "DW_ModelParam", signals_of(m, ref_e2e(0xFF31, f.data)));
  }
  void add(const Heartbeat& m) {
    const CanFrame f = enc(m);
    line(f, "DW_Heartbeat", signals_of(m, ref_e2e(0xFF3F, f.data)));
  }
};

Level rl(std::mt19937_64& g) { return static_cast<Level>(g() % 4); }

}  // namespace

TEST_CASE("protocol.dbc: canmatrix decodes every frame type as the C++ codecs encode it", "[protocol][dbc]") {
  const std::uint64_t seed = test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  Writer w;

  // Limits.
  AngularRateInfo ari;
  ari.rate_counts[0] = kAriRateCountsMin;
  ari.rate_counts[1] = kAriRateCountsMax;
  ari.latency_raw = 250;
  w.add(ari);
  ari.rate_state[0] = AriRateState::kError;
  ari.rate_state[2] = AriRateState::kNotAvailable;
  ari.figure_of_merit[1] = Level::kNotAvailable;
  ari.latency_raw = 0xFF;
  w.add(ari);
  for (std::uint8_t axis = 0; axis < 3; ++axis) {
    for (NativeKind kind : {NativeKind::kRate, NativeKind::kAngle}) {
      for (int lim = 0; lim < 2; ++lim) {
        NativeSample n;
        n.kind = kind;
        n.axis = axis;
        n.rate_counts = lim ? kNativeRateMax : kNativeRateMin;
        n.angle_counts = lim ? 0xFFFFFFu : 0u;
        n.sequence = lim ? 0xFFFFFFu : 0u;
        n.saturated = n.invalid = n.initialising = lim != 0;
        w.add(n);
      }
    }
    for (int lim = 0; lim < 2; ++lim) {
      HealthFlags h;
      h.axis = axis;
      for (auto& c : h.check) c = lim ? Level::kNotAvailable : Level::kNominal;
      h.overall = lim ? Level::kFault : Level::kNominal;
      h.sample_index = lim ? 0xFFFFFFu : 0u;
      h.counter = static_cast<std::uint8_t>(lim ? 15 : 0);
      w.add(h);
    }
  }
  for (std::int16_t t : {std::int16_t{-32768}, std::int16_t{32767}}) {
    NativeSensorInfo info;
    info.temperature = t;
    info.sequence = 0xFFFFFF;
    info.counter = 15;
    w.add(info);
  }
  for (float v : {0.0f, FLT_MAX, std::numeric_limits<float>::denorm_min(), 3.0e-12f}) {
    SfTelemetry sf;
    sf.order = 4;
    sf.tau_index = 255;
    sf.value_rad2 = v;
    w.add(sf);
    ModelParam mp;
    mp.component = 10;
    mp.param_index = 1;
    mp.value = -v;
    w.add(mp);
  }
  Heartbeat hb;
  hb.uptime_s = 0xFFFFFFFFu;
  hb.mode = MonitorMode::kFault;
  w.add(hb);

  // Random, with any priority and source address (canmatrix matches J1939 frames by PGN then).
  namespace model = driftwatch::model;
  for (int i = 0; i < 40; ++i) {
    const auto prio = static_cast<std::uint8_t>(g() % 8);
    const auto sa = static_cast<std::uint8_t>(g());
    AngularRateInfo a;
    for (unsigned k = 0; k < 3; ++k) {
      a.rate_counts[k] = static_cast<std::int32_t>(g() % 64256) - 32000;
      a.figure_of_merit[k] = rl(g);
    }
    a.latency_raw = static_cast<std::uint8_t>(g() % 251);
    a.priority = prio;
    a.source_address = sa;
    w.add(a);
    NativeSample n;
    n.kind = (g() & 1) ? NativeKind::kRate : NativeKind::kAngle;
    n.axis = static_cast<std::uint8_t>(g() % 3);
    n.rate_counts = static_cast<std::int32_t>(g() % (1u << 24)) - (1 << 23);
    n.angle_counts = static_cast<std::uint32_t>(g());
    n.sequence = static_cast<std::uint32_t>(g());
    n.saturated = (g() & 1) != 0;
    n.priority = prio;
    n.source_address = sa;
    w.add(n);
    NativeSensorInfo info;
    info.temperature = static_cast<std::int16_t>(static_cast<std::uint16_t>(g()));
    info.sequence = static_cast<std::uint32_t>(g());
    info.state = rl(g);
    info.counter = static_cast<std::uint8_t>(g() % 16);
    info.source_address = sa;
    w.add(info);
    HealthFlags h;
    h.axis = static_cast<std::uint8_t>(g() % 3);
    for (auto& c : h.check) c = rl(g);
    h.overall = rl(g);
    h.sample_index = static_cast<std::uint32_t>(g());
    h.counter = static_cast<std::uint8_t>(g() % 16);
    h.priority = prio;
    h.source_address = sa;
    w.add(h);
    SfTelemetry sf;
    sf.axis = static_cast<std::uint8_t>(g() % 3);
    sf.order = static_cast<std::uint8_t>(1 + g() % 4);
    sf.window = (g() & 1) ? SfWindow::kLive : SfWindow::kCumulative;
    sf.state = rl(g);
    sf.tau_index = static_cast<std::uint8_t>(g());
    sf.value_rad2 = static_cast<float>(std::ldexp(static_cast<double>(g() % 1000000) + 1.0, -static_cast<int>(g() % 120)));
    sf.counter = static_cast<std::uint8_t>(g() % 16);
    sf.source_address = sa;
    w.add(sf);
    ModelParam mp;
    mp.axis = static_cast<std::uint8_t>(g() % 3);
    mp.component = static_cast<std::uint8_t>(g() % model::kComponentCount);
    mp.param_index = static_cast<std::uint8_t>(g() % model::kComponents[mp.component].param_count);
    mp.state = rl(g);
    mp.value = static_cast<float>(std::ldexp(static_cast<double>(g() % 2000000) - 1e6, -static_cast<int>(g() % 60)));
    mp.counter = static_cast<std::uint8_t>(g() % 16);
    mp.source_address = sa;
    w.add(mp);
    Heartbeat b;
    b.uptime_s = static_cast<std::uint32_t>(g());
    b.mode = static_cast<MonitorMode>(g() % 5);
    b.overall = rl(g);
    b.counter = static_cast<std::uint8_t>(g() % 16);
    b.priority = prio;
    b.source_address = sa;
    w.add(b);
  }

  const std::string dir = DRIFTWATCH_BINARY_DIR;
  const std::string frames_path = dir + "/protocol_dbc_frames.txt";
  const std::string log_path = dir + "/protocol_dbc_check.log";
  {
    std::ofstream f(frames_path);
    REQUIRE(f.good());
    f << w.out.str();
  }
  const std::string src = DRIFTWATCH_SOURCE_DIR;
  const std::string cmd = "/usr/bin/python3 " + src + "/tests/protocol/dbc_check.py " + src + "/docs/driftwatch.dbc " +
                          frames_path + " > " + log_path + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream log(log_path);
  std::stringstream text;
  text << log.rdbuf();
  INFO("command: " << cmd);
  INFO("output:\n" << text.str());
  CHECK(w.frames > 300);
  REQUIRE(rc == 0);
  CHECK(text.str().find(" 0 errors") != std::string::npos);
}
