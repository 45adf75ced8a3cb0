// The streaming estimator against the naive batch reference, and its contract (gaps, overflow, live
// window, persistence, configuration errors, state size).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "naive_reference.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "sf/tau_ladder.hpp"

using driftwatch::sf::Config;
using driftwatch::sf::ConfigStatus;
using driftwatch::sf::Estimator;
using driftwatch::sf::InputKind;
using driftwatch::sf::RawEstimate;
using driftwatch::sf::SampleStatus;
using driftwatch::testing::NaiveSample;

namespace {

// Owns aligned storage for one estimator (the host-tool pattern: one allocation at start-up).
struct Harness {
  std::unique_ptr<unsigned char[]> raw;
  unsigned char* storage = nullptr;
  std::size_t bytes = 0;
  Estimator est;
  std::vector<std::uint32_t> ms;

  ConfigStatus init(Config c, std::vector<std::uint32_t> m_list) {
    ms = std::move(m_list);
    c.m_list = ms.data();
    c.m_count = ms.size();
    bytes = Estimator::state_bytes(c);
    if (bytes == 0) return Estimator::validate(c);
    raw.reset(new unsigned char[bytes + 16]);
    storage = raw.get() + (16 - reinterpret_cast<std::uintptr_t>(raw.get()) % 16) % 16;
    return est.init(c, storage, bytes);
  }
};

std::uint64_t as_u64_lo(driftwatch::wide::U128 v) { return v.lo; }

// The estimator's 128-bit words as the reference's exact integers (reads the words, no arithmetic).
using driftwatch::testing::Int256;
Int256 exact(driftwatch::wide::U128 v) { return Int256::from_words(v.lo, v.hi); }
Int256 exact(driftwatch::wide::I128 v) { return Int256::from_signed_words(v.lo, v.hi); }

std::vector<NaiveSample> random_record(std::mt19937_64& rng, std::size_t n, double gap_prob, std::int64_t amp) {
  std::uniform_int_distribution<std::int64_t> val(-amp, amp);
  std::bernoulli_distribution gap(gap_prob);
  std::vector<NaiveSample> s(n);
  std::int64_t drift = val(rng) / 4;
  for (auto& v : s) {
    v.value = val(rng) + drift;  // a bias, so the mean term is exercised
    v.missing = gap(rng);
  }
  return s;
}

void feed(Estimator& e, const std::vector<NaiveSample>& s) {
  for (const auto& v : s) e.push(v.value, v.missing ? SampleStatus::kMissing : SampleStatus::kValid);
}

// Compares every (level, order) of `h` with the naive reference on its own decimated grid.
void check_against_naive(const Harness& h, const driftwatch::testing::NaiveRecord& rec) {
  for (std::size_t l = 0; l < h.est.level_count(); ++l) {
    for (unsigned n = 1; n <= h.est.max_order(); ++n) {
      const RawEstimate e = h.est.cumulative(l, n);
      const auto ref = driftwatch::testing::naive_sums(rec, n, e.m, e.decimation);
      CAPTURE(l, n, e.m, e.decimation);
      REQUIRE(e.order == n);
      REQUIRE(e.count == ref.count);
      REQUIRE(exact(e.sum) == ref.sum);
      REQUIRE(exact(e.sumsq) == ref.sumsq);
      REQUIRE_FALSE(e.overflowed);
    }
  }
}

}  // namespace

TEST_CASE("full overlap equals the naive reference exactly, rate input with gaps", "[sf][property]") {
  const std::uint64_t seed = GENERATE(1ULL, 2ULL, 3ULL, 0xC0FFEEULL);
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  const double gap_prob = GENERATE(0.0, 0.01, 0.2);
  CAPTURE(gap_prob);
  auto samples = random_record(rng, 700, gap_prob, 30000);
  Harness h;
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = driftwatch::sf::kMaxOrder;
  c.overlap_p = 0;
  REQUIRE(h.init(c, {1, 2, 3, 5, 8, 13, 16, 50, 100, 174}) == ConfigStatus::kOk);
  feed(h.est, samples);
  check_against_naive(h, driftwatch::testing::naive_record(samples, true));
}

