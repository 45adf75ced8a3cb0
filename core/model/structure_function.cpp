#include "model/structure_function.hpp"

#include <cmath>
#include <complex>

#include "model/binomial.hpp"
#include "math_constants.hpp"

namespace driftwatch::model {
namespace {


bool finite(double v) { return std::isfinite(v); }

// e^{-x} - 1 + x - x^2/2 for x >= 0, accurate to a few ulps for every x (series below 0.5).
double expm1_minus_quadratic(double x) {
  if (x < 0.5) {
    double term = -x * x * x / 6.0;  // (-x)^3 / 3!
    double sum = 0.0;
    for (int k = 3; k < 40 && std::fabs(term) > 1e-18 * std::fabs(sum); ++k) {
      sum += term;
      term *= -x / static_cast<double>(k + 1);
    }
    return sum;
  }
  return std::expm1(-x) + x - 0.5 * x * x;
}

// e^{-z} - 1 + z - z^2/2 for complex z, |z| < 0.5 (series from z^3).
std::complex<double> complex_e3(std::complex<double> z) {
  std::complex<double> term = -z * z * z / 6.0;  // (-z)^3 / 3!
  std::complex<double> sum = 0.0;
  for (int k = 3; k < 40 && std::abs(term) > 1e-18 * std::abs(sum); ++k) {
    sum += term;
    term *= -z / static_cast<double>(k + 1);
  }
  return sum;
}

// F(z) = e^{-z} - 1 + z, or F(z) - z^2/2 when drop_quadratic (small |z| only, see resonance_sf_sum).
std::complex<double> resonance_kernel(std::complex<double> z, bool drop_quadratic) {
  if (std::abs(z) < 0.5) return complex_e3(z) + (drop_quadratic ? 0.0 : 0.5) * z * z;
  return std::exp(-z) - 1.0 + z;
}

// The resonance's variogram G(tau) = Re[2 sigma^2 / lambda^2 F(lambda tau)], lambda = beta - i w0: gm_rate's G
// with beta -> lambda, since G = 2 int_0^tau (tau - u) R(u) du is linear in R and
// R(u) = sigma^2 e^{-beta |u|} cos(w0 u) = Re[sigma^2 e^{-lambda |u|}].
// D^N = -sum_d r_d G(d tau). For N >= 2 the z^2/2 term of F is annihilated (sum r_d d^2 = 0): where every
// |lambda d tau| < 0.5 it is left out (series from z^3, no cancellation); elsewhere F itself is used at every d
// (one function for the whole sum, as the identity needs).
double resonance_sf_sum(const double* p, unsigned order, double tau) {
  const std::complex<double> lambda(p[1], -2.0 * kPi * p[2]);
  const std::complex<double> k = 2.0 * p[0] * p[0] / (lambda * lambda);
  const bool drop = order >= 2U && std::abs(lambda) * tau * static_cast<double>(order) < 0.5;
  std::complex<double> sum = 0.0;
  for (unsigned d = 1; d <= order; ++d) {
    sum += difference_autocorrelation(order, d) * resonance_kernel(lambda * (static_cast<double>(d) * tau), drop);
  }
  return -(k * sum).real();
}

// Variogram of white rate (PSD N^2) through a moving average of width T, per N^2: the angle increment over
// tau is the white rate weighted by box_tau * box_T / T (a trapezoid), whose squared integral is
// tau - T/3 for tau >= T and tau^2/T - tau^3/(3 T^2) for tau <= T.
double box_white_variogram(double tau, double t_window) {
  return tau >= t_window ? tau - t_window / 3.0 : tau * tau / t_window - tau * tau * tau / (3.0 * t_window * t_window);
}

// Sum_{d=1..N} r_d f(d), r_d = (-1)^d C(2N, N - d).
template <typename F>
double weighted_lag_sum(unsigned order, F f) {
  double s = 0.0;
  for (unsigned d = 1; d <= order; ++d) s += difference_autocorrelation(order, d) * f(static_cast<double>(d));
  return s;
}

}  // namespace

const char* to_string(SfStatus s) {
  switch (s) {
    case SfStatus::kOk: return "ok";
    case SfStatus::kBadOrder: return "order outside 1..4";
    case SfStatus::kBadTau: return "tau must be > 0 and finite";
    case SfStatus::kBadParam: return "invalid parameter value";
    case SfStatus::kNotStationary: return "D^N at this order depends on time (not a function of tau alone)";
  }
  return "unknown";
}

bool params_valid(Component c, const double* p) {
  const ComponentInfo& ci = info(c);
  for (std::size_t k = 0; k < ci.param_count; ++k) {
    if (!finite(p[k])) return false;
  }
  switch (c) {
    case Component::kBias:
    case Component::kRamp:
    case Component::kPoly:
      return true;
    case Component::kWhiteAngle:
    case Component::kArw:
    case Component::kBiasInstability:
    case Component::kRrw:
      return p[0] >= 0.0;
    case Component::kGmAngle:
    case Component::kGmRate:
    case Component::kSinusoid:
    case Component::kFilteredArw:
      return p[0] >= 0.0 && p[1] > 0.0;
    case Component::kBiasStep:
      return p[1] >= 0.0;
    case Component::kResonance:
      return p[0] >= 0.0 && p[1] > 0.0 && p[2] > 0.0;
    case Component::kCount:
      break;
  }
  return false;
}

unsigned min_order(Component c, const double* p) {
  switch (c) {
    case Component::kRamp: return p[0] == 0.0 ? 1U : 2U;
    case Component::kPoly: return p[1] != 0.0 ? 4U : (p[0] != 0.0 ? 3U : 1U);
    case Component::kRrw:
    case Component::kBiasInstability: return p[0] == 0.0 ? 1U : 2U;
    case Component::kBiasStep: return p[0] == 0.0 ? 1U : 0U;
    default: return 1U;
  }
}

double deterministic_sf(unsigned order, double a_n, double tau_s) {
  const double f = factorial(static_cast<int>(order) - 1);
  return f * f * a_n * a_n * std::pow(tau_s, 2.0 * static_cast<double>(order));
}

double sf_from_increment_autocorrelation(unsigned order, const double* r) {
  const int n1 = static_cast<int>(order) - 1;
  double s = 0.0;
  for (int k = -n1; k <= n1; ++k) {
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    s += sign * binomial(2 * n1, n1 + k) * r[k < 0 ? -k : k];
  }
  return s;
}

double sf_from_variogram(unsigned order, double tau_s, VariogramFn g, const void* ctx) {
  return -weighted_lag_sum(order, [&](double d) { return g(ctx, d * tau_s); });
}

SfValue component_sf(Component c, const double* p, unsigned order, double tau_s) {
  if (order < 1U || order > kMaxSfOrder) return {0.0, SfStatus::kBadOrder};
  if (!(tau_s > 0.0) || !finite(tau_s)) return {0.0, SfStatus::kBadTau};
  if (static_cast<std::size_t>(c) >= kComponentCount || !params_valid(c, p)) return {0.0, SfStatus::kBadParam};
  const unsigned lowest = min_order(c, p);
  if (lowest == 0U || order < lowest) return {0.0, SfStatus::kNotStationary};
  const double tau = tau_s;
  const int n = static_cast<int>(order);
  double v = 0.0;
  switch (c) {
    case Component::kBias:
      v = order == 1U ? p[0] * p[0] * tau * tau : 0.0;
      break;
    case Component::kRamp:
      v = order == 2U ? deterministic_sf(2U, p[0], tau) : 0.0;
      break;
    case Component::kPoly:
      if (order == 3U) v = deterministic_sf(3U, p[0], tau);  // a4 == 0 here (min_order)
      if (order == 4U) v = deterministic_sf(4U, p[1], tau);
      break;
    case Component::kWhiteAngle:
      v = binomial(2 * n, n) * p[0] * p[0];
      break;
    case Component::kArw:
      v = binomial(2 * n - 2, n - 1) * p[0] * p[0] * tau;
      break;
    case Component::kGmAngle: {
      // G(tau) = -2 sigma^2 expm1(-alpha tau): D^N = 2 sigma^2 sum r_d expm1(-alpha d tau).
      const double s2 = p[0] * p[0];
      const double a = p[1];
      v = 2.0 * s2 * weighted_lag_sum(order, [&](double d) { return std::expm1(-a * d * tau); });
      break;
    }
    case Component::kGmRate: {
      // G(tau) = 2 sigma^2/beta^2 (x - 1 + e^{-x}), x = beta tau = 2 sigma^2/beta^2 (x^2/2 + e3(x)) where
      // e3 = e^{-x} - 1 + x - x^2/2. The x^2 term is annihilated for N >= 2 (sum r_d d^2 = 0), so it is
      // left out there: no cancellation at beta tau << 1.
      const double s2 = p[0] * p[0];
      const double b = p[1];
      const double k = 2.0 * s2 / (b * b);
      v = -k * weighted_lag_sum(order, [&](double d) {
        const double x = b * d * tau;
        return (order == 1U ? 0.5 * x * x : 0.0) + expm1_minus_quadratic(x);
      });
      break;
    }
    case Component::kBiasInstability: {
      const double b2 = p[0] * p[0];
      v = b2 * tau * tau / kPi * weighted_lag_sum(order, [](double d) { return d * d * std::log(d); });
      break;
    }
    case Component::kRrw: {
      const double k2 = p[0] * p[0];
      v = k2 * tau * tau * tau / 6.0 * weighted_lag_sum(order, [](double d) { return d * d * d; });
      break;
    }
    case Component::kSinusoid: {
      const double w0 = 2.0 * kPi * p[1];
      const double amp = p[0] / w0;
      const double s = std::sin(0.5 * w0 * tau);
      v = amp * amp * std::ldexp(1.0, 2 * n - 1) * std::pow(s * s, static_cast<double>(n));
      break;
    }
    case Component::kBiasStep:
      v = 0.0;  // size == 0 only (min_order)
      break;
    case Component::kFilteredArw: {
      // Eq. 6 variogram form with G = N^2 box_white_variogram. tau >= T: every G(d tau) is on its line
      // d tau - T/3, and sum_d r_d = -C(2N, N)/2 gives C(2N-2, N-1) N^2 tau - C(2N, N) N^2 T / 6 (no
      // cancellation). N tau <= T (N >= 2): the tau^2/T term is annihilated (sum r_d d^2 = 0), leaving
      // N^2 tau^3 / (3 T^2) sum r_d d^3. Between: the direct sum (tau ~ T, terms of one size).
      const double n2 = p[0] * p[0];
      const double t_w = 1.0 / p[1];
      if (tau >= t_w) {
        v = n2 * (binomial(2 * n - 2, n - 1) * tau - binomial(2 * n, n) * t_w / 6.0);
      } else if (order >= 2U && static_cast<double>(order) * tau <= t_w) {
        v = n2 * tau * tau * tau / (3.0 * t_w * t_w) * weighted_lag_sum(order, [](double d) { return d * d * d; });
      } else {
        v = -n2 * weighted_lag_sum(order, [&](double d) { return box_white_variogram(d * tau, t_w); });
      }
      break;
    }
    case Component::kResonance:
      v = resonance_sf_sum(p, order, tau);
      break;
    case Component::kCount:
      return {0.0, SfStatus::kBadParam};
  }
  return {v, SfStatus::kOk};
}

double component_variogram(Component c, const double* p, double tau_s) {
  const double t = std::fabs(tau_s);
  if (t == 0.0) return 0.0;
  switch (c) {
    case Component::kWhiteAngle: return 2.0 * p[0] * p[0];
    case Component::kArw: return p[0] * p[0] * t;
    case Component::kGmAngle: return -2.0 * p[0] * p[0] * std::expm1(-p[1] * t);
    case Component::kGmRate: {
      const double x = p[1] * t;
      return 2.0 * p[0] * p[0] / (p[1] * p[1]) * (0.5 * x * x + expm1_minus_quadratic(x));
    }
    case Component::kBiasInstability: return -(p[0] * p[0] / kPi) * t * t * std::log(t);
    case Component::kRrw: return -p[0] * p[0] * t * t * t / 6.0;
    case Component::kFilteredArw: return p[0] * p[0] * box_white_variogram(t, 1.0 / p[1]);
    case Component::kResonance: {
      const std::complex<double> lambda(p[1], -2.0 * kPi * p[2]);
      return (2.0 * p[0] * p[0] / (lambda * lambda) * resonance_kernel(lambda * t, false)).real();
    }
    case Component::kSinusoid: {
      const double w0 = 2.0 * kPi * p[1];
      const double s = std::sin(0.5 * w0 * t);
      return 2.0 * (p[0] / w0) * (p[0] / w0) * s * s;
    }
    default: return 0.0;
  }
}

SfValue model_sf(const Params& params, unsigned order, double tau_s) {
  SfValue total;
  for (std::size_t i = 0; i < kComponentCount; ++i) {
    if (!params.present[i]) continue;
    const SfValue v = component_sf(static_cast<Component>(i), params.value[i], order, tau_s);
    if (!v.ok()) return v;
    total.value += v.value;
  }
  if (order < 1U || order > kMaxSfOrder) return {0.0, SfStatus::kBadOrder};
  if (!(tau_s > 0.0) || !finite(tau_s)) return {0.0, SfStatus::kBadTau};
  return total;
}

}  // namespace driftwatch::model
