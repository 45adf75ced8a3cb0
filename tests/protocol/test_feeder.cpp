// The feeder against a receiver written here from the protocol: frames decode to the input samples, and under a
// seeded fault spec the receiver observes exactly the faults the feeder logged.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include "feed/feeder.hpp"
#include "protocol/ari.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/sequence.hpp"
#include "reference.hpp"

using namespace driftwatch;
using namespace driftwatch::feed;
using protocol::CanFrame;
using protocol::DecodeStatus;

namespace {

std::vector<Sample> random_samples(std::uint64_t n, std::uint64_t seed, std::int32_t amplitude) {
  std::mt19937_64 g(seed);
  std::vector<Sample> out(static_cast<std::size_t>(n));  // size_t is 32 bits on armhf
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].index = i;
    for (int a = 0; a < 3; ++a) {
      out[i].rate_counts[a] = static_cast<std::int32_t>(g() % (2u * static_cast<std::uint32_t>(amplitude) + 1)) - amplitude;
    }
    out[i].temperature = static_cast<std::int16_t>(25 * 128 + static_cast<int>(i % 100));
  }
  return out;
}

// The sample a frame or fault event names (its index is 64-bit; vector indices are size_t).
const Sample& sample_at(const std::vector<Sample>& s, std::uint64_t index) { return s.at(static_cast<std::size_t>(index)); }

std::vector<TimedFrame> run(Feeder& f, const std::vector<Sample>& samples) {
  std::vector<TimedFrame> out;
  for (const Sample& s : samples) f.push(s, out);
  f.finish(out);
  return out;
}

// What a receiver sees, per axis stream, from the frames alone.
struct Observed {
  std::map<std::pair<int, std::int64_t>, std::int32_t> value;  // (axis, index) -> rate counts, first arrival
  std::multiset<std::pair<int, std::int64_t>> duplicates;
  std::set<std::pair<int, std::int64_t>> late;
  std::uint64_t bad_crc = 0;
  std::uint64_t wrong_dlc = 0;
  std::uint64_t info_frames = 0;
  std::uint64_t other = 0;
};

Observed receive(const std::vector<TimedFrame>& frames) {
  Observed o;
  protocol::SequenceTracker track[3];
  for (const TimedFrame& tf : frames) {
    const CanFrame& f = tf.frame;
    switch (protocol::identify(f)) {
      case protocol::MessageKind::kNativeRate: {
        protocol::NativeSample m;
        const DecodeStatus s = protocol::decode(f, m);
        if (s == DecodeStatus::kBadCrc) {
          ++o.bad_crc;
          continue;
        }
        REQUIRE(s == DecodeStatus::kOk);
        const protocol::SequenceResult r = track[m.axis].push(m.sequence);
        const auto key = std::make_pair(int(m.axis), r.index);
        if (r.event == protocol::SequenceEvent::kDuplicate) {
          o.duplicates.insert(key);
          continue;
        }
        if (r.event == protocol::SequenceEvent::kLate) o.late.insert(key);
        REQUIRE(r.event != protocol::SequenceEvent::kStale);
        o.value[key] = m.rate_counts;
        break;
      }
      case protocol::MessageKind::kAri: {
        protocol::AngularRateInfo m;
        const DecodeStatus s = protocol::decode(f, m);
        if (s == DecodeStatus::kWrongDlc) {
          ++o.wrong_dlc;
          continue;
        }
        REQUIRE(s == DecodeStatus::kOk);
        o.value[{0, static_cast<std::int64_t>(tf.sample_index)}] = m.rate_counts[0];
        break;
      }
      case protocol::MessageKind::kNativeSensorInfo: ++o.info_frames; break;
      default: ++o.other; break;
    }
  }
  return o;
}

}  // namespace