TEST_CASE("full overlap equals the naive reference exactly, angle input with missing points", "[sf][property]") {
  const std::uint64_t seed = GENERATE(11ULL, 12ULL, 13ULL);
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  auto samples = random_record(rng, 600, 0.05, 1LL << 40);
  Harness h;
  Config c;
  c.kind = InputKind::kAngleCounts;
  c.max_order = driftwatch::sf::kMaxOrder;
  REQUIRE(h.init(c, {1, 2, 4, 7, 32, 99, 149}) == ConfigStatus::kOk);
  feed(h.est, samples);
  check_against_naive(h, driftwatch::testing::naive_record(samples, false));
}

TEST_CASE("bounded mode equals the naive reference on its own decimated grid", "[sf][property]") {
  const std::uint64_t seed = GENERATE(21ULL, 22ULL, 23ULL);
  const std::uint32_t p = GENERATE(1U, 2U, 4U, 16U);
  INFO("seed " << seed << " P " << p);
  std::mt19937_64 rng(seed);
  auto samples = random_record(rng, 3000, 0.002, 5000);
  Harness h;
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = driftwatch::sf::kMaxOrder;
  c.overlap_p = p;
  std::uint32_t ladder[16];
  const std::size_t n = driftwatch::sf::octave_ladder(512, ladder, 16);
  std::vector<std::uint32_t> ms(ladder, ladder + n);
  ms.push_back(600);  // not a power of two: d = largest divisor of 600 not above 600 / P
  REQUIRE(h.init(c, ms) == ConfigStatus::kOk);
  feed(h.est, samples);
  for (std::size_t l = 0; l < h.est.level_count(); ++l) {
    const std::uint32_t m = h.est.m_at(l);
    const std::uint32_t d = h.est.decimation_at(l);
    CAPTURE(m, d);
    REQUIRE(m % d == 0U);
    REQUIRE(d <= std::max<std::uint32_t>(1U, m / p));
    if (m % p == 0U) REQUIRE(d == std::max<std::uint32_t>(1U, m / p));
  }
  check_against_naive(h, driftwatch::testing::naive_record(samples, true));
}

TEST_CASE("a wrapping 32-bit angle counter gives the same estimates as the unwrapped angle", "[sf]") {
  std::mt19937_64 rng(31);
  std::uniform_int_distribution<std::int64_t> step(-200000000, 900000000);  // wraps many times
  Harness wrapped;
  Harness plain;
  Config c;
  c.max_order = 3;
  c.kind = InputKind::kAngleCounter32;
  REQUIRE(wrapped.init(c, {1, 2, 4, 8, 64}) == ConfigStatus::kOk);
  c.kind = InputKind::kAngleCounts;
  REQUIRE(plain.init(c, {1, 2, 4, 8, 64}) == ConfigStatus::kOk);
  std::int64_t angle = 0;
  for (int i = 0; i < 2000; ++i) {
    angle += step(rng);
    const auto raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(angle) & 0xFFFFFFFFU);
    wrapped.est.push(static_cast<std::int64_t>(raw));
    plain.est.push(angle);
  }
  for (std::size_t l = 0; l < 5; ++l) {
    for (unsigned n = 1; n <= 3; ++n) {
      const RawEstimate a = wrapped.est.cumulative(l, n);
      const RawEstimate b = plain.est.cumulative(l, n);
      CAPTURE(l, n);
      REQUIRE(a.count == b.count);
      REQUIRE(a.sum == b.sum);
      REQUIRE(a.sumsq == b.sumsq);
    }
  }
}

