// A bias step located in time (explain.hpp, step 4: bias_step against the record's own wander).
//
// A rate random walk, flicker or a Gauss-Markov rate lifts the long-tau D^2 and D^3 of every window alike;
// a single level shift lifts them only in the windows that straddle it (the D^N evidence of Eq. 16-17:
// Delta^2 Phi(t, tau) / tau is the difference of the mean rates over [t, t + tau) and [t + tau, t + 2 tau),
// so a step at t0 enters only the second increments with t < t0 < t + 2 tau).
//
// Statistic, per scale L (samples; L = n/16, n/32, ..., n/256, at least kMinScaleSamples):
//   d_L(k) = mean(rate[k, k + L)) - mean(rate[k - L, k)), the local step at sample k (= Delta^2 Phi / tau0 L);
//   sigma_L = the robust sd of d_L over the non-overlapping positions k = L, 2L, ..., i.e. sqrt(D^2(L tau0))
//             / (L tau0) of the record itself, from the median of |d_L| (/ 0.6745): one or two of those
//             positions hold the step, the median ignores them, so sigma_L is what the record's own
//             wander and noise give at that scale;
//   z_L = max_k |d_L(k)| / sigma_L, at k_L.
// The step is localised when max_L z_L >= kLocalisedZ: a wander of Gaussian increments reaches about
// sqrt(2 ln(n / L)) (3.3 for n / L = 256) however large its amplitude, a step grows with its size.
// Time: k_L at the best scale, refined at each finer scale within +-L of it while that scale stays
// localised. Size: d_L(k_L) at the best scale (signed).
// Cost: O(n) per scale with one prefix sum (5 scales); memory n + 1 doubles.
#pragma once

#include <cstddef>
#include <vector>

namespace driftwatch::explain {

// Threshold on the largest local step in robust sd (calibrated on the untouched ADIS16405 axes and the
// synthetic suite's controls, docs/validation-measured.md).
constexpr double kLocalisedZ = 10.0;
constexpr std::size_t kMinScaleSamples = 64;

struct LocalStep {
  bool valid = false;      // the record was long enough for at least one scale
  bool localised = false;  // z >= kLocalisedZ
  double z = 0.0;          // the largest |d_L| / sigma_L over the scales
  double at_s = 0.0;       // the step's time from the record's start
  double size_rad_s = 0.0; // d_L at the best scale (after minus before)
  double window_s = 0.0;   // L tau0 at the best scale
  double sigma_rad_s = 0.0;  // sigma_L at the best scale
};

// rate: rad/s, evenly sampled (missing samples already filled).
LocalStep locate_step(const std::vector<double>& rate_rad_s, double tau0_s);

}  // namespace driftwatch::explain