TEST_CASE("feed.feeder: without faults every sample arrives once, in order, with its value", "[feed][feeder]") {
  const std::uint64_t seed = test::test_seed();
  INFO("seed " << seed);
  const auto samples = random_samples(3000, seed, 9000000);  // beyond int24: the feeder saturates
  FeedConfig c;
  Feeder f(c);
  const auto frames = run(f, samples);
  CHECK(frames.size() == 3000u * 3u + 30u);
  CHECK(f.frames_out() == frames.size());
  CHECK(f.log().empty());
  protocol::SequenceTracker track[3];
  std::uint64_t info = 0;
  std::uint8_t info_counter = 0;
  for (const TimedFrame& tf : frames) {
    CHECK(tf.time_ns == tf.sample_index * 1000000u);
    if (protocol::identify(tf.frame) == protocol::MessageKind::kNativeSensorInfo) {
      protocol::NativeSensorInfo m;
      REQUIRE(protocol::decode(tf.frame, m) == DecodeStatus::kOk);
      CHECK(m.sequence == tf.sample_index);
      CHECK(tf.sample_index % 100 == 0);
      CHECK(m.temperature == sample_at(samples, tf.sample_index).temperature);
      CHECK(m.counter == info_counter);
      info_counter = static_cast<std::uint8_t>((info_counter + 1) % 16);
      ++info;
      continue;
    }
    protocol::NativeSample m;
    REQUIRE(protocol::decode(tf.frame, m) == DecodeStatus::kOk);
    CHECK(m.axis == tf.axis);
    CHECK(m.source_address == protocol::kDefaultSensorAddress);
    const auto r = track[m.axis].push(m.sequence);
    CHECK((r.event == protocol::SequenceEvent::kNext || r.event == protocol::SequenceEvent::kFirst));
    CHECK(r.index == static_cast<std::int64_t>(tf.sample_index));
    const std::int32_t in = sample_at(samples, tf.sample_index).rate_counts[m.axis];
    const std::int32_t want = std::clamp(in, -(1 << 23), (1 << 23) - 1);
    CHECK(m.rate_counts == want);
    CHECK(m.saturated == (in != want));
  }
  CHECK(info == 30u);
}

TEST_CASE("feed.feeder: angle frames unwrap to the running sum of the rate counts", "[feed][feeder]") {
  const std::uint64_t seed = test::test_seed();
  INFO("seed " << seed);
  const auto samples = random_samples(5000, seed, 3000000);  // the 24-bit counter wraps many times
  FeedConfig c;
  c.format = FrameFormat::kNativeAngle;
  c.axes = 2;
  c.info_every = 0;
  Feeder f(c);
  const auto frames = run(f, samples);
  REQUIRE(frames.size() == 10000u);
  std::int64_t truth[2] = {};
  std::int64_t unwrapped[2] = {};
  for (const TimedFrame& tf : frames) {
    protocol::NativeSample m;
    REQUIRE(protocol::decode(tf.frame, m) == DecodeStatus::kOk);
    REQUIRE(m.kind == protocol::NativeKind::kAngle);
    REQUIRE(m.axis < 2);
    truth[m.axis] += sample_at(samples, tf.sample_index).rate_counts[m.axis];
    // The first sample starts from angle 0 (|counts| < 2^23), later ones unwrap from the previous angle.
    unwrapped[m.axis] = tf.sample_index == 0 ? protocol::wrap_delta24(m.angle_counts, 0)
                                             : protocol::unwrap_angle24(unwrapped[m.axis], m.angle_counts);
    CAPTURE(tf.sample_index);
    REQUIRE(unwrapped[m.axis] == truth[m.axis]);
  }
}

TEST_CASE("feed.feeder: ARI frames carry the rate in 1/128 deg/s", "[feed][feeder]") {
  const std::uint64_t seed = test::test_seed();
  INFO("seed " << seed);
  const auto samples = random_samples(500, seed, 5000000);  // +-5 rad/s at 1e-6 rad/s: beyond 252 deg/s
  FeedConfig c;
  c.format = FrameFormat::kAri;
  Feeder f(c);
  const auto frames = run(f, samples);
  REQUIRE(frames.size() == 500u);
  for (const TimedFrame& tf : frames) {
    protocol::AngularRateInfo m;
    REQUIRE(protocol::decode(tf.frame, m) == DecodeStatus::kOk);
    for (int a = 0; a < 3; ++a) {
      const double deg_s = sample_at(samples, tf.sample_index).rate_counts[a] * 1e-6 * 57.295779513082321;
      const double want = std::min(32255.0, std::max(-32000.0, std::round(deg_s * 128.0)));
      CAPTURE(tf.sample_index, a, deg_s);
      CHECK(m.rate_counts[a] == static_cast<std::int32_t>(want));
      const double r = std::round(deg_s * 128.0);
      CHECK((m.figure_of_merit[a] == protocol::Level::kDegraded) == (r > 32255.0 || r < -32000.0));
    }
  }
}

