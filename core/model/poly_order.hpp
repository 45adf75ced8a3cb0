// Polynomial-order identification (Eq. 16-17, Eq. 9): a rate polynomial of degree d (highest coefficient
// a_{d+1}, Eq. 1) makes D^N and the mean N-th increment depend on time for N <= d and leaves them
// time-independent for N >= d + 1. So the lowest order N whose estimate is the same in every window of a
// record bounds the polynomial: only a_1..a_N can be non-zero (degree <= N - 1).
//
// Input: for each order N = 1..max_order and each of `windows` consecutive windows of equal length, one
// estimate at the same tau (D^N, or better the mean N-th increment, which carries the deterministic term
// alone, docs/paper.md note 7) and its variance. values[(N-1) * windows + w], same layout for variances.
// Test per order: chi^2 = sum_w (v_w - mean)^2 / var_w against the chi^2(windows - 1) quantile at
// `false_alarm` (stats::chi2_quantile).
#pragma once

#include <cstddef>

namespace driftwatch::model {

struct PolyOrderResult {
  bool valid = false;                 // inputs usable (windows >= 2, variances > 0, finite values)
  unsigned lowest_constant_order = 0; // 0: no order was time-independent (degree >= max_order)
  unsigned max_rate_degree = 0;       // lowest_constant_order - 1 (meaningful when lowest_constant_order > 0)
  double chi2[4] = {};                // per order
  double chi2_limit = 0.0;            // the quantile used
  unsigned dof = 0;
};

PolyOrderResult identify_poly_order(const double* values, const double* variances, std::size_t windows,
                                    unsigned max_order, double false_alarm = 1e-3);

// Upper quantile of chi^2 with k degrees of freedom: P(X > q) = p (core/stats/chi2.hpp).
double chi2_upper_quantile(double k, double p);

}  // namespace driftwatch::model
