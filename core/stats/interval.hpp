// Chi-square confidence intervals for structure-function estimates and their deviations.
//
// NIST SP 1065 (Riley 2008) §5.3.2, Eq. (45): an estimate s^2 of a variance-like quantity with `edf`
// equivalent degrees of freedom (edf.hpp) gives, at confidence c (two-sided),
//     s^2 edf / chi2((1 + c)/2, edf)  <=  sigma^2  <=  s^2 edf / chi2((1 - c)/2, edf).
// D^N is such a quantity; "dev" (readout.hpp: sqrt(D^1), or sqrt(D^N / (C(2N-2, N-1) tau^2))) is the
// square root of one scaled by a constant, so its bounds are the square roots of the scaled bounds.
// Stable32's "Confidence Factor 0.683" is the one-sigma c = erf(1/sqrt 2) = 0.682689... (kOneSigma):
// with that value its printed bounds are matched (docs/stats.md).
//
// Invalid input (edf <= 0 or not finite, c outside (0, 1), negative or non-finite estimate) gives NaN
// bounds: never a number that looks right. No heap, no exceptions, no I/O.
#pragma once

#include <cmath>
#include <limits>

#include "stats/chi2.hpp"

namespace driftwatch::stats {

inline constexpr double kOneSigma = 0.68268949213708589717;  // erf(1/sqrt(2))

// The one interval type of the project: the estimate and the two-sided bounds for the TRUE value
// (low <= value <= high). Not valid (NaN bounds) until there is enough data; the health rules never raise a
// flag on an invalid interval.
struct Interval {
  double edf = 0.0;
  double low = std::numeric_limits<double>::quiet_NaN();
  double high = std::numeric_limits<double>::quiet_NaN();
  double value = 0.0;  // the estimate the bounds are about (0 when the input was invalid)
};

inline bool interval_valid(const Interval& i) { return std::isfinite(i.low) && std::isfinite(i.high); }

// The two chi-square quantiles of sf_interval() for one (edf, confidence), kept by a caller that asks again
// with the same pair (the daemon's axes evaluate in step: the same count, so the same EDF, at each check).
// Empty (NaN keys, equal to nothing) until first used.
struct ChiQuantiles {
  double edf = std::numeric_limits<double>::quiet_NaN();
  double confidence = std::numeric_limits<double>::quiet_NaN();
  double hi = 0.0;  // chi2_quantile((1 + confidence) / 2, edf)
  double lo = 0.0;  // chi2_quantile((1 - confidence) / 2, edf)
  // true: the quantiles from chi2_quantile_fast() (relative error <= 1e-9, chi2.hpp), for a caller whose edf
  // changes at nearly every call (the monitor's checks follow the live window's count).
  bool fast = false;
};

// CI of a variance-like estimate `sf` (e.g. D^N) with `edf` degrees of freedom, NIST SP 1065 Eq. (45); the
// quantiles from `cache` when it holds this (edf, confidence), else computed and kept there.
inline Interval sf_interval(double sf, double edf, double confidence, ChiQuantiles& cache) {
  Interval out;
  out.edf = edf;
  if (!(edf > 0.0) || !std::isfinite(edf) || !(confidence > 0.0 && confidence < 1.0) || !(sf >= 0.0) ||
      !std::isfinite(sf)) {
    return out;
  }
  out.value = sf;
  if (!(cache.edf == edf && cache.confidence == confidence)) {
    cache.hi = cache.fast ? chi2_quantile_fast(0.5 * (1.0 + confidence), edf) : chi2_quantile(0.5 * (1.0 + confidence), edf);
    cache.lo = cache.fast ? chi2_quantile_fast(0.5 * (1.0 - confidence), edf) : chi2_quantile(0.5 * (1.0 - confidence), edf);
    cache.edf = edf;
    cache.confidence = confidence;
  }
  const double chi_hi = cache.hi;
  const double chi_lo = cache.lo;
  if (!(chi_hi > 0.0) || !(chi_lo > 0.0)) return out;
  out.low = sf * edf / chi_hi;
  out.high = sf * edf / chi_lo;
  return out;
}

// The same without a cache.
inline Interval sf_interval(double sf, double edf, double confidence) {
  ChiQuantiles once;
  return sf_interval(sf, edf, confidence, once);
}

// CI of a deviation (the square root of a variance-like estimate): the square roots of sf_interval's bounds.
inline Interval dev_interval(double dev, double edf, double confidence) {
  Interval out = sf_interval(dev * dev, edf, confidence);
  if (!(dev >= 0.0)) {
    out.low = out.high = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  if (interval_valid(out)) {
    out.low = std::sqrt(out.low);
    out.high = std::sqrt(out.high);
  }
  return out;
}

// Normal CI of a mean `mean` with sample variance `var` over `n_eff` independent terms:
// mean -+ z_{(1+c)/2} sqrt(var / n_eff). For the mean of overlapping increments d^N at m, the monitor passes
// n_eff = count / (N m) (disjoint spans: conservative). n_eff < 1, a non-finite mean or variance, or c outside
// (0, 1) give NaN bounds. A negative variance (rounding of an exact zero) counts as 0.
inline Interval mean_interval(double mean, double var, double n_eff, double confidence) {
  Interval out;
  out.edf = n_eff;
  if (!(n_eff >= 1.0) || !std::isfinite(mean) || !std::isfinite(var) || !(confidence > 0.0 && confidence < 1.0)) return out;
  const double z = normal_quantile(1.0 - (1.0 - confidence) / 2.0);
  const double half = z * std::sqrt((var < 0.0 ? 0.0 : var) / n_eff);
  out.value = mean;
  out.low = mean - half;
  out.high = mean + half;
  return out;
}

}  // namespace driftwatch::stats
