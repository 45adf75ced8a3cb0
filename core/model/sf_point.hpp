// One measured structure-function value, as the fit and the SF -> PSD inverse consume it (SI units).
// Fill it from sf::Readout: order, tau_s, sf (rad^2), and either the variance of the estimate, its EDF, or
// the estimator's (m, count, decimation) so that an EDF can be computed from the model.
#pragma once

#include <cstdint>

namespace driftwatch::model {

struct SfPoint {
  unsigned order = 1;             // N = 1..4
  double tau_s = 0.0;             // tau = m tau0
  double sf = 0.0;                // D^N estimate, rad^2 (the raw second moment, sf::Readout::sf)
  double sf_var = 0.0;            // variance of the estimate, rad^4; 0: unknown (use edf or m/count)
  double edf = 0.0;               // equivalent degrees of freedom; 0: unknown
  std::uint64_t m = 0;            // tau / tau0 (for the EDF)
  std::uint64_t count = 0;        // increments averaged (sf::Readout::count)
  std::uint32_t decimation = 1;   // increment stride in samples (sf::RawEstimate::decimation)
  double mean = 0.0;              // mean N-th increment, rad (sf::Readout::mean), when has_mean
  bool has_mean = false;          // the fit then estimates the bias a1 from the order-1 means (docs/paper.md note 7)
};

}  // namespace driftwatch::model
