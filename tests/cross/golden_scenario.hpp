// A fixed, seeded workload for the streaming estimator and a digest of its exact integer results, so that
// builds for different targets (x86-64, aarch64, armhf under qemu-user, Cortex-M4 under qemu-system-arm)
// can prove that they compute bit-identical estimates.
//
// Fixed-point means no rounding anywhere: every count, sum of d^N and sum of (d^N)^2 (Eq. 4, 5) is an
// exact integer, so two correct builds must agree on every bit, whatever their word size, their `long`,
// or whether they have __int128 (core/fixed/wide_int.hpp: native on x86-64/aarch64, portable two-word on
// armhf and arm-none-eabi).
//
// Everything here is freestanding: fixed-width integers only, no heap, no floating point, no library
// calls, so the bare-metal image (firmware/baremetal/golden_cm4.cpp) runs the very same code.
// The input generator is splitmix64 (Steele, Lea, Flood 2014), defined by 64-bit modular arithmetic alone;
// std:: distributions are implementation-defined and are deliberately not used.
// The digest is FNV-1a 64 over the little-endian bytes of each result field, in a fixed order.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sf/estimator.hpp"
#include "sf/tau_ladder.hpp"

namespace driftwatch::golden {

struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    state += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }
  // Uniform in [-amp, amp] for amp < 2^62 (modulo bias is irrelevant here: the input only has to be fixed).
  std::int64_t symmetric(std::int64_t amp) {
    const std::uint64_t span = 2U * static_cast<std::uint64_t>(amp) + 1U;
    return static_cast<std::int64_t>(next() % span) - amp;
  }
};

struct Fnv1a64 {
  static constexpr std::uint64_t kOffset = 14695981039346656037ULL;
  static constexpr std::uint64_t kPrime = 1099511628211ULL;
  std::uint64_t h = kOffset;
  void add(std::uint64_t v) {
    for (unsigned i = 0; i < 8U; ++i) {
      h ^= (v >> (8U * i)) & 0xFFU;
      h *= kPrime;
    }
  }
};

// What the input looks like; each one aims at a different part of the estimator.
enum class Signal : std::uint8_t {
  kModerateRate,  // 16-bit rate noise + bias + slow random walk, with missing and saturated samples
  kLargeRate,     // +-2^30 rate counts: sums of squares pass 2^64, so the high words are exercised
  kCounter32,     // a wrapping 32-bit angle counter that wraps every few thousand samples
  kSpikyAngle,    // angle counts with rare +-2^61 spikes: int64 increment overflow must be detected alike
};

enum class Ladder : std::uint8_t { kOctave, kDecade };

struct Scenario {
  const char* name;
  Signal signal;
  sf::InputKind kind;
  Ladder ladder;
  std::uint32_t m_max;
  std::uint32_t overlap_p;           // 0: full overlap
  std::uint32_t live_window_points;  // 0: no live estimate
  std::uint32_t samples;
  std::uint64_t seed;
};

inline constexpr Scenario kScenarios[] = {
    {"moderate rate, full overlap, gaps", Signal::kModerateRate, sf::InputKind::kRateCounts, Ladder::kOctave, 64,
     0, 0, 6000, 0x0123456789ABCDEFULL},
    {"large rate, bounded P=4, live window", Signal::kLargeRate, sf::InputKind::kRateCounts, Ladder::kOctave, 512,
     4, 700, 6000, 0xD1B54A32D192ED03ULL},
    {"wrapping 32-bit counter, decade ladder", Signal::kCounter32, sf::InputKind::kAngleCounter32, Ladder::kDecade,
     200, 0, 0, 6000, 0x9E3779B97F4A7C15ULL},
    {"angle with overflowing spikes", Signal::kSpikyAngle, sf::InputKind::kAngleCounts, Ladder::kOctave, 32, 2, 500,
     4000, 0x2545F4914F6CDD1DULL},
};
inline constexpr std::size_t kScenarioCount = sizeof(kScenarios) / sizeof(kScenarios[0]);

// The highest order this build compiles in is part of the workload (the checked-in digest assumes 4).
inline constexpr unsigned kGoldenOrder = sf::kMaxOrder;

// Largest state any scenario needs (checked at run time against Estimator::state_bytes).
inline constexpr std::size_t kStorageBytes = 48U * 1024U;

struct Sample {
  std::int64_t value;
  sf::SampleStatus status;
};

// Produces the input of one scenario, sample by sample.
class Generator {
 public:
  explicit Generator(const Scenario& s) : signal_(s.signal), rng_{s.seed} {
    bias_ = rng_.symmetric(2000);
  }

