// Gauss-Legendre quadrature on [a, b] with n <= kMaxGaussNodes nodes (nodes computed by Newton's method on
// the Legendre recurrence, to ~1e-15). Header-only, no heap.
#pragma once

#include "math_constants.hpp"

#include <cmath>
#include <cstddef>

namespace driftwatch::psd {

inline constexpr std::size_t kMaxGaussNodes = 32;

struct GaussRule {
  std::size_t n = 0;
  double x[kMaxGaussNodes] = {};  // nodes on [-1, 1]
  double w[kMaxGaussNodes] = {};  // weights, sum 2
};

inline GaussRule gauss_legendre(std::size_t n) {
  GaussRule g;
  if (n < 2U || n > kMaxGaussNodes) return g;  // n >= 2
  g.n = n;
  const double nd = static_cast<double>(n);
  for (std::size_t i = 0; i < (n + 1U) / 2U; ++i) {
    double z = std::cos(kPi * (static_cast<double>(i) + 0.75) / (nd + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0;
      double p1 = z;
      for (std::size_t k = 2; k <= n; ++k) {
        const double kd = static_cast<double>(k);
        const double p2 = ((2.0 * kd - 1.0) * z * p1 - (kd - 1.0) * p0) / kd;
        p0 = p1;
        p1 = p2;
      }
      dp = nd * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    // recompute derivative at the converged node
    double p0 = 1.0;
    double p1 = z;
    for (std::size_t k = 2; k <= n; ++k) {
      const double kd = static_cast<double>(k);
      const double p2 = ((2.0 * kd - 1.0) * z * p1 - (kd - 1.0) * p0) / kd;
      p0 = p1;
      p1 = p2;
    }
    dp = nd * (z * p1 - p0) / (z * z - 1.0);
    const double wi = 2.0 / ((1.0 - z * z) * dp * dp);
    g.x[i] = -z;
    g.w[i] = wi;
    g.x[n - 1U - i] = z;
    g.w[n - 1U - i] = wi;
  }
  return g;
}

// Integral of f over [a, b] with the rule g.
template <typename F>
double integrate(const GaussRule& g, double a, double b, F&& f) {
  const double h = 0.5 * (b - a);
  const double c = 0.5 * (b + a);
  double s = 0.0;
  for (std::size_t i = 0; i < g.n; ++i) s += g.w[i] * f(c + h * g.x[i]);
  return s * h;
}

}  // namespace driftwatch::psd
