// push_block() against push(): the block path (long chunks, runs capped at 2048 increments, rings read as one
// contiguous array or in place, deep rings point by point, 64-bit partials with a +-2^26 bound) must leave the
// same state, byte for byte, as pushing the same samples one at a time. Long calls (up to 12 000 samples, so
// several 4096-sample chunks) and amplitudes on both sides of the bound.
#include <catch2/catch.hpp>

#include <cstdint>
#include <algorithm>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "naive_reference.hpp"
#include "sf/estimator.hpp"
#include "sf/kernel_cap.hpp"
#include "sf/tau_ladder.hpp"

using driftwatch::sf::Config;
using driftwatch::sf::ConfigStatus;
using driftwatch::sf::Estimator;
using driftwatch::sf::InputKind;
using driftwatch::sf::KernelCap;
using driftwatch::sf::RawEstimate;
using driftwatch::sf::SampleStatus;
using driftwatch::testing::Int256;
using driftwatch::testing::NaiveSample;

namespace {

struct Axis {
  std::vector<std::uint32_t> ms;
  std::unique_ptr<unsigned char[]> raw;
  unsigned char* storage = nullptr;
  std::size_t bytes = 0;
  Estimator est;

  ConfigStatus init(Config c, std::vector<std::uint32_t> m_list) {
    ms = std::move(m_list);
    c.m_list = ms.data();
    c.m_count = ms.size();
    bytes = Estimator::state_bytes(c);
    if (bytes == 0) return Estimator::validate(c);
    raw.reset(new unsigned char[bytes + Estimator::kStorageAlign]);
    storage = raw.get() + (Estimator::kStorageAlign - reinterpret_cast<std::uintptr_t>(raw.get()) % Estimator::kStorageAlign) %
                              Estimator::kStorageAlign;
    return est.init(c, storage, bytes);
  }
};

std::vector<std::uint32_t> octave(std::uint32_t m_max) {
  std::uint32_t buf[40];
  const std::size_t n = driftwatch::sf::octave_ladder(m_max, buf, 40);
  return std::vector<std::uint32_t>(buf, buf + n);
}

}  // namespace

TEST_CASE("push_block over long calls equals push(), byte for byte", "[sf][property][block]") {
  const std::uint64_t seed = GENERATE(range(500ULL, 516ULL));
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  Config c;
  c.kind = InputKind::kRateCounts;
  c.max_order = 1U + static_cast<unsigned>(rng() % driftwatch::sf::kMaxOrder);
  // Bounded octave (rings read as one array; the deep ones point by point) or full overlap with a long
  // history (rings read in place, runs split at the wrap).
  const bool full = rng() % 3 == 0;
  c.overlap_p = full ? 0U : std::vector<std::uint32_t>{4U, 16U, 64U}[static_cast<std::size_t>(rng() % 3)];
  c.live_window_points = rng() % 2 == 0 ? 0U : static_cast<std::uint32_t>(3000 + rng() % 9000);
  const std::vector<std::uint32_t> ms = full ? octave(512U) : octave(1U << 14);
  CAPTURE(c.max_order, c.overlap_p, c.live_window_points, ms.size());
  Axis one;
  Axis blk;
  REQUIRE(one.init(c, ms) == ConfigStatus::kOk);
  REQUIRE(blk.init(c, ms) == ConfigStatus::kOk);
  // 2^22-count rates put |d^N| over 16 samples around the 2^26 bound of the 64-bit partials.
  const std::vector<std::int64_t> amps{3, 32768, 1LL << 22, 1LL << 30};
  std::vector<std::int64_t> run;
  for (long i = 0; i < 120000;) {
    const std::int64_t amp = amps[static_cast<std::size_t>(rng() % amps.size())];
    std::uniform_int_distribution<std::int64_t> val(-amp, amp);
    const long len = 1 + static_cast<long>(rng() % 12000);
    run.clear();
    for (long k = 0; k < len; ++k) {
      const std::int64_t v = val(rng);
      run.push_back(v);
      one.est.push(v);
    }
    blk.est.push_block(run.data(), run.size());
    i += len;
    if (rng() % 8 == 0) {  // a gap between calls
      one.est.push(0, SampleStatus::kMissing);
      blk.est.push(0, SampleStatus::kMissing);
      ++i;
    }
  }
  REQUIRE(one.est.counters().samples == blk.est.counters().samples);
  // The comparison means something only if the block path formed increments at short and long tau: the
  // first level, and m = 512 (decimated and taken point by point in bounded mode, in place in full overlap).
  REQUIRE(blk.est.cumulative(0, c.max_order).count > 100000U / c.max_order);
  std::size_t l512 = 0;
  while (ms[l512] != 512U) ++l512;
  REQUIRE(blk.est.cumulative(l512, c.max_order).count > 0U);
  REQUIRE(blk.est.cumulative(0, 1).count == one.est.cumulative(0, 1).count);
  REQUIRE(one.bytes == blk.bytes);
  REQUIRE(std::memcmp(one.storage, blk.storage, one.bytes) == 0);
}

