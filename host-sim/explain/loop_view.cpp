#include "explain/loop_view.hpp"
#include "math_constants.hpp"

#include <cmath>

namespace driftwatch::explain {
namespace {
}  // namespace

loop::TransferFunction example_loop(const LoopSpec& spec) {
  const double wn = 2.0 * kPi * spec.natural_hz;
  const double num[3] = {1.0, 0.0, 0.0};
  const double den[3] = {1.0, 2.0 * spec.zeta * wn, wn * wn};
  loop::TransferFunction h;
  if (loop::make_transfer_function(num, 3, den, 3, h) != loop::TfStatus::kOk) return loop::TransferFunction{};
  return h;
}

LoopPrediction predict_loop(const model::Params& params, const LoopSpec& spec, double tau0_s) {
  const loop::LoopEffect e = loop::loop_effect(example_loop(spec), params, tau0_s);
  LoopPrediction out;
  out.status = e.status;
  if (e.status != loop::LoopStatus::kOk) {
    out.sigma2_random_rad2 = NAN;
    out.mean_rad = NAN;
    return out;
  }
  out.sigma2_random_rad2 = e.random.sigma2_yr_rad2;
  out.mean_rad = e.m_yd_rad;
  return out;
}

double measured_loop_ms(const std::vector<double>& rate, const std::vector<bool>& valid, const LoopSpec& spec,
                        double tau0_s) {
  const double wn = 2.0 * kPi * spec.natural_hz;
  const double settle_s = 10.0 / (spec.zeta * wn);
  const auto settle = static_cast<std::size_t>(settle_s / tau0_s);
  if (rate.size() < 3U * settle + 10U) return NAN;
  // Tustin: s = K (1 - z^-1) / (1 + z^-1), K = 2 / tau0.
  const double k = 2.0 / tau0_s;
  const double a0 = k * k + 2.0 * spec.zeta * wn * k + wn * wn;
  const double b0 = k * k / a0;
  const double b1 = -2.0 * k * k / a0;
  const double b2 = k * k / a0;
  const double a1 = (2.0 * wn * wn - 2.0 * k * k) / a0;
  const double a2 = (k * k - 2.0 * spec.zeta * wn * k + wn * wn) / a0;
  double x = 0.0;
  double x1 = 0.0;
  double x2 = 0.0;
  double y1 = 0.0;
  double y2 = 0.0;
  double last = 0.0;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < rate.size(); ++i) {
    const double r = (valid.empty() || valid[i]) ? rate[i] : last;
    last = r;
    x += r * tau0_s;
    const double y = b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    if (i >= settle) {
      sum += y * y;
      ++n;
    }
  }
  return sum / static_cast<double>(n);
}

}  // namespace driftwatch::explain
