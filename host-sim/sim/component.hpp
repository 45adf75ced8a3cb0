// One generator per model component (the classes behind sim::Synth). Each returns, for interval
// k = 1, 2, ... of length h (internal sample period), the exact average of its drift rate over
// ((k-1) h, k h], in rad/s; docs/driftsim.md gives every definition with its derivation.
// Two ways to ask: step() one interval at a time, add_block() up to kBlock intervals at once (Synth's block
// path, synth.hpp: the deviates drawn with Normal::fill, no virtual call per sample). Both give the same
// values from the same draws, so a generator may be driven by either, or by both in turn.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "model/components.hpp"
#include "sim/rng.hpp"
#include "sim/synth.hpp"

namespace driftwatch::sim {

class Generator {
 public:
  virtual ~Generator() = default;
  // Average rate over interval k (k >= 1, called with k = 1, 2, 3, ... in order).
  virtual double step(std::uint64_t k) = 0;
  // Intervals k0, k0 + 1, ..., k0 + n - 1 (n <= kBlock, next in order): adds each one's average to y[i],
  // the value step(k0 + i) would return, bit for bit. Default: n calls of step().
  virtual void add_block(std::uint64_t k0, double* y, std::size_t n);
};

// The most intervals one add_block() call takes (the generators' scratch is sized for it at construction).
inline constexpr std::size_t kBlock = 256;

// Exact discretisation of a stationary Ornstein-Uhlenbeck rate (variance sigma^2, rate constant beta)
// over a step h: the joint Gaussian of (rate at the end, integral over the step) given the rate at the start.
struct OuRateKernel {
  double decay = 0.0;        // a = exp(-beta h)
  double mean_gain = 0.0;    // (1 - a) / beta: E[integral | rate0] = rate0 * mean_gain
  double l11 = 0.0;          // Cholesky factor of the innovation covariance
  double l21 = 0.0;
  double l22 = 0.0;
  double sigma = 0.0;        // stationary standard deviation (start state)
  static OuRateKernel make(double sigma, double beta, double h);
};

// Builds the generator of component `c` with parameters p[0..param_count) (already validated) for step h.
std::unique_ptr<Generator> make_generator(model::Component c, const double* p, double h,
                                          std::uint64_t stream_seed, double flicker_low_hz, double flicker_high_hz,
                                          unsigned flicker_poles_per_decade, DrawMode draws);

// The flicker (bias_instability) poles used for a band: beta_i = 2 pi f_low 10^(i / poles_per_decade),
// i = 0, 1, ..., up to the first f_i >= f_high; each an OU rate with variance B^2 ln(10^(1/ppd)) / pi (docs/driftsim.md).
std::vector<double> flicker_pole_rates(double f_low_hz, double f_high_hz, unsigned poles_per_decade);
double flicker_pole_variance(double b_rad_s, unsigned poles_per_decade);

}  // namespace driftwatch::sim
