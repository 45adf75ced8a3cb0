// The simulator's random numbers and deterministic math: published test vectors, a deliberately naive
// re-implementation, distribution checks, and a golden hash that pins the Gaussian bit for bit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "sim/det_math.hpp"
#include "sim/rng.hpp"

namespace {

using driftwatch::sim::Normal;
using driftwatch::sim::Xoshiro256ss;
namespace det = driftwatch::sim::det;

// FNV-1a 64 over the bytes of little-endian doubles / integers.
struct Fnv {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 0x100000001B3ULL;
    }
  }
  void u64(std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    bytes(b, 8);
  }
  void f64(double d) {
    std::uint64_t v = 0;
    std::memcpy(&v, &d, 8);
    u64(v);
  }
};

// Naive xoshiro256** written from the paper's description (rotations as explicit shifts).
struct NaiveXoshiro {
  std::uint64_t s[4];
  static std::uint64_t rol(std::uint64_t x, unsigned k) { return (x << k) | (x >> (64U - k)); }
  std::uint64_t next() {
    const std::uint64_t out = rol(s[1] * 5ULL, 7U) * 9ULL;
    const std::uint64_t tt = s[1] << 17U;
    s[2] = s[2] ^ s[0];
    s[3] = s[3] ^ s[1];
    s[1] = s[1] ^ s[2];
    s[0] = s[0] ^ s[3];
    s[2] = s[2] ^ tt;
    s[3] = rol(s[3], 45U);
    return out;
  }
};

// Sample moments of N(0,1) deviates, each checked at 5 standard errors (mean 0, variance 1, skewness 0,
// kurtosis 3: the sampling variances 1, 2, 15 and 96 over n).
struct Moments {
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  int n = 0;
  void add(double v) {
    s1 += v;
    s2 += v * v;
    s3 += v * v * v;
    s4 += v * v * v * v;
    ++n;
  }
  void check() const {
    const double dn = n;
    CHECK(std::fabs(s1 / dn) < 5.0 * std::sqrt(1.0 / dn));
    CHECK(std::fabs(s2 / dn - 1.0) < 5.0 * std::sqrt(2.0 / dn));
    CHECK(std::fabs(s3 / dn) < 5.0 * std::sqrt(15.0 / dn));
    CHECK(std::fabs(s4 / dn - 3.0) < 5.0 * std::sqrt(96.0 / dn));
  }
};

}  // namespace

TEST_CASE("splitmix64 reproduces the reference outputs for seed 0", "[sim][rng]") {
  // Vigna's splitmix64.c with x = 0: the first three outputs (widely published test vector).
  std::uint64_t st = 0;
  CHECK(driftwatch::sim::splitmix64_next(st) == 0xE220A8397B1DCDAFULL);
  CHECK(driftwatch::sim::splitmix64_next(st) == 0x6E789E6AA1B965F4ULL);
  CHECK(driftwatch::sim::splitmix64_next(st) == 0x06C45D188009454FULL);
}

TEST_CASE("xoshiro256** matches the reference algorithm and its state-{1,2,3,4} vector", "[sim][rng]") {
  Xoshiro256ss x(1, 2, 3, 4);
  // Hand-computed first output: rotl(2 * 5, 7) * 9 = 1280 * 9 = 11520; the second: s1 = 2 ^ (3 ^ 1) ^ ... -> 0.
  CHECK(x.next_u64() == 11520ULL);
  CHECK(x.next_u64() == 0ULL);
  CHECK(x.next_u64() == 1509978240ULL);
  CHECK(x.next_u64() == 1215971899390074240ULL);
  for (std::uint64_t seed : {0ULL, 1ULL, 0xDEADBEEFULL, ~0ULL}) {
    Xoshiro256ss a(seed);
    std::uint64_t sm = seed;
    NaiveXoshiro b{{driftwatch::sim::splitmix64_next(sm), driftwatch::sim::splitmix64_next(sm),
                    driftwatch::sim::splitmix64_next(sm), driftwatch::sim::splitmix64_next(sm)}};
    CAPTURE(seed);
    int mismatches = 0;
    for (int i = 0; i < 10000; ++i) mismatches += a.next_u64() != b.next() ? 1 : 0;
    CHECK(mismatches == 0);
  }
}