TEST_CASE("overflow is detected per estimate and never undefined", "[sf]") {
  Harness h;
  Config c;
  c.kind = InputKind::kAngleCounts;
  c.max_order = driftwatch::sf::kMaxOrder;
  REQUIRE(h.init(c, {1, 2}) == ConfigStatus::kOk);
  // Alternating extremes: first differences of 2^63 - 2 overflow int64.
  const std::int64_t big = INT64_MAX - 1;
  for (int i = 0; i < 20; ++i) h.est.push((i % 2) == 0 ? big : -big);
  const RawEstimate e1 = h.est.cumulative(0, 1);
  REQUIRE(e1.overflowed);
  REQUIRE(e1.count == 0U);
  REQUIRE(e1.skipped == 19U);
  // m = 2, order 1: x(t) - x(t-2) = 0, no overflow there.
  const RawEstimate e2 = h.est.cumulative(1, 1);
  REQUIRE_FALSE(e2.overflowed);
  REQUIRE(e2.count == 18U);
  REQUIRE(e2.sumsq == driftwatch::wide::U128{});
}

TEST_CASE("sum of squares that would pass 2^128 is flagged, not wrapped", "[sf]") {
  Harness h;
  Config c;
  c.kind = InputKind::kAngleCounts;
  c.max_order = 1;
  REQUIRE(h.init(c, {1}) == ConfigStatus::kOk);
  // |increment| = 2^62 + ... : square ~ 2^124.6; 20 of them exceed 2^128.
  const std::int64_t a = 3LL << 61;
  for (int i = 0; i < 40; ++i) h.est.push((i % 2) == 0 ? a : 0);
  const RawEstimate e = h.est.cumulative(0, 1);
  REQUIRE(e.overflowed);
  REQUIRE(e.count > 0U);
  REQUIRE(e.count < 39U);
  REQUIRE(e.count + e.skipped == 39U);
  // What was kept is exact: count * (3 * 2^61)^2.
  const Int256 sq = Int256::from_i64(a) * Int256::from_i64(a);
  REQUIRE(exact(e.sumsq) == sq * Int256::from_u64(e.count));
}

TEST_CASE("rate integration overflow re-bases the angle and skips spanning increments", "[sf]") {
  Harness h;
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 1;
  REQUIRE(h.init(c, {1}) == ConfigStatus::kOk);
  h.est.push(INT64_MAX);
  h.est.push(5);  // would overflow: re-based
  h.est.push(7);
  REQUIRE(h.est.counters().input_overflows == 1U);
  const RawEstimate e = h.est.cumulative(0, 1);
  // increments: x1-x0 = INT64_MAX (ok), x2-x1 skipped (spans the re-base), x3-x2 = 7.
  REQUIRE(e.count == 2U);
  REQUIRE(e.skipped == 1U);
}

TEST_CASE("live window holds the increments of the last W..2W points, exactly", "[sf][property]") {
  const std::uint64_t seed = GENERATE(41ULL, 42ULL);
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  const std::uint32_t w = 100;
  const std::size_t n = GENERATE(99U, 100U, 150U, 250U, 399U, 400U, 401U);
  CAPTURE(n);
  auto samples = random_record(rng, n, 0.01, 1000);
  Harness h;
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 2;
  c.live_window_points = w;
  REQUIRE(h.init(c, {1, 4, 16}) == ConfigStatus::kOk);
  feed(h.est, samples);
  // Points formed: n + 1 (x_0 included). Rotations happen after points W, 2W, ...; the live window
  // starts at the rotation before the last one (or at 0).
  const std::uint64_t points = n + 1;
  REQUIRE(h.est.counters().points == points);
  const std::uint64_t rotations = points / w;
  const std::uint64_t window_start_points = rotations >= 2 ? (rotations - 1) * w : 0;  // points formed before
  auto rec = driftwatch::testing::naive_record(samples, true);
  for (std::size_t l = 0; l < 3; ++l) {
    for (unsigned order = 1; order <= 2; ++order) {
      const RawEstimate live = h.est.live(l, order);
      // Reference: increments whose last point index is >= window_start_points.
      std::uint64_t count = 0;
      Int256 sum;
      const std::size_t lm = live.m;
      const std::size_t span = order * lm;
      for (std::size_t t = 0; t + span < rec.x.size(); ++t) {
        if (t + span < window_start_points) continue;
        bool ok = true;
        for (std::size_t k = t + 1; k <= t + span && ok; ++k) ok = !rec.rate_gap[k];
        if (!ok) continue;
        const Int256 inc = order == 1 ? Int256::from_i64(rec.x[t + lm]) - Int256::from_i64(rec.x[t])
                                      : Int256::from_i64(rec.x[t + 2 * lm]) -
                                            Int256::from_i64(2) * Int256::from_i64(rec.x[t + lm]) +
                                            Int256::from_i64(rec.x[t]);
        ++count;
        sum += inc;
      }
      CAPTURE(l, order, live.m);
      REQUIRE(live.count == count);
      REQUIRE(exact(live.sum) == sum);
    }
  }
}

