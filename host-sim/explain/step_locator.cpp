#include "explain/step_locator.hpp"

#include <algorithm>
#include <cmath>

namespace driftwatch::explain {
namespace {

// Median of |x| over a normal sample is 0.6745 sd.
constexpr double kMadToSd = 1.0 / 0.6744897501960817;
// Scales n / 2^k for k = kFirstScaleLog2 .. kLastScaleLog2: the coarsest keeps 15 non-overlapping positions
// for the robust sd, the finest resolves the step's time to n / 256.
constexpr unsigned kFirstScaleLog2 = 4;
constexpr unsigned kLastScaleLog2 = 8;

struct Scan {
  double z = 0.0;
  std::size_t at = 0;
  double d = 0.0;
  double sigma = 0.0;
};

// d_L(k) from the prefix sums cum (cum[i] = sum of rate[0, i)).
double local_step(const std::vector<double>& cum, std::size_t k, std::size_t len) {
  const double l = static_cast<double>(len);
  return ((cum[k + len] - cum[k]) - (cum[k] - cum[k - len])) / l;
}

// Largest |d_L(k)| / sigma_L for k in [lo, hi] (clipped to [L, n - L]).
Scan scan(const std::vector<double>& cum, std::size_t len, std::size_t lo, std::size_t hi) {
  Scan s;
  const std::size_t n = cum.size() - 1U;
  std::vector<double> grid;
  const std::size_t stride = std::max<std::size_t>(1U, len / 4U);
  for (std::size_t k = len; k + len <= n; k += stride) grid.push_back(std::fabs(local_step(cum, k, len)));
  if (grid.size() < 12U) return s;
  const auto mid = grid.begin() + static_cast<std::ptrdiff_t>(grid.size() / 2U);
  std::nth_element(grid.begin(), mid, grid.end());
  s.sigma = *mid * kMadToSd;
  if (!(s.sigma > 0.0)) return s;
  lo = std::max(lo, len);
  hi = std::min(hi, n - len);
  for (std::size_t k = lo; k <= hi; ++k) {
    const double d = local_step(cum, k, len);
    const double z = std::fabs(d) / s.sigma;
    if (z > s.z) {
      s.z = z;
      s.at = k;
      s.d = d;
    }
  }
  return s;
}

}  // namespace

LocalStep locate_step(const std::vector<double>& rate, double tau0_s) {
  LocalStep out;
  const std::size_t n = rate.size();
  std::vector<double> cum(n + 1U, 0.0);
  for (std::size_t i = 0; i < n; ++i) cum[i + 1U] = cum[i] + rate[i];
  std::vector<std::size_t> lens;
  for (unsigned k = kFirstScaleLog2; k <= kLastScaleLog2; ++k)
    if ((n >> k) >= kMinScaleSamples) lens.push_back(n >> k);
  if (lens.empty()) return out;
  Scan best;
  std::size_t best_i = 0;
  for (std::size_t i = 0; i < lens.size(); ++i) {
    const Scan s = scan(cum, lens[i], 0, n);
    if (s.z > best.z) {
      best = s;
      best_i = i;
    }
  }
  if (!(best.sigma > 0.0)) return out;
  out.valid = true;
  out.z = best.z;
  out.localised = best.z >= kLocalisedZ;
  out.size_rad_s = best.d;
  out.window_s = static_cast<double>(lens[best_i]) * tau0_s;
  out.sigma_rad_s = best.sigma;
  std::size_t at = best.at;
  for (std::size_t i = best_i + 1U; i < lens.size(); ++i) {
    const std::size_t prev = lens[i - 1U];
    const Scan s = scan(cum, lens[i], at > prev ? at - prev : 0U, at + prev);
    if (s.z < kLocalisedZ) break;
    at = s.at;
  }
  out.at_s = static_cast<double>(at) * tau0_s;
  return out;
}

}  // namespace driftwatch::explain
