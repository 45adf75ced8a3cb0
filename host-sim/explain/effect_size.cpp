#include "explain/effect_size.hpp"

#include <algorithm>
#include <cmath>

namespace driftwatch::explain {

double effect_size(model::Component c, const double* p, const RecordSf& base) {
  const RecordShape shape{base.tau0_s, static_cast<double>(base.samples) * base.tau0_s};
  double best = 0.0;
  for (const SfPoint& b : base.points) {
    const double e = expected_component_sf(c, p, b.order, b.tau_s, shape);
    const double span = static_cast<double>(b.order) * static_cast<double>(b.m);
    const double sd = std::sqrt(2.0 / std::max(1.0, static_cast<double>(b.count) / span));
    if (e > 0.0 && b.sf > 0.0) best = std::max(best, std::log1p(e / b.sf) / sd);
  }
  return best;
}

double amplitude_for_effect(model::Component c, double shape_param, double z, const RecordSf& base,
                            double shape_param2) {
  double lo = -40.0, hi = 10.0;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double p[model::kMaxParams] = {std::exp(mid), shape_param, shape_param2};
    if (effect_size(c, p, base) < z) lo = mid; else hi = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

RecordSf expected_record_sf(const model::Params& params, std::uint64_t samples, double tau0_s) {
  RecordSf out;
  out.tau0_s = tau0_s;
  out.samples = samples;
  const RecordShape shape{tau0_s, static_cast<double>(samples) * tau0_s};
  for (std::uint32_t m : half_octave_ladder(samples)) {
    for (unsigned n = 1; n <= kOrders; ++n) {
      const double tau = m * tau0_s;
      out.points.push_back({n, m, tau, expected_sf(params, n, tau, shape), samples + 1U - n * std::uint64_t{m}});
    }
  }
  return out;
}

}  // namespace driftwatch::explain
