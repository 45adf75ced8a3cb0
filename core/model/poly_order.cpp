#include "model/poly_order.hpp"

#include <cmath>

#include "stats/chi2.hpp"

namespace driftwatch::model {

double chi2_upper_quantile(double k, double p) { return stats::chi2_quantile(1.0 - p, k); }

PolyOrderResult identify_poly_order(const double* values, const double* variances, std::size_t windows,
                                    unsigned max_order, double false_alarm) {
  PolyOrderResult r;
  if (windows < 2U || max_order < 1U || max_order > 4U || !(false_alarm > 0.0 && false_alarm < 1.0)) return r;
  r.dof = static_cast<unsigned>(windows - 1U);
  r.chi2_limit = chi2_upper_quantile(static_cast<double>(r.dof), false_alarm);
  for (unsigned n = 0; n < max_order; ++n) {
    const double* v = values + n * windows;
    const double* s2 = variances + n * windows;
    double sw = 0.0;
    double swv = 0.0;
    for (std::size_t w = 0; w < windows; ++w) {
      if (!std::isfinite(v[w]) || !(s2[w] > 0.0) || !std::isfinite(s2[w])) return PolyOrderResult{};
      sw += 1.0 / s2[w];
      swv += v[w] / s2[w];
    }
    const double mean = swv / sw;
    double chi2 = 0.0;
    for (std::size_t w = 0; w < windows; ++w) chi2 += (v[w] - mean) * (v[w] - mean) / s2[w];
    r.chi2[n] = chi2;
  }
  r.valid = true;
  for (unsigned n = 0; n < max_order; ++n) {
    if (r.chi2[n] <= r.chi2_limit) {
      r.lowest_constant_order = n + 1U;
      r.max_rate_degree = n;
      break;
    }
  }
  return r;
}

}  // namespace driftwatch::model