TEST_CASE("Normal: mean, variance, skewness, kurtosis and tail mass of N(0,1)", "[sim][rng]") {
  const std::uint64_t seed = 42;
  CAPTURE(seed);
  Normal g(seed);
  const int n = 400000;
  Moments mo;
  int beyond2 = 0;
  for (int i = 0; i < n; ++i) {
    const double v = g.next();
    mo.add(v);
    if (std::fabs(v) > 1.959964) ++beyond2;
  }
  mo.check();
  const double dn = n;
  const double p = beyond2 / dn;  // 0.05 expected
  CHECK(std::fabs(p - 0.05) < 5.0 * std::sqrt(0.05 * 0.95 / dn));
}

TEST_CASE("Normal: the first 100000 deviates of seed 1 are pinned bit for bit", "[sim][rng][golden]") {
  // Golden hash: FNV-1a 64 of the IEEE-754 bits (little-endian) of the first 100000 deviates of Normal(1),
  // computed once on x86-64 (GCC 12, -ffp-contract=off) when the generator was written. Any change of the
  // PRNG, its seeding, the polar method, det::log or the compiler's floating-point contraction breaks it;
  // the same value is expected on aarch64 (byte-identical output across machines).
  Normal g(1);
  Fnv f;
  for (int i = 0; i < 100000; ++i) f.f64(g.next());
  CHECK(f.h == 0xCEE41038483C4EECULL);
}

namespace {
// Kolmogorov-Smirnov distance of a sample from the standard normal CDF, Phi(x) = erfc(-x / sqrt 2) / 2 from
// the C library: a reference independent of both generators.
double ks_distance_from_normal(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  double d = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double cdf = 0.5 * std::erfc(-v[i] / std::sqrt(2.0));
    d = std::max({d, std::fabs(cdf - static_cast<double>(i) / n), std::fabs(static_cast<double>(i + 1U) / n - cdf)});
  }
  return d;
}
}  // namespace

TEST_CASE("Normal, both methods: the KS distance from the normal CDF is within the 0.1 % critical value",
          "[sim][rng]") {
  // KS at n = 10^6: P(sqrt(n) D > 1.949) = 0.001. A ziggurat with a wrong layer table or tail fails by far
  // (a 1e-3 error in one layer's area moves the CDF by ~4e-6 per layer; the test sees shifts of ~2e-3).
  const std::size_t n = 1000000;
  for (auto method : {driftwatch::sim::NormalMethod::kPolar, driftwatch::sim::NormalMethod::kZiggurat}) {
    for (std::uint64_t seed : {3ULL, 1234567ULL}) {
      CAPTURE(static_cast<int>(method), seed);
      Normal g(seed, method);
      std::vector<double> v(n);
      for (double& x : v) x = g.next();
      CHECK(std::sqrt(static_cast<double>(n)) * ks_distance_from_normal(v) < 1.949);
    }
  }
}