TEST_CASE("export then import resumes with no loss, foreign or damaged state is refused", "[sf][state]") {
  std::mt19937_64 rng(51);
  auto samples = random_record(rng, 2000, 0.01, 20000);
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 3;
  c.overlap_p = 4;
  c.live_window_points = 300;
  std::vector<std::uint32_t> ms{1, 2, 4, 8, 16, 32, 64, 128};
  Harness whole;
  REQUIRE(whole.init(c, ms) == ConfigStatus::kOk);
  feed(whole.est, samples);

  Harness first;
  REQUIRE(first.init(c, ms) == ConfigStatus::kOk);
  feed(first.est, std::vector<NaiveSample>(samples.begin(), samples.begin() + 1234));
  std::vector<unsigned char> saved(first.est.used_bytes());
  REQUIRE(first.est.export_state(saved.data(), saved.size()) == saved.size());

  Harness second;
  REQUIRE(second.init(c, ms) == ConfigStatus::kOk);
  SECTION("resume") {
    REQUIRE(second.est.import_state(saved.data(), saved.size()));
    feed(second.est, std::vector<NaiveSample>(samples.begin() + 1234, samples.end()));
    REQUIRE(std::memcmp(second.storage, whole.storage, whole.bytes) == 0);
  }
  SECTION("truncated") { REQUIRE_FALSE(second.est.import_state(saved.data(), saved.size() - 8)); }
  SECTION("other configuration") {
    Harness other;
    Config c2 = c;
    c2.overlap_p = 8;
    REQUIRE(other.init(c2, ms) == ConfigStatus::kOk);
    REQUIRE_FALSE(other.est.import_state(saved.data(), saved.size()));
  }
  SECTION("damaged header") {
    saved[0] ^= 0x5AU;
    REQUIRE_FALSE(second.est.import_state(saved.data(), saved.size()));
  }
  SECTION("damaged ring head") {
    // A ring head outside its capacity would index out of bounds: refused.
    std::vector<unsigned char> bad = saved;
    Harness probe;
    REQUIRE(probe.init(c, ms) == ConfigStatus::kOk);
    // Find a ring by searching for its capacity field is layout-specific; instead flip every byte of the
    // ring table region in turn and require import never to accept an out-of-range head.
    std::size_t accepted_bad = 0;
    for (std::size_t i = 64; i < 1024 && i < bad.size(); ++i) {
      bad = saved;
      bad[i] = 0xFF;
      if (probe.est.import_state(bad.data(), bad.size())) {
        // Accepted: then streaming must stay in bounds (ASan build checks this) and consistent.
        feed(probe.est, std::vector<NaiveSample>(samples.begin(), samples.begin() + 50));
        ++accepted_bad;
      }
    }
    SUCCEED("imports of byte-damaged state that passed the structural checks: " << accepted_bad);
    REQUIRE(probe.est.counters().samples <= 50U * accepted_bad + 2000U);
  }
  // Check that the sections actually exercised the estimator state.
  REQUIRE(whole.est.counters().samples == 2000U);
}