TEST_CASE("feed.feeder: the receiver observes exactly the logged faults", "[feed][feeder][faults][property]") {
  const std::uint64_t seed = test::test_seed();
  INFO("seed " << seed);
  const std::uint64_t n = 20000;
  const auto samples = random_samples(n, seed, 1000000);
  FeedConfig c;
  c.faults = parse_fault_spec("drop=0.002,dup=0.002,reorder=0.002,corrupt=0.002,burst=0.0005+7,silence=4.0+0.25,"
                              "silence=9.5+0.01,stuck=12+1.5,seed=" + std::to_string(seed));
  Feeder f(c);
  const auto frames = run(f, samples);
  CHECK(f.frames_out() == frames.size());
  const auto log = f.log();
  const Observed o = receive(frames);

  std::set<std::pair<int, std::int64_t>> want_missing, want_late;
  std::multiset<std::pair<int, std::int64_t>> want_dup;
  std::uint64_t corrupt = 0, silence_samples = 0, stuck_windows = 0, kinds[7] = {};
  for (const FaultEvent& e : log) {
    ++kinds[static_cast<int>(e.kind)];
    const auto idx = static_cast<std::int64_t>(e.sample_index);
    switch (e.kind) {
      case FaultKind::kDrop:
      case FaultKind::kBurst: want_missing.insert({e.axis, idx}); break;
      case FaultKind::kCorrupt:
        ++corrupt;
        want_missing.insert({e.axis, idx});
        break;
      case FaultKind::kDuplicate: want_dup.insert({e.axis, idx}); break;
      case FaultKind::kReorder: want_late.insert({e.axis, idx}); break;
      case FaultKind::kSilence:
        silence_samples += e.count;
        for (std::uint64_t k = 0; k < e.count; ++k) {
          for (int a = 0; a < 3; ++a) want_missing.insert({a, idx + static_cast<std::int64_t>(k)});
        }
        break;
      case FaultKind::kStuck: {
        ++stuck_windows;
        CHECK(e.sample_index == 12000u);
        CHECK(e.count == 1500u);
        for (int a = 0; a < 3; ++a) {
          for (std::uint64_t k = 0; k < e.count; ++k) {
            const auto it = o.value.find({a, idx + static_cast<std::int64_t>(k)});
            if (it == o.value.end()) continue;  // lost to another fault
            CHECK(it->second == sample_at(samples, e.sample_index).rate_counts[a]);
          }
        }
        break;
      }
    }
  }
  // Every kind happened, and the windows are where the spec put them (1 kHz: 4.0 s + 0.25 s = samples 4000..4249).
  for (int k = 0; k < 7; ++k) {
    CAPTURE(k);
    CHECK(kinds[k] > 0);
  }
  CHECK(silence_samples == 250u + 10u);
  CHECK(stuck_windows == 1u);

  std::set<std::pair<int, std::int64_t>> observed_missing;
  for (std::uint64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      if (o.value.count({a, static_cast<std::int64_t>(i)}) == 0) observed_missing.insert({a, static_cast<std::int64_t>(i)});
    }
  }
  CHECK(observed_missing == want_missing);
  CHECK(o.late == want_late);
  CHECK(o.duplicates == want_dup);
  CHECK(o.bad_crc == corrupt);
  CHECK(o.other == 0u);
  // Values that arrived are the sensor's (outside the stuck window).
  for (const auto& kv : o.value) {
    const auto i = static_cast<std::uint64_t>(kv.first.second);
    if (i >= 12000 && i < 13500) continue;
    REQUIRE(kv.second == sample_at(samples, i).rate_counts[kv.first.first]);
  }
  // Silence removes the info frames too: 200 without faults, minus those at samples 4000, 4100, 4200 (first
  // window, 4000..4249) and 9500 (second window, 9500..9509).
  CHECK(o.info_frames == 196u);
}

TEST_CASE("feed.feeder: ARI corruption truncates the frame; faults are logged per frame", "[feed][feeder][faults]") {
  const std::uint64_t seed = test::test_seed();
  INFO("seed " << seed);
  const auto samples = random_samples(20000, seed, 100000);
  FeedConfig c;
  c.format = FrameFormat::kAri;
  c.faults = parse_fault_spec("corrupt=0.01,drop=0.01,seed=" + std::to_string(seed + 1));
  Feeder f(c);
  const auto frames = run(f, samples);
  const Observed o = receive(frames);
  std::uint64_t corrupt = 0, drop = 0;
  for (const FaultEvent& e : f.log()) {
    CHECK(e.axis == kAllAxes);
    if (e.kind == FaultKind::kCorrupt) ++corrupt;
    if (e.kind == FaultKind::kDrop) ++drop;
  }
  CHECK(o.wrong_dlc == corrupt);
  CHECK(o.value.size() == 20000u - corrupt - drop);
  // 20000 frames at p = 0.01: mean 200, sd ~14; 6 sd either side.
  CHECK(corrupt > 115u);
  CHECK(corrupt < 285u);
  CHECK(drop > 115u);
  CHECK(drop < 285u);
}

