// The comparison rules: a live estimate, given as its confidence interval, against the reference model.
// Pure functions of numbers; the caller computes the interval (core/stats: EDF of the structure-function
// estimate, chi-square interval, stats::Interval) and the model value (core/model: D^N(tau) of the reference fit).
#pragma once

#include "health/flags.hpp"
#include "stats/interval.hpp"

namespace driftwatch::health {

// For a structure function (a variance-like, positive quantity): how many times larger than the reference
// the true value must be, with the whole confidence interval above it, to be degraded / a fault.
// Only excess noise is flagged: less noise than the calibration is not a drift fault.
struct RatioBand {
  double degraded_ratio = 2.0;  // > 1
  double fault_ratio = 4.0;     // >= degraded_ratio
};

// For a signed quantity (a drift rate, a ramp): how far outside the reference value the interval must lie.
struct AbsBand {
  double degraded = 0.0;  // > 0, in the quantity's unit
  double fault = 0.0;     // >= degraded
};

// Excess of a variance-like estimate over the reference: the interval's LOWER bound is compared, so a
// flag is raised only when the data prove the excess at the interval's confidence.
// An invalid interval (not enough data yet) never raises.
inline Level classify_excess(const stats::Interval& ci, double reference, const RatioBand& band) {
  if (!stats::interval_valid(ci) || !(reference > 0.0)) return Level::kNominal;
  if (ci.low > band.fault_ratio * reference) return Level::kFault;
  if (ci.low > band.degraded_ratio * reference) return Level::kDegraded;
  return Level::kNominal;
}

// Distance of the interval from the reference (0 when the interval contains it), against the band.
inline Level classify_offset(const stats::Interval& ci, double reference, const AbsBand& band) {
  if (!stats::interval_valid(ci)) return Level::kNominal;
  double distance = 0.0;
  if (ci.low > reference) distance = ci.low - reference;
  if (ci.high < reference) distance = reference - ci.high;
  if (distance > band.fault) return Level::kFault;
  if (distance > band.degraded) return Level::kDegraded;
  return Level::kNominal;
}

// A count of bad events among `total` in one evaluation: any -> degraded, a fraction above
// `fault_fraction` -> fault.
inline Level classify_count(unsigned long long bad, unsigned long long total, double fault_fraction) {
  if (bad == 0ULL) return Level::kNominal;
  const double denom = total == 0ULL ? 1.0 : static_cast<double>(total);
  return static_cast<double>(bad) / denom > fault_fraction ? Level::kFault : Level::kDegraded;
}

}  // namespace driftwatch::health
