// What the daemon publishes besides the health frames (firmware/monitor, report_pacer.hpp), without the OS:
// frames are captured from the send callback with the injected time and decoded with core/protocol.
//  - SF telemetry values against D^N(tau) computed here by the definition (Eq. 4-5) from the very samples fed,
//    for every axis, order, tau and window, with a sequence gap, a bad-CRC frame and garbage frames in the feed;
//  - model-parameter frames against the reference model;
//  - heartbeat period, counter sequence, CRC-8 (recomputed bit-serially here from the J1850 definition), uptime,
//    mode transitions;
//  - pacing: even spread, no burst beyond the bucket (also after a stalled loop), health frames keep their period.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "monitor.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/pgn.hpp"
#include "protocol/telemetry.hpp"
#include "monitor/report_pacer.hpp"

using namespace driftwatch;

namespace {

constexpr double kRateHz = 1000.0;
constexpr double kLsbRadS = 1e-6;
constexpr std::uint32_t kMaxM = 64;          // ladder 1, 2, ..., 64: 7 tau
constexpr std::uint32_t kWindow = 256;       // live window, angle points
constexpr std::int64_t kTickNs = 50'000'000;  // one tick per 50 samples of sample time

firmware::DaemonConfig telemetry_config(unsigned axes) {
  firmware::DaemonConfig c;
  c.axes = axes;
  c.rate_hz = kRateHz;
  c.rate_lsb_rad_s = kLsbRadS;
  c.model_file = "(in memory)";
  c.max_m = kMaxM;
  c.live_window_points = kWindow;
  c.arw_m = 4;
  c.bias_instability_m = 16;
  c.rrw_m = 64;
  c.ramp_m = 64;
  c.bias_m = 1;
  c.monitor.block_samples = 500;
  c.monitor.silent_timeout_ns = 250'000'000;
  c.tick_period_s = 0.05;
  c.telemetry.period_s = 2.0;
  c.telemetry.order_mask = 0x7;  // N = 1, 2, 3
  c.telemetry.live = true;
  c.telemetry.cumulative = true;
  c.telemetry.model_params = true;
  c.telemetry.max_frames_per_s = 100.0;
  return c;
}

model::Params reference_model() {
  model::Params p;
  p.set(model::Component::kBias, 1e-3);
  p.set(model::Component::kArw, 1e-4);
  p.set(model::Component::kGmRate, 2e-4, 0.5);
  return p;
}

// CRC-8 SAE J1850 by its definition, bit-serially: the message bits MSB first shifted through the register
// (poly x^8 + x^4 + x^3 + x^2 + 1, init 0xFF, final XOR 0xFF), over [PGN low byte, PGN bits 8..15, data 0..6].
std::uint8_t crc8_definition(const std::vector<std::uint8_t>& msg) {
  unsigned reg = 0xFF;
  for (std::uint8_t byte : msg) {
    for (int b = 7; b >= 0; --b) {
      const unsigned in = (static_cast<unsigned>(byte) >> b) & 1U;
      const unsigned top = (reg >> 7) & 1U;
      reg = (reg << 1) & 0xFFU;
      if ((top ^ in) != 0U) reg ^= 0x1DU;
    }
  }
  return static_cast<std::uint8_t>(reg ^ 0xFFU);
}

std::uint8_t frame_crc(const protocol::CanFrame& f) {
  const std::uint32_t pgn = (f.id >> 8) & 0x3FFFFU;
  std::vector<std::uint8_t> msg = {static_cast<std::uint8_t>(pgn & 0xFFU), static_cast<std::uint8_t>((pgn >> 8) & 0xFFU)};
  for (int i = 0; i < 7; ++i) msg.push_back(f.data[i]);
  return crc8_definition(msg);
}

struct Sent {
  std::int64_t t_ns;
  std::uint64_t samples;  // sample indices fed per axis when the frame was sent
  protocol::CanFrame frame;
};

struct Rig {
  firmware::DaemonConfig config;
  firmware::Monitor mon;
  std::vector<Sent> sent;
  std::int64_t t_ns = 0;
  std::uint64_t index = 0;  // next sample index (all axes)
  // Per axis, per sample index: the rate counts and whether the daemon received the sample.
  std::vector<std::vector<std::int32_t>> counts;
  std::vector<std::vector<bool>> received;
  std::vector<std::mt19937_64> rng;
  std::vector<std::uint64_t> gap_at;  // per axis: skip 7 samples at this index (0: none)