TEST_CASE("feed.feeder: the same seed gives the same frames and log; another seed does not", "[feed][feeder][faults]") {
  const auto samples = random_samples(5000, 99, 500000);
  auto go = [&](std::uint64_t s, std::vector<FaultEvent>& log) {
    FeedConfig c;
    c.faults = parse_fault_spec("drop=0.01,dup=0.01,reorder=0.01,corrupt=0.01,burst=0.001+5,seed=" + std::to_string(s));
    Feeder f(c);
    auto frames = run(f, samples);
    log = f.log();
    return frames;
  };
  std::vector<FaultEvent> la, lb, lc;
  const auto a = go(7, la);
  const auto b = go(7, lb);
  const auto d = go(8, lc);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a[i].frame == b[i].frame);
    REQUIRE(a[i].time_ns == b[i].time_ns);
  }
  REQUIRE(la.size() == lb.size());
  for (std::size_t i = 0; i < la.size(); ++i) {
    CHECK(std::tie(la[i].kind, la[i].sample_index, la[i].axis, la[i].count) ==
          std::tie(lb[i].kind, lb[i].sample_index, lb[i].axis, lb[i].count));
  }
  bool differs = la.size() != lc.size();
  for (std::size_t i = 0; !differs && i < la.size(); ++i) differs = la[i].sample_index != lc[i].sample_index;
  CHECK(differs);
}

TEST_CASE("feed.feeder: pinned fault sequence for seed 7 (cross-machine reproducibility)", "[feed][feeder][faults]") {
  // xoshiro256** seeded through splitmix64 is fully specified, so the first decisions are fixed. The reference is
  // an independent transcription of the published algorithms, stepping exactly as the feeder documents:
  // one uniform per frame, u = (x >> 11) * 2^-53, faults by cumulative probability.
  auto splitmix = [](std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  std::uint64_t st = 7, s[4];
  for (auto& w : s) w = splitmix(st);
  auto next = [&s]() {
    auto rotl = [](std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
    const std::uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return r;
  };
  std::vector<std::uint64_t> want;  // frame numbers (sample * 3 + axis) that drop
  for (std::uint64_t k = 0; k < 30000; ++k) {
    if (static_cast<double>(next() >> 11) * 0x1.0p-53 < 0.01) want.push_back(k);
  }
  const auto samples = random_samples(10000, 1, 1000);
  FeedConfig c;
  c.faults = parse_fault_spec("drop=0.01,seed=7");
  Feeder f(c);
  run(f, samples);
  std::vector<std::uint64_t> got;
  for (const FaultEvent& e : f.log()) got.push_back(e.sample_index * 3 + e.axis);
  CHECK(got == want);
}

TEST_CASE("feed.feeder: misuse is reported", "[feed][feeder]") {
  FeedConfig c;
  c.axes = 0;
  CHECK_THROWS_AS(Feeder(c), std::invalid_argument);
  c.axes = 3;
  c.rate_hz = 0;
  CHECK_THROWS_AS(Feeder(c), std::invalid_argument);
  c.rate_hz = 1000;
  Feeder f(c);
  std::vector<TimedFrame> out;
  Sample s;
  s.index = 1;  // must start at 0
  CHECK_THROWS_AS(f.push(s, out), std::invalid_argument);
}

TEST_CASE("feed.feeder: a reorder without a partner (silence, end of stream) is undone and not logged",
          "[feed][feeder][faults]") {
  // reorder=1: every frame that can be held is held, and its partner (the next frame of the axis) is left intact.
  // Samples 51..60 are silent (0.0505 s .. 0.0605 s at 1 kHz), so the frame of sample 50 has no partner; nor has
  // the last one (99).
  const auto samples = random_samples(100, 5, 1000);
  FeedConfig c;
  c.info_every = 0;
  c.faults = parse_fault_spec("reorder=1,silence=0.0505+0.01,seed=3");
  Feeder f(c);
  const auto frames = run(f, samples);
  const Observed o = receive(frames);
  std::set<std::pair<int, std::int64_t>> want_late, logged_late;
  for (int a = 0; a < 3; ++a) {
    for (std::int64_t i = 0; i <= 48; i += 2) want_late.insert({a, i});
    for (std::int64_t i = 61; i <= 97; i += 2) want_late.insert({a, i});
  }
  std::uint64_t silences = 0;
  for (const FaultEvent& e : f.log()) {
    if (e.kind == FaultKind::kReorder) logged_late.insert({e.axis, static_cast<std::int64_t>(e.sample_index)});
    if (e.kind == FaultKind::kSilence) {
      ++silences;
      CHECK(e.sample_index == 51u);
      CHECK(e.count == 10u);
    }
  }
  CHECK(silences == 1u);
  CHECK(logged_late == want_late);
  CHECK(o.late == want_late);
  CHECK(o.value.size() == 3u * 90u);
  CHECK(frames.size() == 3u * 90u);
}