TEST_CASE("invalid configurations are refused with a status", "[sf][config]") {
  Harness h;
  Config c;
  c.max_order = 0;
  REQUIRE(h.init(c, {1, 2}) == ConfigStatus::kBadOrder);
  c.max_order = driftwatch::sf::kMaxOrder + 1;
  REQUIRE(h.init(c, {1, 2}) == ConfigStatus::kBadOrder);
  c.max_order = 2;
  REQUIRE(h.init(c, {}) == ConfigStatus::kNoTaus);
  REQUIRE(h.init(c, {2, 2}) == ConfigStatus::kTausNotAscending);
  REQUIRE(h.init(c, {0, 2}) == ConfigStatus::kTausNotAscending);
  REQUIRE(h.init(c, {4, 2}) == ConfigStatus::kTausNotAscending);
  c.kind = static_cast<InputKind>(9);
  REQUIRE(h.init(c, {1}) == ConfigStatus::kBadKind);
  c.kind = InputKind::kRateCounts;
  std::vector<std::uint32_t> ms{1, 2};
  c.m_list = ms.data();
  c.m_count = ms.size();
  alignas(16) unsigned char small[64];
  Estimator e;
  REQUIRE(e.init(c, small, sizeof small) == ConfigStatus::kStorageTooSmall);
  REQUIRE_FALSE(e.ready());
  std::vector<unsigned char> big(Estimator::state_bytes(c) + 32);
  unsigned char* p = big.data();
  while (reinterpret_cast<std::uintptr_t>(p) % 16 != 1) ++p;
  REQUIRE(e.init(c, p, Estimator::state_bytes(c)) == ConfigStatus::kStorageMisaligned);
}

TEST_CASE("state bytes follow the header's formula, bounded octave ladder to 2^24 fits 16 KiB", "[sf][memory]") {
  std::uint32_t ladder[32];
  const std::size_t n = driftwatch::sf::octave_ladder(1U << 24, ladder, 32);
  REQUIRE(n == 25U);
  Config c;
  c.max_order = 4;
  c.overlap_p = 16;
  c.m_list = ladder;
  c.m_count = n;
  // Formula from estimator.hpp: rings shared per distinct d. m <= 16 -> d = 1 (one ring, lag 16),
  // m = 32..2^24 -> d = m/16 (20 rings, lag 16): 21 rings of 4*16+1 = 65 points.
  const std::size_t history = 21U * 65U * 8U;
  const std::size_t sums = 25U * 4U * 40U;
  const std::size_t bytes = Estimator::state_bytes(c);
  CAPTURE(bytes, history, sums);
  REQUIRE(bytes >= history + sums);
  REQUIRE(bytes <= history + sums + 25U * 12U + 21U * 32U + 32U + 256U);  // level/ring tables + header
  REQUIRE(bytes <= 16U * 1024U);
  c.live_window_points = 1000;
  REQUIRE(Estimator::state_bytes(c) == bytes + 2U * sums);
  // Full overlap to m = 4096 with N = 4: one ring of 4 * 4096 + 1 points.
  const std::size_t n2 = driftwatch::sf::octave_ladder(4096, ladder, 32);
  c.m_count = n2;
  c.overlap_p = 0;
  c.live_window_points = 0;
  REQUIRE(Estimator::state_bytes(c) >= (4U * 4096U + 1U) * 8U);
  REQUIRE(Estimator::state_bytes(c) <= (4U * 4096U + 1U) * 8U + 13U * 4U * 40U + 1024U);
}