TEST_CASE("Normal, ziggurat: moments and the mass beyond 1.96, the base layer's edge R and 4.5 sigma",
          "[sim][rng]") {
  // Reference probabilities from erfc (C library). R = 3.6541528853610088 is where the ziggurat's tail
  // method takes over, so the mass beyond it checks the tail against the layers.
  const std::uint64_t seed = 99;
  CAPTURE(seed);
  Normal g(seed, driftwatch::sim::NormalMethod::kZiggurat);
  const int n = 20000000;
  const double cuts[3] = {1.959964, 3.6541528853610088, 4.5};
  std::vector<double> tail;
  int beyond[3] = {0, 0, 0};
  Moments mo;
  for (int i = 0; i < n; ++i) {
    const double v = g.next();
    mo.add(v);
    for (int k = 0; k < 3; ++k) beyond[k] += std::fabs(v) > cuts[k] ? 1 : 0;
    if (std::fabs(v) > cuts[1]) tail.push_back(std::fabs(v));
  }
  const double dn = n;
  mo.check();
  // The tail alone: |x| beyond R has the CDF 1 - erfc(x / sqrt 2) / erfc(R / sqrt 2). KS on the ~5000 of
  // 2e7 draws that land there (an exponential tail without the rejection step gives sqrt(n) D = 2.9).
  std::sort(tail.begin(), tail.end());
  const double tail_mass = std::erfc(cuts[1] / std::sqrt(2.0));
  double d = 0.0;
  const double nt = static_cast<double>(tail.size());
  for (std::size_t i = 0; i < tail.size(); ++i) {
    const double cdf = 1.0 - std::erfc(tail[i] / std::sqrt(2.0)) / tail_mass;
    d = std::max({d, std::fabs(cdf - static_cast<double>(i) / nt), std::fabs(static_cast<double>(i + 1U) / nt - cdf)});
  }
  CAPTURE(tail.size());
  CHECK(tail.size() > 4000U);
  CHECK(std::sqrt(nt) * d < 1.949);
  for (int k = 0; k < 3; ++k) {
    const double p = std::erfc(cuts[k] / std::sqrt(2.0));
    CAPTURE(k, beyond[k], p * dn);
    CHECK(std::fabs(beyond[k] / dn - p) < 5.0 * std::sqrt(p * (1.0 - p) / dn));
  }
}

TEST_CASE("Normal, ziggurat: the first 100000 deviates of seed 1 are pinned bit for bit", "[sim][rng][golden]") {
  // As the polar pin: FNV-1a 64 of the deviates' bits, x86-64, GCC, -ffp-contract=off. The table is built
  // with det::exp/det::log, so the value is expected on every IEEE-754 target.
  Normal g(1, driftwatch::sim::NormalMethod::kZiggurat);
  Fnv f;
  for (int i = 0; i < 100000; ++i) f.f64(g.next());
  CHECK(f.h == 0x32763A280BAC205AULL);
}

TEST_CASE("Normal, ziggurat: the wedges' chord test decides as det::exp alone (2e7 deviates of two seeds)",
          "[sim][rng][golden]") {
  // The hashes (FNV-1a 64 of the deviates' bits, drawn with fill() in blocks of 1000) were computed with the
  // wedge test y < det::exp(-x^2 / 2) alone, before the chord bounds that now settle most wedge draws
  // without det::exp: 2e7 deviates hold ~3e5 wedge tests, so a chord bound that is not one shows here.
  const std::pair<std::uint64_t, std::uint64_t> pins[] = {{1U, 0x7A8811FED142AF6EULL}, {12345U, 0xDE81B74FD5307D78ULL}};
  for (const auto& pin : pins) {
    Normal g(pin.first, driftwatch::sim::NormalMethod::kZiggurat);
    Fnv f;
    std::vector<double> buf(1000);
    for (int b = 0; b < 20000; ++b) {
      g.fill(buf.data(), buf.size());
      for (double d : buf) f.f64(d);
    }
    CAPTURE(pin.first);
    CHECK(f.h == pin.second);
  }
}

