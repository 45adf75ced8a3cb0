// The simulator's random numbers, specified bit for bit so that a seed means the same data everywhere:
//  - splitmix64 (Steele, Lea, Flood 2014; Vigna's reference splitmix64.c) for seeding,
//  - xoshiro256** 1.0 (Blackman & Vigna 2018, reference xoshiro256starstar.c) as the generator,
//  - uniform01: the top 53 bits times 2^-53, in [0, 1),
//  - Normal, two exact methods chosen at construction (NormalMethod):
//    kPolar: Marsaglia's polar method (1964) with det::log and IEEE sqrt; it returns the pair's first
//    deviate, then the second. The default: driftsim's output and every golden pin use it.
//    kZiggurat: Marsaglia & Tsang's ziggurat (J. Stat. Softw. 5(8), 2000) with 256 layers of equal area,
//    one 64-bit draw per deviate on the fast path (bits 0-7 the layer, bit 8 the sign, bits 11-63 the
//    uniform: disjoint bits, so the layer and the abscissa are independent, unlike the 32-bit original
//    that Leong et al. 2005 criticised); the base layer's tail by Marsaglia's exact tail method (1964).
//    The layer table is computed once from R (solved to 50 digits for 256 layers) with det::exp, det::log
//    and IEEE sqrt, so it too is bit-identical everywhere. About 6x faster than kPolar (no log on 99 % of
//    the draws); tests/sim/test_rng.cpp checks it against the normal CDF (KS, moments, tails).
//    std::normal_distribution is never used (implementation-defined).
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::sim {

// One splitmix64 step: advances `state` and returns the next output.
inline std::uint64_t splitmix64_next(std::uint64_t& state) {
  state += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

class Xoshiro256ss {
 public:
  // State = four consecutive splitmix64 outputs starting from `seed` (the authors' recommended seeding).
  explicit Xoshiro256ss(std::uint64_t seed) {
    std::uint64_t sm = seed;
    for (std::uint64_t& w : s_) w = splitmix64_next(sm);
  }
  // Direct state (reference test vectors); must not be all zero.
  Xoshiro256ss(std::uint64_t s0, std::uint64_t s1, std::uint64_t s2, std::uint64_t s3) : s_{s0, s1, s2, s3} {}

  std::uint64_t next_u64() {
    const std::uint64_t result = rotl(s_[1] * 5U, 7) * 9U;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform01() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4] = {};
};

enum class NormalMethod : unsigned char { kPolar, kZiggurat };

// Standard normal deviates N(0, 1).
class Normal {
 public:
  explicit Normal(std::uint64_t seed, NormalMethod method = NormalMethod::kPolar) : rng_(seed), method_(method) {}
  double next() { return method_ == NormalMethod::kZiggurat ? next_ziggurat() : next_polar(); }
  // n deviates into out: the same values as n calls of next(); for kZiggurat with the generator's state in
  // registers (about half the instructions per deviate of next()).
  void fill(double* out, std::size_t n);
  NormalMethod method() const { return method_; }

 private:
  // Defined in rng.cpp (compiled with -ffp-contract=off, so u * u + v * v is never fused).
  double next_polar();
  double next_ziggurat();

  Xoshiro256ss rng_;
  NormalMethod method_ = NormalMethod::kPolar;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace driftwatch::sim