TEST_CASE("readout: D^N, mean and dev from the sums (white-rate closed form as a check)", "[sf][readout]") {
  // Constant rate: every increment of order 1 is y m; higher orders vanish (Eq. 9: polynomial of degree
  // N-1 in the angle has no N-th increment).
  Harness h;
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 3;
  REQUIRE(h.init(c, {1, 10}) == ConfigStatus::kOk);
  for (int i = 0; i < 1000; ++i) h.est.push(7);
  const driftwatch::sf::Scale s{0.01, 0.05 * 0.01};  // 0.05 deg/s per count, 100 Hz: angle lsb in deg
  const auto r1 = driftwatch::sf::read(h.est.cumulative(1, 1), s);
  REQUIRE(r1.tau_s == Approx(0.1));
  REQUIRE(r1.mean == Approx(7 * 0.05 * 0.1));  // a1 tau (Eq. 8's deterministic term, N = 1)
  REQUIRE(r1.sf == Approx(r1.mean * r1.mean));
  REQUIRE(r1.var == Approx(0.0).margin(1e-18));
  const auto r2 = driftwatch::sf::read(h.est.cumulative(1, 2), s);
  REQUIRE(r2.sf == 0.0);
  REQUIRE(r2.count == 1000U + 1U - 20U);
  REQUIRE(driftwatch::sf::dev_divisor(1) == 1.0);
  REQUIRE(driftwatch::sf::dev_divisor(2) == 2.0);
  REQUIRE(driftwatch::sf::dev_divisor(3) == 6.0);
  REQUIRE(driftwatch::sf::dev_divisor(4) == 20.0);

  // White rate with unit variance per sample: D^N(m) = C(2N-2, N-1) m (docs/paper.md closed form, tau0 = 1).
  Harness w;
  REQUIRE(w.init(c, {1, 4, 32}) == ConfigStatus::kOk);
  std::mt19937_64 rng(61);
  std::normal_distribution<double> g(0.0, 1000.0);
  for (int i = 0; i < 400000; ++i) w.est.push(std::llround(g(rng)));
  const driftwatch::sf::Scale unit{1.0, 1.0 / 1000.0};
  for (std::size_t l = 0; l < 3; ++l) {
    for (unsigned n = 1; n <= 3; ++n) {
      const auto r = driftwatch::sf::read(w.est.cumulative(l, n), unit);
      const double expect = driftwatch::sf::dev_divisor(n) * r.m;
      CAPTURE(l, n, r.m, r.sf, expect);
      REQUIRE(r.sf == Approx(expect).epsilon(0.05));
      // Allan deviation of white rate: sigma^2 = S / tau -> dev = 1 / sqrt(tau) for all N >= 2.
      if (n >= 2) REQUIRE(r.dev == Approx(1.0 / std::sqrt(r.tau_s)).epsilon(0.03));
    }
  }
  (void)as_u64_lo;
}

TEST_CASE("push_block leaves the same state, byte for byte, as push() sample by sample", "[sf][property][block]") {
  const std::uint64_t seed = GENERATE(range(100ULL, 130ULL));
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  Config c;
  const int kind = static_cast<int>(rng() % 3);
  c.kind = kind == 0 ? InputKind::kRateCounts : (kind == 1 ? InputKind::kAngleCounts : InputKind::kAngleCounter32);
  c.max_order = 1U + static_cast<unsigned>(rng() % driftwatch::sf::kMaxOrder);
  c.overlap_p = std::vector<std::uint32_t>{0U, 1U, 4U, 16U}[rng() % 4];
  c.live_window_points = (rng() % 2) == 0 ? 0U : static_cast<std::uint32_t>(50 + rng() % 400);
  std::vector<std::uint32_t> ms;
  std::uint32_t m = 1U + static_cast<std::uint32_t>(rng() % 3);
  while (m < 700U && ms.size() < 12U) {
    ms.push_back(m);
    m += 1U + static_cast<std::uint32_t>(rng() % (m + 1U));
  }
  CAPTURE(kind, c.max_order, c.overlap_p, c.live_window_points, ms.size());
  Harness one;
  Harness blk;
  REQUIRE(one.init(c, ms) == ConfigStatus::kOk);
  REQUIRE(blk.init(c, ms) == ConfigStatus::kOk);
  // Amplitudes from small (fast path) to huge (fallbacks: |d| >= 2^27, wide angles near 2^62).
  const std::int64_t amp = std::vector<std::int64_t>{3, 30000, 1LL << 30, 1LL << 61}[rng() % 4];
  std::uniform_int_distribution<std::int64_t> val(-amp, amp);
  std::int64_t angle = 0;
  std::vector<std::int64_t> run;
  for (int i = 0; i < 3000;) {
    const int len = static_cast<int>(rng() % 600);
    run.clear();
    for (int k = 0; k < len; ++k) {
      std::int64_t v = val(rng);
      if (c.kind != InputKind::kRateCounts) {
        angle = (kind == 1) ? (angle / 2 + v / 2)
                            : static_cast<std::int64_t>(static_cast<std::uint64_t>(angle) + static_cast<std::uint64_t>(v / 4));
        v = kind == 1 ? angle : static_cast<std::int64_t>(static_cast<std::uint64_t>(angle) & 0xFFFFFFFFU);
      }
      run.push_back(v);
      one.est.push(v);
    }
    blk.est.push_block(run.data(), run.size());
    i += len;
    if (rng() % 3 == 0) {  // a gap between runs
      one.est.push(0, SampleStatus::kMissing);
      blk.est.push(0, SampleStatus::kMissing);
      ++i;
    }
  }
  REQUIRE(one.bytes == blk.bytes);
  REQUIRE(std::memcmp(one.storage, blk.storage, one.bytes) == 0);
  REQUIRE(one.est.counters().samples == blk.est.counters().samples);
}