  explicit Rig(const firmware::DaemonConfig& c, const firmware::ReferenceQuality* q = nullptr) : config(c) {
    const std::string e = mon.init(config, reference_model(), [this](const protocol::CanFrame& f) { sent.push_back({t_ns, index, f}); }, q);
    INFO(e);
    REQUIRE(e.empty());
    counts.resize(c.axes);
    received.resize(c.axes);
    gap_at.assign(c.axes, 0);
    for (unsigned a = 0; a < c.axes; ++a) rng.emplace_back(1000U + a);
  }
  static protocol::CanFrame sample_frame(std::uint8_t axis, std::int32_t value, std::uint64_t seq) {
    protocol::NativeSample s;
    s.axis = axis;
    s.rate_counts = value;
    s.sequence = static_cast<std::uint32_t>(seq & 0xFFFFFFU);
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    return f;
  }
  // n samples on every axis: white noise (different per axis) on a bias and a slow sinusoid, so D^N differs
  // between orders and tau; a tick every 50 samples.
  void run(std::uint64_t n) {
    for (std::uint64_t k = 0; k < n; ++k) {
      t_ns += 1'000'000;
      for (unsigned a = 0; a < config.axes; ++a) {
        std::normal_distribution<double> noise(0.0, 3000.0 * (1.0 + a));
        const double slow = 2000.0 * std::sin(2.0 * M_PI * 0.7 * static_cast<double>(index) / kRateHz);
        const auto v = static_cast<std::int32_t>(std::lround(500.0 + slow + noise(rng[a])));
        counts[a].push_back(v);
        const bool in_gap = gap_at[a] != 0U && index >= gap_at[a] && index < gap_at[a] + 7U;
        received[a].push_back(!in_gap);
        if (!in_gap) mon.on_frame(sample_frame(static_cast<std::uint8_t>(a), v, index), t_ns);
      }
      ++index;
      if (index % 50U == 0U) mon.tick(t_ns);
    }
  }
  // Ticks only (no samples), every 50 ms for `ns`.
  void idle(std::int64_t ns) {
    for (std::int64_t e = 0; e < ns; e += kTickNs) {
      t_ns += kTickNs;
      mon.tick(t_ns);
    }
  }
  std::vector<Sent> of(protocol::MessageKind kind) const {
    std::vector<Sent> out;
    for (const Sent& s : sent)
      if (protocol::identify(s.frame) == kind) out.push_back(s);
    return out;
  }
};

// D^N(tau = m tau0) by the definition, from rate samples y_1..y_n (index k - 1 here) integrated into the angle
// x_0 = 0, x_k = x_{k-1} + y_k (Eq. 3-5). An increment over points s .. s + N m counts only when every sample
// y_{s+1} .. y_{s+Nm} was received (a missing rate sample leaves the angle unknown across it), and, for the
// live window, only when its last point is >= from_point. Result in rad^2, count of increments used.
struct Naive {
  double sf_rad2 = 0.0;
  std::uint64_t count = 0;
};

// Indices are std::size_t: they index the recorded samples (32 bits on armhf); the caller checks that the
// frame's 64-bit sample count fits the record before converting it.
Naive naive_sf(const std::vector<std::int32_t>& y, const std::vector<bool>& ok, std::size_t n, unsigned order, std::size_t m,
               std::size_t from_point) {
  REQUIRE(n <= y.size());
  REQUIRE(n <= ok.size());
  std::vector<std::int64_t> x(n + 1, 0);
  std::vector<std::size_t> last_missing(n + 1, 0);  // the latest missing sample index (1-based) at or before k
  for (std::size_t k = 1; k <= n; ++k) {
    x[k] = x[k - 1] + (ok[k - 1] ? y[k - 1] : 0);
    last_missing[k] = ok[k - 1] ? last_missing[k - 1] : k;
  }
  static const int kBinom[5][5] = {{1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}, {1, 4, 6, 4, 1}};
  Naive r;
  double sum = 0.0;
  const std::size_t span = order * m;
  for (std::size_t s = 0; s + span <= n; ++s) {
    const std::size_t e = s + span;
    if (e < from_point) continue;
    if (last_missing[e] > s) continue;  // a missing sample among y_{s+1} .. y_e
    std::int64_t d = 0;
    for (unsigned j = 0; j <= order; ++j) {
      const std::int64_t term = kBinom[order][j] * x[s + j * m];
      d += ((order - j) % 2U == 0U) ? term : -term;  // Eq. 4: (-1)^(N-j) C(N, j) x(t + j tau)
    }
    sum += static_cast<double>(d) * static_cast<double>(d);
    ++r.count;
  }
  if (r.count == 0U) return r;
  const double angle_lsb = kLsbRadS / kRateHz;  // rad per angle count: rate LSB x tau0
  r.sf_rad2 = sum / static_cast<double>(r.count) * angle_lsb * angle_lsb;
  return r;
}

// First point of the increments the live window holds after T angle points: the estimator keeps the
// increments completed in the last W..2W points, i.e. since the older of two snapshots taken every W points
// (core/sf/estimator.hpp); floor(T / W) snapshots so far, the older at (floor(T / W) - 1) W.
std::size_t live_from(std::size_t points) {
  const std::size_t r = points / kWindow;
  return r >= 1U ? (r - 1U) * kWindow : 0U;
}

unsigned count_orders(std::uint8_t mask) {
  unsigned n = 0;
  for (unsigned b = 0; b < 4; ++b) n += (static_cast<unsigned>(mask) >> b) & 1U;
  return n;
}

std::size_t expected_report_frames(const firmware::DaemonConfig& c, std::size_t model_params_per_axis) {
  const std::size_t taus = static_cast<std::size_t>(std::log2(c.max_m)) + 1U;
  const std::size_t windows = (c.telemetry.live ? 1U : 0U) + (c.telemetry.cumulative ? 1U : 0U);
  return c.axes * (model_params_per_axis + windows * count_orders(c.telemetry.order_mask) * taus);
}

}  // namespace

