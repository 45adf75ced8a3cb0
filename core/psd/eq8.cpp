#include "psd/eq8.hpp"

#include <cmath>
#include <limits>

#include "model/binomial.hpp"
#include "model/structure_function.hpp"
#include "psd/quadrature.hpp"
#include "math_constants.hpp"

namespace driftwatch::psd {
namespace {

double pow_int(double x, unsigned k) {
  double r = 1.0;
  for (unsigned i = 0; i < k; ++i) r *= x;
  return r;
}
}  // namespace

double sf_from_rate_psd(RatePsdFn s, const void* ctx, unsigned order, double tau_s, unsigned panels) {
  if (order < 1U || order > model::kMaxSfOrder || !(tau_s > 0.0) || !std::isfinite(tau_s) || panels < 2U) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const GaussRule g = gauss_legendre(16);
  const GaussRule g8 = gauss_legendre(8);
  const unsigned n2 = 2U * order;
  bool bad = false;
  auto f = [&](double u) {
    const double su = std::sin(u);
    const double v = pow_int(su, n2) * s(ctx, 2.0 * u / tau_s) / (u * u);
    if (!std::isfinite(v)) bad = true;
    return v;
  };
  // A convergent integrand ~ u^p (p > -1) near 0 leaves the smallest geometric panels negligible; a
  // (nearly) divergent one does not: that is reported as +inf, never as a number.
  double total = 0.0;
  double near_zero = 0.0;
  double hi = kPi;
  for (int j = 0; j < 60; ++j) {
    const double lo = 0.5 * hi;
    const double part = integrate(g, lo, hi, f);
    total += part;
    if (j >= 56) near_zero += std::fabs(part);
    hi = lo;
  }
  for (unsigned k = 1; k < panels; ++k) {
    total += integrate(g, kPi * static_cast<double>(k), kPi * static_cast<double>(k + 1U), f);
  }
  // Tail: mean of sin^(2N) times integral_{U}^{inf} S(2u/tau)/u^2 du = integral_0^1 S(2U/(t tau)) / U dt.
  const double big_u = kPi * static_cast<double>(panels);
  const double mean_sin = model::binomial(static_cast<int>(n2), static_cast<int>(order)) / pow_int(2.0, n2);
  auto tail = [&](double t) {
    const double v = s(ctx, 2.0 * big_u / (t * tau_s)) / big_u;
    if (!std::isfinite(v)) bad = true;
    return v;
  };
  double tail_sum = 0.0;
  double far = 0.0;
  hi = 1.0;
  for (int j = 0; j < 40; ++j) {
    const double lo = 0.5 * hi;
    const double part = integrate(g8, lo, hi, tail);
    tail_sum += part;
    if (j >= 36) far += std::fabs(part);
    hi = lo;
  }
  total += mean_sin * tail_sum;
  if (bad || !std::isfinite(total) || near_zero > 1e-7 * std::fabs(total) ||
      mean_sin * far > 1e-7 * std::fabs(total)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::ldexp(1.0, static_cast<int>(n2) - 1) * tau_s / kPi * total;
}

double sf_from_line(const model::RateLine& line, unsigned order, double tau_s) {
  if (line.omega_rad_s == 0.0) return order == 1U ? tau_s * tau_s * line.power : 0.0;
  const double s = std::sin(0.5 * line.omega_rad_s * tau_s);
  return std::ldexp(1.0, 2 * static_cast<int>(order)) * pow_int(s, 2U * order) /
         (line.omega_rad_s * line.omega_rad_s) * line.power;
}

namespace {
struct OneComponent {
  model::Component c;
  const double* p;
  double tau0_s;
};
double one_component_psd(const void* ctx, double omega) {
  const auto* o = static_cast<const OneComponent*>(ctx);
  return model::rate_psd(o->c, o->p, omega, o->tau0_s);
}
}  // namespace

double model_sf_eq8(const model::Params& params, unsigned order, double tau_s, double tau0_s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (order < 1U || order > model::kMaxSfOrder || !(tau_s > 0.0)) return nan;
  double total = 0.0;
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    if (!params.present[i]) continue;
    const auto c = static_cast<model::Component>(i);
    const double* p = params.value[i];
    if (!model::params_valid(c, p)) return nan;
    switch (c) {
      case model::Component::kBias:
        total += sf_from_line(model::rate_line(c, p), order, tau_s);  // = deterministic term at N = 1
        break;
      case model::Component::kRamp:
        if (order < 2U && p[0] != 0.0) return nan;
        if (order == 2U) total += model::deterministic_sf(2U, p[0], tau_s);
        break;
      case model::Component::kPoly:
        if ((order < 3U && (p[0] != 0.0 || p[1] != 0.0)) || (order == 3U && p[1] != 0.0)) return nan;
        if (order == 3U) total += model::deterministic_sf(3U, p[0], tau_s);
        if (order == 4U) total += model::deterministic_sf(4U, p[1], tau_s);
        break;
      case model::Component::kWhiteAngle:
        total += model::binomial(2 * static_cast<int>(order), static_cast<int>(order)) * p[0] * p[0];
        break;
      case model::Component::kSinusoid:
        total += sf_from_line(model::rate_line(c, p), order, tau_s);
        break;
      case model::Component::kBiasStep:
        if (p[0] != 0.0) return nan;
        break;
      default: {
        const OneComponent ctx{c, p, tau0_s};
        const double v = sf_from_rate_psd(one_component_psd, &ctx, order, tau_s);
        if (!std::isfinite(v)) return nan;
        total += v;
      }
    }
  }
  return total;
}

}  // namespace driftwatch::psd