TEST_CASE("det::log, exp, expm1 agree with the C library to a few ulp", "[sim][det]") {
  // The worst case is reported (CAPTURE) and checked once per function.
  Xoshiro256ss r(7);
  double worst_x = 0.0;
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double u = r.uniform01();
    const double x = std::ldexp(0.5 + u, static_cast<int>(r.next_u64() % 200U) - 100);
    const double err = std::fabs(det::log(x) - std::log(x)) / (std::fabs(std::log(x)) * 0x1p-52 + 0x1p-1074);
    if (err > worst) {
      worst = err;
      worst_x = x;
    }
  }
  CAPTURE(worst_x, worst);
  CHECK(worst <= 4.0);
  worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double x = (r.uniform01() - 0.5) * 1400.0;
    const double err = std::fabs(det::exp(x) - std::exp(x)) / (std::exp(x) * 0x1p-52 + 0x1p-1074);
    if (err > worst) {
      worst = err;
      worst_x = x;
    }
  }
  CAPTURE(worst_x, worst);
  CHECK(worst <= 4.0);
  worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double x = (r.uniform01() - 0.5) * std::ldexp(1.0, -static_cast<int>(r.next_u64() % 40U));
    if (x == 0.0) continue;
    const double err = std::fabs(det::expm1(x) - std::expm1(x)) / (std::fabs(std::expm1(x)) * 0x1p-52);
    if (err > worst) {
      worst = err;
      worst_x = x;
    }
  }
  CAPTURE(worst_x, worst);
  CHECK(worst <= 4.0);
}

TEST_CASE("det::sin_2pi / cos_2pi of a phase in cycles agree with sin/cos", "[sim][det]") {
  Xoshiro256ss r(9);
  double worst = 0.0;
  double worst_c = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double c = r.uniform01() * 8.0 - 4.0;
    // Reference: the phase reduced exactly to [-1/2, 1/2) cycles first, so that the libm argument is small
    // (where long double is double, as on armhf, 2 pi c for |c| ~ 4 alone would cost 2e-15).
    double cr = c - std::floor(c);
    if (cr >= 0.5) cr -= 1.0;
    const long double w = 2.0L * 3.141592653589793238462643383279502884L * static_cast<long double>(cr);
    const double e = std::fmax(std::fabs(det::sin_2pi(c) - static_cast<double>(std::sin(w))),
                               std::fabs(det::cos_2pi(c) - static_cast<double>(std::cos(w))));
    if (e > worst) {
      worst = e;
      worst_c = c;
    }
  }
  CAPTURE(worst_c, worst);
  CHECK(worst < 1e-15);  // 4e-16 seen against an 80-bit reference; the margin covers a double-only libm
  CHECK(det::sin_2pi(0.25) == 1.0);
  CHECK(det::cos_2pi(0.5) == -1.0);
}

TEST_CASE("frac_of_product keeps the phase exact for large sample indices", "[sim][det]") {
  // c = f tau0 = 0.37 / 100 and k = K / 2 up to 2^40: the exact fraction of c k from integers,
  // c = M 2^E (M < 2^53), so c k = M K 2^(E-1) and frac = (M K mod 2^(1-E)) / 2^(1-E).
  const double c = 0.37 / 100.0;
  int e = 0;
  const double mant = std::frexp(c, &e);  // c = mant 2^e, mant in [0.5, 1)
  const auto big_m = static_cast<std::uint64_t>(std::ldexp(mant, 53));
  const int shift = 53 - e + 1;  // c k = M K 2^-(shift)
  REQUIRE(shift > 0);
  REQUIRE(shift <= 64);
  for (std::uint64_t big_k : {1ULL, 3ULL, 2000001ULL, 8589934591ULL, 2199023255551ULL}) {
    // M K mod 2^shift with shift <= 64 is the wrapping 64-bit product, masked (no 128-bit type needed).
    const std::uint64_t prod = big_m * big_k;
    const std::uint64_t mask = shift >= 64 ? ~0ULL : (1ULL << shift) - 1U;
    const double fr = std::ldexp(static_cast<double>(prod & mask), -shift);
    const double k = static_cast<double>(big_k) / 2.0;
    CAPTURE(k, fr);
    CHECK(std::fabs(det::frac_of_product(c, k) - fr) < 1e-15);
  }
}