TEST_CASE("CRC helper of this test: the J1850 check value", "[telemetry]") {
  const std::vector<std::uint8_t> check = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(crc8_definition(check) == 0x4B);
}

TEST_CASE("SF telemetry carries D^N(tau) as computed by the definition from the same samples, every axis/order/tau/window",
          "[telemetry]") {
  Rig r(telemetry_config(3));
  r.gap_at[1] = 3000;  // axis y: 7 samples never arrive
  r.run(2500);
  // Malformed input on the way: a bad-CRC sample frame (rejected, counted lost) and garbage frames.
  protocol::CanFrame bad = Rig::sample_frame(2, 12345, r.index);
  bad.data[1] ^= 0x40U;
  r.mon.on_frame(bad, r.t_ns);
  std::mt19937_64 g(77);
  for (int i = 0; i < 200; ++i) {
    protocol::CanFrame f;
    f.extended = (g() & 1U) != 0U;
    f.id = static_cast<std::uint32_t>(g()) & (f.extended ? protocol::kEffMask : protocol::kSffMask);
    f.dlc = static_cast<std::uint8_t>(g() % 9U);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(g());
    r.mon.on_frame(f, r.t_ns);
  }
  r.run(4600);  // reports start at 2 s, 4 s, 6 s of ticks
  CHECK(r.mon.counters().rejected >= 1U);
  CHECK(r.mon.counters().missing == 7U);

  const firmware::DaemonConfig& c = r.config;
  const std::size_t F = expected_report_frames(c, 4);  // bias a1, arw N, gm_rate sigma + beta
  REQUIRE(r.mon.report_frames() == F);
  // The report's frames in send order: model then SF; consecutive reports follow each other.
  std::vector<Sent> report_frames;
  for (const Sent& s : r.sent) {
    const auto k = protocol::identify(s.frame);
    if (k == protocol::MessageKind::kSfTelemetry || k == protocol::MessageKind::kModelParam) report_frames.push_back(s);
  }
  REQUIRE(report_frames.size() >= 2U * F);  // two complete reports at least (2 s and 4 s)
  unsigned checked = 0, degraded = 0, unavailable = 0;
  for (std::size_t rep = 0; (rep + 1U) * F <= report_frames.size(); ++rep) {
    // The snapshot is taken in the tick that sends the report's first frame: the samples fed until then.
    const std::uint64_t samples = report_frames[rep * F].samples;
    CAPTURE(rep, samples);
    // Every axis recorded every sample index; a count beyond the record would be the daemon's error.
    REQUIRE(samples <= r.counts[0].size());
    const auto n = static_cast<std::size_t>(samples);
    std::set<std::tuple<unsigned, unsigned, unsigned, unsigned>> seen;
    for (std::size_t i = rep * F; i < (rep + 1U) * F; ++i) {
      const protocol::CanFrame& f = report_frames[i].frame;
      if (protocol::identify(f) != protocol::MessageKind::kSfTelemetry) continue;
      protocol::SfTelemetry t;
      REQUIRE(protocol::decode(f, t) == protocol::DecodeStatus::kOk);
      CHECK(f.data[7] == frame_crc(f));
      REQUIRE(t.axis < c.axes);
      REQUIRE(t.tau_index < 7U);
      CHECK(t.source_address == c.monitor_address);
      seen.insert({t.axis, t.order, t.tau_index, static_cast<unsigned>(t.window)});
      const std::uint32_t m = 1U << t.tau_index;
      const bool live = t.window == protocol::SfWindow::kLive;
      const Naive ref = naive_sf(r.counts[t.axis], r.received[t.axis], n, t.order, m, live ? live_from(n + 1U) : 0U);
      CAPTURE(static_cast<unsigned>(t.axis), static_cast<unsigned>(t.order), m, live, ref.count, ref.sf_rad2, t.value_rad2);
      if (ref.count == 0U) {
        CHECK(t.state == protocol::Level::kNotAvailable);
        CHECK(t.value_rad2 == 0.0f);
        ++unavailable;
        continue;
      }
      // binary32 rounding (2^-24 relative) dominates; the double sums here add < 1e-12.
      CHECK(std::fabs(static_cast<double>(t.value_rad2) - ref.sf_rad2) <= 2e-7 * ref.sf_rad2);
      const bool few = static_cast<double>(ref.count) / (static_cast<double>(t.order) * m) < firmware::kMinIndependentTerms;
      CHECK(t.state == (few ? protocol::Level::kDegraded : protocol::Level::kNominal));
      if (few) ++degraded;
      ++checked;
    }
    // Every configured (axis, order, tau, window) exactly once per report.
    CHECK(seen.size() == c.axes * 3U * 7U * 2U);
  }
  INFO("checked " << checked << " values, " << degraded << " degraded, " << unavailable << " n/a");
  CHECK(checked >= 2U * 3U * 3U * 7U * 2U);
  CHECK(degraded > 0U);  // the live window at the longest tau has few terms: the state says so
}