// check_state() field by field. The offsets are those of the layout-version-1 Header in estimator.cpp; the
// test first confirms them against the public counters, so a layout change fails here loudly.
namespace {
struct StateBytes {
  std::vector<unsigned char> b;
  template <class T>
  T get(std::size_t at) const {
    T v{};
    std::memcpy(&v, b.data() + at, sizeof(T));
    return v;
  }
  template <class T>
  void set(std::size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof(T));
  }
};
constexpr std::size_t kOffLiveWindow = 40, kOffLiveCountdown = 44, kOffAcc = 56, kOffPoints = 60, kOffWide = 68,
                      kOffTNext = 88, kOffBarrier = 96, kOffSnap0 = 104, kOffSnap1 = 112, kOffCountPoints = 136,
                      kOffCountSamples = 144, kOffCountMissing = 152;
}  // namespace

TEST_CASE("check_state refuses persisted bytes that break an invariant, naming which", "[sf][state]") {
  using driftwatch::sf::StateStatus;
  std::mt19937_64 rng(52);
  const auto samples = random_record(rng, 3000, 0.01, 20000);
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 3;
  c.overlap_p = 4;
  c.live_window_points = 300;
  const std::vector<std::uint32_t> ms{1, 2, 4, 8, 16, 32, 64, 128};
  Harness src;
  REQUIRE(src.init(c, ms) == ConfigStatus::kOk);
  feed(src.est, samples);
  StateBytes good;
  good.b.resize(src.est.used_bytes());
  REQUIRE(src.est.export_state(good.b.data(), good.b.size()) == good.b.size());
  // The offsets, confirmed.
  REQUIRE(good.get<std::uint32_t>(0) == 0x44574546U);
  REQUIRE(good.get<std::uint32_t>(kOffLiveWindow) == 300U);
  REQUIRE(good.get<std::uint64_t>(kOffCountPoints) == src.est.counters().points);
  REQUIRE(good.get<std::uint64_t>(kOffCountSamples) == 3000U);
  REQUIRE(good.get<std::uint64_t>(kOffCountMissing) == src.est.counters().missing);
  REQUIRE(good.get<std::uint64_t>(kOffTNext) == 3001U);
  REQUIRE(good.get<std::uint32_t>(kOffWide) == 0U);

  Harness dst;
  REQUIRE(dst.init(c, ms) == ConfigStatus::kOk);
  REQUIRE(dst.est.check_state(good.b.data(), good.b.size()) == StateStatus::kOk);
  auto verdict = [&](const StateBytes& s) {
    const StateStatus st = dst.est.check_state(s.b.data(), s.b.size());
    // import_state() takes exactly what check_state() passes.
    CHECK(dst.est.import_state(s.b.data(), s.b.size()) == (st == StateStatus::kOk));
    return st;
  };
  const auto acc_off = good.get<std::uint32_t>(kOffAcc);
  const auto points_off = good.get<std::uint32_t>(kOffPoints);
  const std::size_t per_set = ms.size() * c.max_order * sizeof(driftwatch::sf::Accumulator);
  StateBytes s = good;
  SECTION("a history point at 2^58 with the wide flag clear (the fast path would overflow int64)") {
    s.set<std::int64_t>(points_off, std::int64_t{1} << 58);
    CHECK(verdict(s) == StateStatus::kBadPoints);
    s.set<std::int64_t>(points_off, -(std::int64_t{1} << 58) - 1);
    CHECK(verdict(s) == StateStatus::kBadPoints);
    // With the flag set every subtraction is checked: the same point is sound, and streaming on is defined.
    s.set<std::uint32_t>(kOffWide, 1U);
    CHECK(verdict(s) == StateStatus::kOk);
    feed(dst.est, std::vector<NaiveSample>(samples.begin(), samples.begin() + 500));
    CHECK(dst.est.counters().samples == 3500U);
  }
  SECTION("counters") {
    s.set<std::uint64_t>(kOffCountSamples, ~std::uint64_t{0});
    CHECK(verdict(s) == StateStatus::kBadCounters);
    s = good;
    s.set<std::uint64_t>(kOffCountMissing, 3001U);
    CHECK(verdict(s) == StateStatus::kBadCounters);
    s = good;
    s.set<std::uint64_t>(kOffCountPoints, 3002U);
    CHECK(verdict(s) == StateStatus::kBadCounters);
  }
  SECTION("positions") {
    s.set<std::uint64_t>(kOffTNext, 3002U);  // rings' next points no longer follow
    CHECK(verdict(s) == StateStatus::kBadPosition);
    s = good;
    s.set<std::uint64_t>(kOffBarrier, 3002U);
    CHECK(verdict(s) == StateStatus::kBadPosition);
    s = good;
    s.set<std::uint32_t>(kOffLiveCountdown, good.get<std::uint32_t>(kOffLiveCountdown) - 1U);  // still in 1..W
    CHECK(verdict(s) == StateStatus::kBadPosition);
    s = good;
    s.set<std::uint64_t>(kOffSnap1, good.get<std::uint64_t>(kOffSnap0) - 299U);
    CHECK(verdict(s) == StateStatus::kBadPosition);
  }
  SECTION("sums") {
    s.set<std::uint64_t>(acc_off, std::uint64_t{1} << 62);  // level 0, order 1: more increments than points
    CHECK(verdict(s) == StateStatus::kBadSums);
    s = good;
    // The older live snapshot (set 2) ahead of the newer one (set 1).
    s.set<std::uint64_t>(acc_off + 2U * per_set, good.get<std::uint64_t>(acc_off + per_set) + 1U);
    CHECK(verdict(s) == StateStatus::kBadSums);
  }
  SECTION("format and configuration") {
    s.set<std::uint32_t>(0, 0U);
    CHECK(verdict(s) == StateStatus::kOtherFormat);
    CHECK(dst.est.check_state(good.b.data(), good.b.size() - 1U) == StateStatus::kWrongSize);
    Harness other;
    Config c2 = c;
    c2.live_window_points = 600;
    REQUIRE(other.init(c2, ms) == ConfigStatus::kOk);
    StateBytes o;
    o.b.resize(other.est.used_bytes());
    REQUIRE(other.est.export_state(o.b.data(), o.b.size()) == o.b.size());
    CHECK(verdict(o) == StateStatus::kOtherConfiguration);
  }
}