  Sample next() {
    const std::uint64_t roll = rng_.next();
    switch (signal_) {
      case Signal::kModerateRate: {
        walk_ += rng_.symmetric(3);
        Sample s{bias_ + walk_ + rng_.symmetric(32767), sf::SampleStatus::kValid};
        if (roll % 512U == 0U) s.status = sf::SampleStatus::kMissing;
        if (roll % 2048U == 1U) s.status = sf::SampleStatus::kSaturated;
        return s;
      }
      case Signal::kLargeRate:
        return {bias_ * 1000 + rng_.symmetric(std::int64_t{1} << 30), sf::SampleStatus::kValid};
      case Signal::kCounter32: {
        // Rate about 2^20 counts per sample: the 32-bit counter wraps every ~4000 samples.
        angle_ += (std::int64_t{1} << 20) + rng_.symmetric(std::int64_t{1} << 18);
        const std::uint32_t raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(angle_));
        Sample s{static_cast<std::int64_t>(raw), sf::SampleStatus::kValid};
        if (roll % 1000U == 7U) s.status = sf::SampleStatus::kMissing;
        return s;
      }
      case Signal::kSpikyAngle: {
        angle_ += bias_ + rng_.symmetric(1 << 20);
        std::int64_t v = angle_;
        if (roll % 397U == 0U) v += (roll & 0x100U) != 0U ? (std::int64_t{1} << 61) : -(std::int64_t{1} << 61);
        return {v, roll % 701U == 3U ? sf::SampleStatus::kMissing : sf::SampleStatus::kValid};
      }
    }
    return {0, sf::SampleStatus::kMissing};
  }

 private:
  Signal signal_;
  SplitMix64 rng_;
  std::int64_t bias_ = 0;
  std::int64_t walk_ = 0;
  std::int64_t angle_ = 0;
};

// Fills `m_out` (capacity sf::Estimator::kMaxLevels) and returns the configuration of a scenario.
inline sf::Config make_config(const Scenario& s, std::uint32_t* m_out) {
  sf::Config c;
  c.kind = s.kind;
  c.max_order = kGoldenOrder;
  c.overlap_p = s.overlap_p;
  c.live_window_points = s.live_window_points;
  c.m_list = m_out;
  c.m_count = s.ladder == Ladder::kOctave ? sf::octave_ladder(s.m_max, m_out, sf::Estimator::kMaxLevels)
                                          : sf::decade_ladder(s.m_max, m_out, sf::Estimator::kMaxLevels);
  return c;
}

// The one field order of an estimate in every digest (this scenario's and test_reference_digest.cpp's):
// everything but the order, which the reference digest leaves out (its loop fixes it).
inline void add_estimate_fields(Fnv1a64& d, const sf::RawEstimate& e) {
  d.add(e.m);
  d.add(e.decimation);
  d.add(e.count);
  d.add(e.skipped);
  d.add(e.overflowed ? 1U : 0U);
  d.add(e.sum.lo);
  d.add(static_cast<std::uint64_t>(e.sum.hi));
  d.add(e.sumsq.lo);
  d.add(e.sumsq.hi);
}

inline void add_estimate(Fnv1a64& d, const sf::RawEstimate& e) {
  d.add(e.order);
  add_estimate_fields(d, e);
}

// Digest of everything an estimator reports: every cumulative and live estimate, then the counters.
inline std::uint64_t digest_of(const sf::Estimator& est) {
  Fnv1a64 d;
  for (std::size_t level = 0; level < est.level_count(); ++level) {
    for (unsigned order = 1; order <= est.max_order(); ++order) {
      add_estimate(d, est.cumulative(level, order));
      add_estimate(d, est.live(level, order));
    }
  }
  const sf::Counters c = est.counters();
  d.add(c.points);
  d.add(c.samples);
  d.add(c.missing);
  d.add(c.saturated);
  d.add(c.input_overflows);
  return d.h;
}

struct RunResult {
  bool ok = false;              // configuration accepted and storage large enough
  std::size_t state_bytes = 0;  // Estimator::state_bytes of the scenario's configuration
  std::uint64_t digest = 0;
  // What the workload reached, so a test can tell that it exercises what its name says.
  bool any_sumsq_high_word = false;  // some sum of squares passed 2^64
  bool any_overflowed = false;       // some increment was dropped for int64/128-bit overflow
  std::uint64_t skipped = 0;         // increments removed by gaps or overflow, all estimates
  std::uint64_t missing = 0;         // samples marked missing or saturated
};

// Runs one scenario in caller storage (16-byte aligned, `storage_bytes` long).
inline RunResult run_scenario(const Scenario& s, void* storage, std::size_t storage_bytes) {
  RunResult r;
  std::uint32_t m[sf::Estimator::kMaxLevels] = {};
  const sf::Config c = make_config(s, m);
  r.state_bytes = sf::Estimator::state_bytes(c);
  sf::Estimator est;
  if (est.init(c, storage, storage_bytes) != sf::ConfigStatus::kOk) return r;
  Generator g(s);
  for (std::uint32_t i = 0; i < s.samples; ++i) {
    const Sample x = g.next();
    est.push(x.value, x.status);
  }
  r.ok = true;
  r.digest = digest_of(est);
  for (std::size_t level = 0; level < est.level_count(); ++level) {
    for (unsigned order = 1; order <= est.max_order(); ++order) {
      const sf::RawEstimate e = est.cumulative(level, order);
      r.any_sumsq_high_word = r.any_sumsq_high_word || e.sumsq.hi != 0U;
      r.any_overflowed = r.any_overflowed || e.overflowed;
      r.skipped += e.skipped;
    }
  }
  r.missing = est.counters().missing + est.counters().saturated;
  return r;
}

// One digest over all scenarios (each scenario's digest folded in order); 0 if any scenario failed to run.
inline std::uint64_t combined_digest(void* storage, std::size_t storage_bytes) {
  Fnv1a64 d;
  for (const Scenario& s : kScenarios) {
    const RunResult r = run_scenario(s, storage, storage_bytes);
    if (!r.ok) return 0;
    d.add(r.digest);
  }
  return d.h;
}

}  // namespace driftwatch::golden