TEST_CASE("SF frames before any sample say 'not available'; the live window equals the cumulative one before it fills",
          "[telemetry]") {
  firmware::DaemonConfig c = telemetry_config(1);
  c.telemetry.model_params = false;
  Rig r(c);
  r.idle(2'050'000'000);  // the first report starts at 2.05 s (first tick + period): no sample yet
  r.run(200);             // fewer than W points, fed while the first report is sent
  r.idle(4'000'000'000);  // the second report (snapshot at 4.05 s) is sent by 6.05 s
  const auto sf = r.of(protocol::MessageKind::kSfTelemetry);
  const std::size_t F = r.mon.report_frames();
  REQUIRE(sf.size() >= 2U * F);
  for (std::size_t i = 0; i < F; ++i) {
    protocol::SfTelemetry t;
    REQUIRE(protocol::decode(sf[i].frame, t) == protocol::DecodeStatus::kOk);
    CHECK(t.state == protocol::Level::kNotAvailable);
  }
  std::map<std::tuple<unsigned, unsigned>, float> live, cum;
  for (std::size_t i = F; i < 2U * F; ++i) {
    protocol::SfTelemetry t;
    REQUIRE(protocol::decode(sf[i].frame, t) == protocol::DecodeStatus::kOk);
    (t.window == protocol::SfWindow::kLive ? live : cum)[{t.order, t.tau_index}] = t.value_rad2;
  }
  REQUIRE(live.size() == 3U * 7U);
  CHECK(live == cum);
}

TEST_CASE("model-parameter frames carry the reference model for every axis, poorly constrained ones marked", "[telemetry]") {
  firmware::ReferenceQuality q;
  q.poorly_constrained[static_cast<std::size_t>(model::Component::kGmRate)][1] = true;  // beta
  Rig r(telemetry_config(2), &q);
  r.run(4200);  // reports at 2.05 and 4.05 s, model frames first
  const auto mp = r.of(protocol::MessageKind::kModelParam);
  REQUIRE(mp.size() >= 2U * 4U);
  const model::Params ref = reference_model();
  std::set<std::tuple<unsigned, unsigned, unsigned>> seen;
  std::uint8_t prev = 0;
  for (std::size_t i = 0; i < mp.size(); ++i) {
    protocol::ModelParam p;
    REQUIRE(protocol::decode(mp[i].frame, p) == protocol::DecodeStatus::kOk);
    CHECK(mp[i].frame.data[7] == frame_crc(mp[i].frame));
    if (i > 0) CHECK(p.counter == ((prev + 1U) & 0x0FU));
    prev = p.counter;
    REQUIRE(p.component < model::kComponentCount);
    REQUIRE(ref.present[p.component]);
    CHECK(p.value == static_cast<float>(ref.value[p.component][p.param_index]));
    const bool weak = p.component == static_cast<std::uint8_t>(model::Component::kGmRate) && p.param_index == 1U;
    CHECK(p.state == (weak ? protocol::Level::kDegraded : protocol::Level::kNominal));
    seen.insert({p.axis, p.component, p.param_index});
  }
  CHECK(seen.size() == 2U * 4U);  // 2 axes x (a1, N, sigma, beta)
}

TEST_CASE("heartbeat: 1 Hz, counter +1 mod 16 through the wrap, CRC-8 J1850, uptime in s, mode follows the input",
          "[telemetry]") {
  Rig r(telemetry_config(1));
  r.t_ns = 123'456'000'000;  // the monotonic clock does not start at 0: uptime counts from the first tick
  r.idle(3'000'000'000);   // no sensor yet
  r.run(20000);            // 20 s of samples
  r.idle(2'000'000'000);   // the sensor stops: silent
  const auto hb = r.of(protocol::MessageKind::kHeartbeat);
  // 25 s of ticks from t = 50 ms: heartbeats at 0, 1, ..., 24 s after the first tick.
  REQUIRE(hb.size() == 25U);
  std::vector<protocol::MonitorMode> modes;
  for (std::size_t i = 0; i < hb.size(); ++i) {
    protocol::Heartbeat h;
    REQUIRE(protocol::decode(hb[i].frame, h) == protocol::DecodeStatus::kOk);
    CHECK(hb[i].frame.data[7] == frame_crc(hb[i].frame));
    CHECK(h.counter == (i & 0x0FU));
    CHECK(h.uptime_s == i);
    CHECK(h.version == protocol::kProtocolVersion);
    if (i > 0) {
      // Ticks every 50 ms on a 1 s schedule from the first tick: exactly 1 s apart in injected time.
      CHECK(hb[i].t_ns - hb[i - 1].t_ns == 1'000'000'000);
    }
    if (modes.empty() || modes.back() != h.mode) modes.push_back(h.mode);
  }
  // starting (no sample) -> [fault: the silence flag raised at start clears after clear_after ticks] ->
  // warming up (< W points) -> monitoring -> fault (silent)
  REQUIRE(modes.size() >= 3U);
  CHECK(modes.front() == protocol::MonitorMode::kStarting);
  CHECK(std::find(modes.begin(), modes.end(), protocol::MonitorMode::kMonitoring) != modes.end());
  CHECK(modes.back() == protocol::MonitorMode::kFault);
  protocol::Heartbeat last;
  REQUIRE(protocol::decode(hb.back().frame, last) == protocol::DecodeStatus::kOk);
  CHECK(last.overall == protocol::Level::kFault);
}

TEST_CASE("warming up until the live window holds W points", "[telemetry]") {
  firmware::DaemonConfig c = telemetry_config(1);
  c.live_window_points = 4096;
  c.monitor.hysteresis[static_cast<std::size_t>(health::Flag::kSilent)] = health::HysteresisConfig{1, 1};
  Rig r(c);
  r.run(3000);
  CHECK(r.mon.mode() == protocol::MonitorMode::kWarmingUp);
  r.run(1200);
  CHECK(r.mon.mode() == protocol::MonitorMode::kMonitoring);
}

TEST_CASE("a report is spread over its period: no burst, every window of time holds its share, health keeps its period",
          "[telemetry]") {
  Rig r(telemetry_config(3));
  r.run(8300);  // reports at 2.05, 4.05, 6.05 (sent by 8.05) and 8.05 s
  const std::size_t F = r.mon.report_frames();
  const double period_s = r.config.telemetry.period_s;
  std::vector<std::int64_t> t;
  for (const Sent& s : r.sent) {
    const auto k = protocol::identify(s.frame);
    if (k == protocol::MessageKind::kSfTelemetry || k == protocol::MessageKind::kModelParam) t.push_back(s.t_ns);
  }
  REQUIRE(t.size() >= 3U * F);
  // Per tick: at most the bucket depth max(1, cap x tick) = 5 frames; with F / period = 66 frames/s and 50 ms
  // ticks the even spread gives ceil(66 x 0.05) = 4 at most.
  std::map<std::int64_t, unsigned> per_tick;
  for (std::int64_t x : t) ++per_tick[x];
  unsigned most = 0;
  for (const auto& kv : per_tick) most = std::max(most, kv.second);
  CHECK(most <= static_cast<unsigned>(std::ceil(static_cast<double>(F) / period_s * 0.05)));
  // Any 1 s window: at most F / period + 1 (one tick's rounding) + 1.
  const double per_s = static_cast<double>(F) / period_s;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::size_t j = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), t[i] + 999'999'999) - t.begin());
    INFO("window from " << t[i] << " ns holds " << j - i);
    REQUIRE(static_cast<double>(j - i) <= per_s + 2.0);
  }
  // Each report ends within its period (its last frames may share the tick that starts the next report), and
  // reports start on their schedule: first tick + period, then every period.
  const auto period_ns = static_cast<std::int64_t>(period_s * 1e9);
  for (std::size_t k = 0; k + F <= t.size(); k += F) {
    CHECK(t[k + F - 1] - t[k] <= period_ns);
    CHECK(t[k] == 50'000'000 + period_ns * static_cast<std::int64_t>(1U + k / F));
    // Frame i of the report: never before start + i period / F, and sent by the first tick after it.
    for (std::size_t i = 0; i < F; ++i) {
      const double due = static_cast<double>(t[k]) + static_cast<double>(i) * static_cast<double>(period_ns) / static_cast<double>(F);
      CAPTURE(k / F, i, t[k + i], due);
      CHECK(static_cast<double>(t[k + i]) >= due);
      CHECK(static_cast<double>(t[k + i]) < due + static_cast<double>(kTickNs));
    }
  }
  CHECK(r.mon.counters().late_reports == 0U);
  // Health frames of every axis: still one per publish period (100 ms) at least, reports or not.
  for (unsigned a = 0; a < 3; ++a) {
    std::int64_t last = -1, worst = 0;
    for (const Sent& s : r.sent) {
      if (protocol::identify(s.frame) != protocol::MessageKind::kHealth || protocol::axis_of(s.frame) != a) continue;
      if (last >= 0) worst = std::max(worst, s.t_ns - last);
      last = s.t_ns;
    }
    CHECK(worst <= 100'000'000);
  }
  // The SF counter stream is continuous across reports (+1 mod 16 per frame).
  const auto sf = r.of(protocol::MessageKind::kSfTelemetry);
  for (std::size_t i = 1; i < sf.size(); ++i) {
    protocol::SfTelemetry a, b;
    REQUIRE(protocol::decode(sf[i - 1].frame, a) == protocol::DecodeStatus::kOk);
    REQUIRE(protocol::decode(sf[i].frame, b) == protocol::DecodeStatus::kOk);
    CHECK(b.counter == ((a.counter + 1U) & 0x0FU));
  }
}

TEST_CASE("after a stalled loop the report catches up at the cap, never in one burst", "[telemetry]") {
  firmware::DaemonConfig c = telemetry_config(3);
  Rig r(c);
  r.run(2100);  // the first report has started
  r.t_ns += 5'000'000'000;  // no tick for 5 s
  r.idle(6'000'000'000);
  const double cap = c.telemetry.max_frames_per_s;
  const double depth = std::max(1.0, cap * c.tick_period_s);
  std::vector<std::int64_t> t;
  for (const Sent& s : r.sent) {
    const auto k = protocol::identify(s.frame);
    if (k == protocol::MessageKind::kSfTelemetry || k == protocol::MessageKind::kModelParam) t.push_back(s.t_ns);
  }
  REQUIRE(t.size() >= r.mon.report_frames());
  // Token bucket: over any interval of length L at most depth + cap x L frames.
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t j = i; j < t.size(); ++j) {
      const double len_s = static_cast<double>(t[j] - t[i]) * 1e-9;
      if (static_cast<double>(j - i + 1U) > depth + cap * len_s + 1e-9) {
        FAIL("frames " << i << ".." << j << " in " << len_s << " s exceed the bucket");
      }
    }
  }
  CHECK(r.mon.counters().late_reports >= 1U);  // the report due at 4 s started late
}