namespace {
// Sets the estimator's kernel cap for one test and puts the default back.
struct CapGuard {
  explicit CapGuard(KernelCap cap) { driftwatch::sf::set_kernel_cap(cap); }
  ~CapGuard() { driftwatch::sf::set_kernel_cap(KernelCap::kBest); }
  CapGuard(const CapGuard&) = delete;
  CapGuard& operator=(const CapGuard&) = delete;
};
}  // namespace

TEST_CASE("push_block with full overlap equals the naive reference exactly, every kernel's range",
          "[sf][property][block]") {
  // Angle input (the naive reference then checks only the N + 1 points of each increment), a random walk whose
  // step amplitude changes from segment to segment, so that runs of |d^N| fall in the narrow kernel's range
  // (< 2^26), the wide one's (< 2^51) and beyond it (the 128-bit path), with the per-call sums checked against
  // Eq. 4 written out in 256-bit integers (tests/core/naive_reference.hpp).
  // Every kernel this CPU has runs the same records: the caps below the best leave the faster kernels unused.
  const KernelCap cap = GENERATE(KernelCap::kBest, KernelCap::kAvx2, KernelCap::kScalar);
  const std::uint64_t seed = GENERATE(range(700ULL, 706ULL));
  INFO("seed " << seed << ", kernel cap " << static_cast<int>(cap));
  const CapGuard guard(cap);
  std::mt19937_64 rng(seed);
  Config c;
  c.kind = InputKind::kAngleCounts;
  c.max_order = 1U + static_cast<unsigned>(rng() % driftwatch::sf::kMaxOrder);
  c.overlap_p = 0;
  const std::vector<std::uint32_t> ms = octave(2048U);
  CAPTURE(c.max_order);
  Axis blk;
  REQUIRE(blk.init(c, ms) == ConfigStatus::kOk);
  const std::vector<std::int64_t> amps{3, 1LL << 14, 1LL << 21, 1LL << 33, 1LL << 44, 1LL << 47};
  std::vector<NaiveSample> samples;
  std::int64_t x = 0;
  while (samples.size() < 24000U) {
    const std::int64_t amp = amps[static_cast<std::size_t>(rng() % amps.size())];
    std::uniform_int_distribution<std::int64_t> val(-amp, amp);
    const std::size_t len = 1U + static_cast<std::size_t>(rng() % 3000U);
    for (std::size_t k = 0; k < len; ++k) {
      x += val(rng);
      samples.push_back(NaiveSample{x, false});
    }
  }
  std::vector<std::int64_t> values;
  for (const NaiveSample& s : samples) values.push_back(s.value);
  for (std::size_t i = 0; i < values.size();) {
    const std::size_t len = std::min<std::size_t>(values.size() - i, 1U + static_cast<std::size_t>(rng() % 9000U));
    blk.est.push_block(values.data() + i, len);
    i += len;
  }
  const driftwatch::testing::NaiveRecord rec = driftwatch::testing::naive_record(samples, false);
  std::uint64_t compared = 0;
  for (std::size_t l = 0; l < blk.est.level_count(); ++l) {
    for (unsigned n = 1; n <= c.max_order; ++n) {
      const RawEstimate e = blk.est.cumulative(l, n);
      const auto ref = driftwatch::testing::naive_sums(rec, n, e.m, 1U);
      CAPTURE(l, n, e.m);
      REQUIRE_FALSE(e.overflowed);
      REQUIRE(e.count == ref.count);
      REQUIRE(Int256::from_signed_words(e.sum.lo, e.sum.hi) == ref.sum);
      REQUIRE(Int256::from_words(e.sumsq.lo, e.sumsq.hi) == ref.sumsq);
      compared += e.count;
    }
  }
  REQUIRE(compared > 100000U);
}
