// Confidence intervals: NIST SP 1065 Eq. (45) checked through its defining property, coverage by
// simulation, and invalid input.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "stats/chi2.hpp"
#include "stats/estimate_ci.hpp"
#include "stats/interval.hpp"

using namespace driftwatch::stats;

TEST_CASE("sf_interval bounds are the chi-square quantiles of Eq. (45)", "[stats][interval]") {
  for (const double edf : {1.0, 3.7, 20.0, 782.03, 5e5}) {
    for (const double c : {0.5, kOneSigma, 0.9, 0.95}) {
      const Interval i = sf_interval(2.0, edf, c);
      CAPTURE(edf, c, i.low, i.high);
      REQUIRE(interval_valid(i));
      CHECK(i.edf == edf);
      CHECK(i.low < 2.0);
      CHECK(i.high > 2.0);
      // Defining property: P(chi2 <= 2 edf / high) = (1 - c)/2 and P(chi2 <= 2 edf / low) = (1 + c)/2.
      if (edf <= 1e5) {
        CHECK(std::fabs(chi2_cdf(2.0 * edf / i.high, edf) - 0.5 * (1.0 - c)) < 1e-12);
        CHECK(std::fabs(chi2_cdf(2.0 * edf / i.low, edf) - 0.5 * (1.0 + c)) < 1e-12);
      }
      const Interval dv = dev_interval(std::sqrt(2.0), edf, c);
      CHECK(std::fabs(dv.low / std::sqrt(i.low) - 1.0) < 1e-14);
      CHECK(std::fabs(dv.high / std::sqrt(i.high) - 1.0) < 1e-14);
    }
  }
}

TEST_CASE("sf_interval with a kept ChiQuantiles meets Eq. (45) as its (edf, confidence) change", "[stats][interval]") {
  // One cache through repeats and changes of edf, confidence and the estimate: every interval must still have
  // the defining property (so a stale quantile pair, kept for another edf or confidence, fails).
  struct Ask {
    double sf, edf, c;
  };
  const Ask asks[] = {{2.0, 20.0, 0.9},  {3.0, 20.0, 0.9},  {3.0, 20.0, 0.95}, {1.0, 3.7, 0.95},
                      {1.0, 3.7, 0.95},  {5.0, 782.03, 0.5}, {2.0, 20.0, 0.9}, {-1.0, 20.0, 0.9},
                      {2.0, 21.0, 0.9}};
  ChiQuantiles cache;
  for (const Ask& a : asks) {
    const Interval i = sf_interval(a.sf, a.edf, a.c, cache);
    CAPTURE(a.sf, a.edf, a.c, i.low, i.high);
    if (!(a.sf >= 0.0)) {
      CHECK_FALSE(interval_valid(i));
      continue;
    }
    REQUIRE(interval_valid(i));
    CHECK(std::fabs(chi2_cdf(a.sf * a.edf / i.high, a.edf) - 0.5 * (1.0 - a.c)) < 1e-12);
    CHECK(std::fabs(chi2_cdf(a.sf * a.edf / i.low, a.edf) - 0.5 * (1.0 + a.c)) < 1e-12);
    const Interval fresh = sf_interval(a.sf, a.edf, a.c);
    CHECK(i.low == fresh.low);
    CHECK(i.high == fresh.high);
  }
}

TEST_CASE("sf_interval covers the true value at the stated rate", "[stats][interval]") {
  // A variance estimated from nu iid Gaussians is sigma^2 chi2(nu)/nu exactly: the 68.3 % and 95 %
  // intervals must contain sigma^2 = 1 in 68.3 % and 95 % of 20000 trials (binomial sigma ~0.33 %).
  const std::uint64_t seed = 12345;
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int trials = 20000;
  for (const int nu : {3, 30}) {
    int in1 = 0;
    int in2 = 0;
    for (int t = 0; t < trials; ++t) {
      double s = 0.0;
      for (int k = 0; k < nu; ++k) {
        const double v = g(rng);
        s += v * v;
      }
      const double est = s / nu;
      const Interval a = sf_interval(est, nu, kOneSigma);
      const Interval b = sf_interval(est, nu, 0.95);
      in1 += (a.low <= 1.0 && 1.0 <= a.high) ? 1 : 0;
      in2 += (b.low <= 1.0 && 1.0 <= b.high) ? 1 : 0;
    }
    CAPTURE(nu, in1, in2);
    CHECK(std::fabs(in1 / static_cast<double>(trials) - kOneSigma) < 0.012);
    CHECK(std::fabs(in2 / static_cast<double>(trials) - 0.95) < 0.007);
  }
}