TEST_CASE("ReportPacer: the even spread and the bucket bound hold for jittered ticks", "[telemetry]") {
  const std::uint64_t seed = 20240611;
  CAPTURE(seed);
  std::mt19937_64 g(seed);
  for (int trial = 0; trial < 50; ++trial) {
    const auto frames = static_cast<std::size_t>(1U + g() % 300U);  // 1..300: fits a 32-bit size_t
    const std::int64_t period = 1'000'000'000LL * static_cast<std::int64_t>(1U + g() % 10U);
    const double rate = static_cast<double>(frames) / (static_cast<double>(period) * 1e-9) * (1.0 + static_cast<double>(g() % 100U) / 50.0);
    const double depth = std::max(1.0, rate * 0.05);
    monitor::ReportPacer p;
    p.configure(period, rate, depth);
    p.start(0, frames);
    std::vector<std::int64_t> when;
    std::int64_t now = 0;
    while (!p.done() && now < 4 * period) {
      const std::size_t before = p.sent();
      const std::size_t n = p.take(now);
      // Never ahead of the even spread: frame i (0-based) not before i * period / frames.
      REQUIRE(static_cast<double>(p.sent()) <= std::floor(static_cast<double>(now) * static_cast<double>(frames) / static_cast<double>(period)) + 1.0);
      REQUIRE(p.sent() == before + n);
      for (std::size_t k = 0; k < n; ++k) when.push_back(now);
      now += 1'000'000LL * static_cast<std::int64_t>(1U + g() % 200U);  // ticks 1..200 ms apart
    }
    CAPTURE(trial, frames, period, rate);
    REQUIRE(p.done());
    for (std::size_t i = 0; i < when.size(); ++i)
      for (std::size_t j = i; j < when.size(); ++j)
        REQUIRE(static_cast<double>(j - i + 1U) <= depth + rate * static_cast<double>(when[j] - when[i]) * 1e-9 + 1e-9);
  }
}

