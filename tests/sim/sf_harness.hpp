// Test harness for the synthesis tests: the production estimator (core/sf) run on generated rates, and
// the model D^N(tau) written out independently from closed forms (docs/paper.md "Closed forms that follow",
// Eq. 6 in its variogram form, and the derivations in docs/driftsim.md). Nothing here calls the generators' internals.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "sf/tau_ladder.hpp"

namespace driftwatch::testing {

inline double choose(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * static_cast<double>(n - k + i) / static_cast<double>(i);
  return c;
}

// D^N(tau) = sum_{k=-N..N} (-1)^k C(2N, N+k) G(|k| tau) for a (generalised) covariance G; with a variogram V
// (G = -V/2) this is D^N = -sum_{d=1..N} (-1)^d C(2N, N+d) V(d tau).
template <class F>
double sf_from_variogram(unsigned order, double tau, F v) {
  const int n = static_cast<int>(order);
  double s = 0.0;
  for (int d = 1; d <= n; ++d) s -= ((d % 2 == 0) ? 1.0 : -1.0) * choose(2 * n, n + d) * v(static_cast<double>(d) * tau);
  return s;
}

inline constexpr double kPiTest = 3.14159265358979323846;

// ---- closed forms, SI (rad^2) ----
inline double sf_white_angle(unsigned order, double q) { return choose(2 * static_cast<int>(order), static_cast<int>(order)) * q * q; }
inline double sf_arw(unsigned order, double n, double tau) {
  return choose(2 * static_cast<int>(order) - 2, static_cast<int>(order) - 1) * n * n * tau;
}
inline double sf_gm_angle(unsigned order, double sigma, double alpha, double tau) {
  return sf_from_variogram(order, tau, [&](double s) { return 2.0 * sigma * sigma * (1.0 - std::exp(-alpha * s)); });
}
inline double sf_gm_rate(unsigned order, double sigma, double beta, double tau) {
  // V(s) = E[(int_0^s Omega)^2] = 2 sigma^2 / beta^2 (beta s - 1 + exp(-beta s)); expm1 keeps small beta s exact.
  return sf_from_variogram(order, tau, [&](double s) {
    const double x = beta * s;
    const double v = x < 1e-3 ? x * x / 2.0 - x * x * x / 6.0 + x * x * x * x / 24.0 : x + std::expm1(-x);
    return 2.0 * sigma * sigma / (beta * beta) * v;
  });
}
// White rate N^2 through a moving average of width T, by brute force (not the library's closed form): the N-th
// angle increment weights the white rate by K = (sum_j c_j 1[s in (0, j tau)]) * box_T / T, so D^N = N^2 int K^2.
// On a grid of step ds that divides tau and T (both given as whole numbers of cells), the unfiltered kernel is
// constant per cell and K is linear per cell, so Simpson's rule per cell, ds/3 (Ka^2 + Ka Kb + Kb^2), is exact:
// agreement to rounding (~1e-12).
inline double sf_filtered_arw_numeric(unsigned order, double n, std::size_t box_cells, std::size_t tau_cells,
                                      double ds) {
  const std::size_t cells = order * tau_cells;
  std::vector<double> k0(cells, 0.0);
  // Delta^N Phi(t) = sum_{j=0..N} c_j Phi(t + j tau), c_j = (-1)^(N-j) C(N, j); Phi(t + j tau) - Phi(t) carries
  // the rate on (t, t + j tau]: weight sum_{j: s < j tau} c_j at offset s (the c_0 term cancels: sum c_j = 0).
  for (std::size_t i = 0; i < cells; ++i) {
    double w = 0.0;
    for (unsigned j = 1; j <= order; ++j) {
      const double c = ((order - j) % 2U == 0U ? 1.0 : -1.0) * choose(static_cast<int>(order), static_cast<int>(j));
      if (i < j * tau_cells) w += c;
    }
    k0[i] = w;
  }
  // K at the grid points p ds - T, p = 0 .. cells + box: (1/T) int_v^{v+T} k0 = (1/box) sum of k0 over cells [p - box, p).
  double run = 0.0;
  double prev = 0.0;
  double total = 0.0;
  const auto box = static_cast<double>(box_cells);
  for (std::size_t q = 1; q <= cells + box_cells; ++q) {
    if (q - 1U < cells) run += k0[q - 1U];
    if (q > box_cells && q - 1U - box_cells < cells) run -= k0[q - 1U - box_cells];
    const double kv = run / box;
    total += ds / 3.0 * (prev * prev + prev * kv + kv * kv);
    prev = kv;
  }
  return n * n * total;
}
// rrw, N >= 2: generalised covariance K^2 |s|^3 / 12 (its D^2 = 2 K^2 tau^3 / 3, i.e. AVAR = K^2 tau / 3).
inline double sf_rrw(unsigned order, double k, double tau) {
  return sf_from_variogram(order, tau, [&](double s) { return -k * k * s * s * s / 6.0; });
}
// rrw, N = 1, started at Omega(0) = 0: E[(Phi(t+tau) - Phi(t))^2] = K^2 (t tau^2 + tau^3 / 3), averaged over
// the increment start times t = j tau0, j = 0..n - m (n rate samples give n + 1 angle points).
inline double sf1_rrw_started(double k, double tau0, std::size_t n, std::uint32_t m) {
  const double tau = static_cast<double>(m) * tau0;
  const double t_mean = static_cast<double>(n - m) / 2.0 * tau0;
  return k * k * (t_mean * tau * tau + tau * tau * tau / 3.0);
}
// Ideal flicker rate (two-sided S(f) = B^2 / (2 pi f)), N >= 2: generalised covariance (B^2 / 2 pi) s^2 ln s.
inline double sf_flicker_ideal(unsigned order, double b, double tau) {
  return sf_from_variogram(order, tau, [&](double s) { return -b * b / kPiTest * s * s * std::log(s); });
}
// ---- the production estimator on rate samples, quantised finely so quantisation is negligible ----
struct SfTable {
  std::vector<std::uint32_t> m;
  std::vector<std::vector<double>> d;       // d[N-1][level], rad^2
  std::vector<std::vector<double>> mean;    // mean increment, rad
  std::vector<std::vector<std::uint64_t>> count;
};

// lsb = max|y| 2^-30 (counts within +-2^30; the rounding error is ~1e-9 of the largest rate).
inline SfTable estimate_sf(const std::vector<double>& y, double tau0, std::uint32_t m_max, unsigned max_order) {
  double ymax = 0.0;
  for (double v : y) ymax = std::fmax(ymax, std::fabs(v));
  const double lsb = ymax > 0.0 ? ymax * std::ldexp(1.0, -30) : 1.0;
  SfTable t;
  t.m.resize(sf::octave_count(m_max));
  sf::octave_ladder(m_max, t.m.data(), t.m.size());
  sf::Config cfg;
  cfg.kind = sf::InputKind::kRateCounts;
  cfg.max_order = max_order;
  cfg.m_list = t.m.data();
  cfg.m_count = t.m.size();
  struct alignas(16) Block {
    unsigned char b[16];
  };
  std::vector<Block> storage((sf::Estimator::state_bytes(cfg) + 15U) / 16U);
  sf::Estimator est;
  if (est.init(cfg, storage.data(), storage.size() * sizeof(Block)) != sf::ConfigStatus::kOk) return t;
  for (double v : y) est.push(static_cast<std::int64_t>(std::nearbyint(v / lsb)));
  const sf::Scale scale{tau0, lsb * tau0};
  t.d.assign(max_order, std::vector<double>(t.m.size()));
  t.mean = t.d;
  t.count.assign(max_order, std::vector<std::uint64_t>(t.m.size()));
  for (unsigned n = 1; n <= max_order; ++n) {
    for (std::size_t l = 0; l < t.m.size(); ++l) {
      const sf::Readout r = sf::read(est.cumulative(l, n), scale);
      t.d[n - 1][l] = r.sf;
      t.mean[n - 1][l] = r.mean;
      t.count[n - 1][l] = r.count;
    }
  }
  return t;
}

// Chi-square quantile, Wilson-Hilferty (1931): nu (1 - 2/(9 nu) + z sqrt(2/(9 nu)))^3; within ~1% for nu >= 3.
inline double chi2_quantile(double nu, double z) {
  const double a = 2.0 / (9.0 * nu);
  const double c = 1.0 - a + z * std::sqrt(a);
  return c > 0.0 ? nu * c * c * c : 1e-12 * nu;  // tiny nu, lower tail: the interval is open above
}

}  // namespace driftwatch::testing