TEST_CASE("invalid interval input gives NaN bounds, never a plausible number", "[stats][interval]") {
  CHECK_FALSE(interval_valid(sf_interval(1.0, 0.0, 0.683)));
  CHECK_FALSE(interval_valid(sf_interval(1.0, -3.0, 0.683)));
  CHECK_FALSE(interval_valid(sf_interval(1.0, std::nan(""), 0.683)));
  CHECK_FALSE(interval_valid(sf_interval(1.0, 10.0, 0.0)));
  CHECK_FALSE(interval_valid(sf_interval(1.0, 10.0, 1.0)));
  CHECK_FALSE(interval_valid(sf_interval(-1.0, 10.0, 0.683)));
  CHECK_FALSE(interval_valid(sf_interval(std::numeric_limits<double>::infinity(), 10.0, 0.683)));
  CHECK_FALSE(interval_valid(dev_interval(-1.0, 10.0, 0.683)));
  CHECK(interval_valid(sf_interval(0.0, 10.0, 0.683)));  // a zero estimate has a zero-width interval
}


TEST_CASE("estimate_ci composes the EDF and both intervals", "[stats][interval]") {
  // OADEV-like estimate: order 2, m = 16, 969 increments, white rate.
  const double sf = 2.0 * 16.0 * 16.0 * 0.0619 * 0.0619;  // D^2 = 2 tau^2 sigma^2
  const double dev = 0.0619;
  const EstimateCi ci = estimate_ci(0, 2, 16, 969, 1, sf, dev, kOneSigma);
  const double edf = edf_sf(0, 2, 16, 969, 1);
  CHECK(ci.edf == edf);
  CHECK(ci.method == EdfCase::kBasicSum);
  CHECK(ci.sf.low == sf_interval(sf, edf, kOneSigma).low);
  CHECK(ci.dev.high == dev_interval(dev, edf, kOneSigma).high);
  // dev bounds are the square roots of the D^N bounds scaled by 1 / (C(2N-2, N-1) tau^2).
  CHECK(std::fabs(ci.dev.low / std::sqrt(ci.sf.low / (2.0 * 256.0)) - 1.0) < 1e-14);
  // Not admissible: fallback, still an interval, flagged by the method.
  const EstimateCi fb = estimate_ci(-1, 1, 16, 969, 1, 1.0, 1.0, kOneSigma);
  CHECK(fb.method == EdfCase::kFallback);
  CHECK(interval_valid(fb.sf));
  // No estimate: no interval.
  const EstimateCi none = estimate_ci(0, 2, 16, 0, 1, 0.0, 0.0, kOneSigma);
  CHECK(none.edf == 0.0);
  CHECK_FALSE(interval_valid(none.sf));
  CHECK_FALSE(interval_valid(none.dev));
}

TEST_CASE("mean_interval is mean -+ z sqrt(var / n) with z the normal quantile, NaN for invalid input", "[stats][interval]") {
  // Reference: Python's statistics.NormalDist().inv_cdf(0.975) = 1.9599639845400536; 1 -+ z * sqrt(4 / 16).
  const Interval i = mean_interval(1.0, 4.0, 16.0, 0.95);
  REQUIRE(interval_valid(i));
  CHECK(i.value == 1.0);
  CHECK(i.edf == 16.0);
  CHECK(i.low == Approx(0.020018007729973197).epsilon(1e-12));
  CHECK(i.high == Approx(1.9799819922700268).epsilon(1e-12));
  // A rounding-negative variance is a zero-width interval, not NaN.
  const Interval z = mean_interval(2.0, -1e-30, 3.0, 0.95);
  REQUIRE(interval_valid(z));
  CHECK(z.low == 2.0);
  CHECK(z.high == 2.0);
  CHECK_FALSE(interval_valid(mean_interval(1.0, 1.0, 0.5, 0.95)));  // fewer than one effective term
  CHECK_FALSE(interval_valid(mean_interval(std::nan(""), 1.0, 10.0, 0.95)));
  CHECK_FALSE(interval_valid(mean_interval(1.0, std::numeric_limits<double>::infinity(), 10.0, 0.95)));
  CHECK_FALSE(interval_valid(mean_interval(1.0, 1.0, 10.0, 1.0)));
  // sf_interval carries its estimate; an invalid input carries none.
  CHECK(sf_interval(2.5, 10.0, 0.95).value == 2.5);
  CHECK(sf_interval(2.5, 0.0, 0.95).value == 0.0);
}