TEST_CASE("a report that needs more than max_frames_per_s is refused at init, naming the key", "[telemetry]") {
  firmware::DaemonConfig c = telemetry_config(3);
  c.telemetry.max_frames_per_s = 50.0;  // the report needs 138 frames / 2 s = 69 frames/s
  firmware::Monitor mon;
  const std::string e = mon.init(c, reference_model(), [](const protocol::CanFrame&) {});
  CHECK(e.find("[telemetry] max_frames_per_s") != std::string::npos);
  CHECK(e.find("138 frames") != std::string::npos);
}

TEST_CASE("telemetry off: heartbeat only, and the estimator keeps orders 1..2", "[telemetry]") {
  firmware::DaemonConfig c = telemetry_config(1);
  c.telemetry.period_s = 0.0;
  Rig r(c);
  r.run(5000);
  CHECK(r.mon.report_frames() == 0U);
  CHECK(r.of(protocol::MessageKind::kSfTelemetry).empty());
  CHECK(r.of(protocol::MessageKind::kModelParam).empty());
  CHECK(r.of(protocol::MessageKind::kHeartbeat).size() == 5U);
  // A state of the N = 1..3 estimator (telemetry on) does not fit this one.
  Rig on(telemetry_config(1));
  on.run(100);
  CHECK_FALSE(r.mon.import_state(on.mon.export_state()).empty());
}