TEST_CASE("every exported state passes check_state: rate, angle and counter input, push and push_block", "[sf][state][property]") {
  using driftwatch::sf::StateStatus;
  for (const InputKind kind : {InputKind::kRateCounts, InputKind::kAngleCounts, InputKind::kAngleCounter32}) {
    for (const std::uint32_t live : {0U, 256U}) {
      CAPTURE(static_cast<int>(kind), live);
      std::mt19937_64 rng(53 + live);
      Config c;
      c.kind = kind;
      c.max_order = 4;
      c.overlap_p = 2;
      c.live_window_points = live;
      Harness h;
      REQUIRE(h.init(c, {1, 2, 4, 8, 16, 32}) == ConfigStatus::kOk);
      std::vector<unsigned char> st(h.est.used_bytes());
      for (int round = 0; round < 40; ++round) {
        feed(h.est, random_record(rng, 37U + static_cast<std::size_t>(round) * 11U, 0.02, 1 << 20));
        std::vector<std::int64_t> block(200);
        for (auto& v : block) v = static_cast<std::int64_t>(rng() % 4096U);
        h.est.push_block(block.data(), block.size());
        REQUIRE(h.est.export_state(st.data(), st.size()) == st.size());
        REQUIRE(h.est.check_state(st.data(), st.size()) == StateStatus::kOk);
      }
    }
  }
}
