// Non-negative least squares on the normal equations: min |A x - b|^2 subject to x >= 0, given
// G = A^T A (k x k, row-major) and c = A^T b. The active-set algorithm of Lawson & Hanson (1974, "Solving
// Least Squares Problems", ch. 23, algorithm NNLS), written on G and c as in Bro & De Jong (1997, "A fast
// non-negativity-constrained least squares algorithm", J. Chemometrics 11:393): each passive-set subproblem
// is G_PP z_P = c_P, solved by Gaussian elimination with partial pivoting and a relative ridge of 1e-12 on
// the diagonal (columns that are numerically dependent stay solvable; the fit only needs start values).
// Used by the fit's start search (fit.hpp, FitOptions::grid_starts), where k is the number of amplitudes.
// Fixed capacity kMax, no heap; cost O(k^4) worst case (at most 3k + 3 outer and inner iterations, each a
// k x k solve). Columns should be scaled to comparable norms (the fit scales them to unit norm): the
// optimality tolerance is 1e-14 (1 + max |c_j|).
#pragma once

#include <cmath>
#include <cstddef>

namespace driftwatch::fit {

namespace nnls_detail {

// Solves M z = r (n x n, row-major, destroyed). False when a pivot is zero.
inline bool solve_small(double* m, double* r, std::size_t n, std::size_t stride, double* z) {
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t piv = col;
    for (std::size_t row = col + 1U; row < n; ++row) {
      if (std::fabs(m[row * stride + col]) > std::fabs(m[piv * stride + col])) piv = row;
    }
    if (!(std::fabs(m[piv * stride + col]) > 1e-300)) return false;
    if (piv != col) {
      for (std::size_t k = 0; k < n; ++k) {
        const double t = m[col * stride + k];
        m[col * stride + k] = m[piv * stride + k];
        m[piv * stride + k] = t;
      }
      const double t = r[col];
      r[col] = r[piv];
      r[piv] = t;
    }
    for (std::size_t row = col + 1U; row < n; ++row) {
      const double f = m[row * stride + col] / m[col * stride + col];
      for (std::size_t k = col; k < n; ++k) m[row * stride + k] -= f * m[col * stride + k];
      r[row] -= f * r[col];
    }
  }
  for (std::size_t i = n; i-- > 0U;) {
    double s = r[i];
    for (std::size_t k = i + 1U; k < n; ++k) s -= m[i * stride + k] * z[k];
    z[i] = s / m[i * stride + i];
  }
  return true;
}

}  // namespace nnls_detail

// x[0..k) receives the solution (0 where the constraint is active). Returns false when k > kMax.
template <std::size_t kMax>
bool nnls_normal(const double* g, const double* c, std::size_t k, double* x) {
  if (k > kMax) return false;
  bool passive[kMax] = {};
  for (std::size_t j = 0; j < k; ++j) x[j] = 0.0;
  double cmax = 0.0;
  for (std::size_t j = 0; j < k; ++j) cmax = std::fmax(cmax, std::fabs(c[j]));
  const double tol = 1e-14 * (1.0 + cmax);
  // z = solution of the passive subproblem (0 outside P); false if singular.
  auto solve_passive = [&](double* z) {
    std::size_t idx[kMax];
    std::size_t n = 0;
    for (std::size_t j = 0; j < k; ++j) {
      if (passive[j]) idx[n++] = j;
    }
    double m[kMax * kMax];
    double r[kMax];
    double s[kMax];
    for (std::size_t u = 0; u < n; ++u) {
      for (std::size_t v = 0; v < n; ++v) m[u * kMax + v] = g[idx[u] * k + idx[v]];
      m[u * kMax + u] *= 1.0 + 1e-12;
      r[u] = c[idx[u]];
    }
    for (std::size_t j = 0; j < k; ++j) z[j] = 0.0;
    if (!nnls_detail::solve_small(m, r, n, kMax, s)) return false;
    for (std::size_t u = 0; u < n; ++u) z[idx[u]] = s[u];
    return true;
  };
  const std::size_t limit = 3U * k + 3U;
  for (std::size_t outer = 0; outer < limit; ++outer) {
    // Gradient of -|A x - b|^2 / 2: w = c - G x.
    std::size_t best = k;
    double wmax = tol;
    for (std::size_t j = 0; j < k; ++j) {
      if (passive[j]) continue;
      double w = c[j];
      for (std::size_t v = 0; v < k; ++v) w -= g[j * k + v] * x[v];
      if (w > wmax) {
        wmax = w;
        best = j;
      }
    }
    if (best == k) break;
    passive[best] = true;
    for (std::size_t inner = 0; inner < limit; ++inner) {
      double z[kMax];
      if (!solve_passive(z)) {
        passive[best] = false;
        break;
      }
      bool all_positive = true;
      for (std::size_t j = 0; j < k; ++j) {
        if (passive[j] && z[j] <= 0.0) all_positive = false;
      }
      if (all_positive) {
        for (std::size_t j = 0; j < k; ++j) x[j] = z[j];
        break;
      }
      // Step towards z until the first passive variable reaches 0; it leaves the passive set.
      double alpha = 1.0;
      for (std::size_t j = 0; j < k; ++j) {
        if (passive[j] && z[j] <= 0.0) alpha = std::fmin(alpha, x[j] / (x[j] - z[j]));
      }
      for (std::size_t j = 0; j < k; ++j) {
        if (!passive[j]) continue;
        x[j] += alpha * (z[j] - x[j]);
        if (x[j] <= 1e-300) {
          x[j] = 0.0;
          passive[j] = false;
        }
      }
    }
  }
  return true;
}

}  // namespace driftwatch::fit
