#include "explain/expected_sf.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "model/structure_function.hpp"
#include "math_constants.hpp"

namespace driftwatch::explain {
namespace {

constexpr double kEulerGamma = 0.57721566490153286061;

using model::Component;

double binom(unsigned n, unsigned k) {
  double c = 1.0;
  for (unsigned i = 1; i <= k; ++i) c = c * static_cast<double>(n - k + i) / static_cast<double>(i);
  return c;
}

struct Det {
  double a2 = 0.0;       // ramp, rad/s^2
  double step = 0.0;     // bias_step size, rad/s
  double step_at = 0.0;  // s
};

double g_angle(const Det& d, double t) {
  double g = 0.5 * d.a2 * t * t;
  if (d.step != 0.0 && t > d.step_at) g += d.step * (t - d.step_at);
  return g;
}

// d^N g(t) (Eq. 4).
double det_increment(const Det& d, unsigned order, double t, double tau) {
  double s = 0.0;
  for (unsigned j = 0; j <= order; ++j) {
    const double sign = ((order - j) % 2U == 0U) ? 1.0 : -1.0;
    s += sign * binom(order, j) * g_angle(d, t + static_cast<double>(j) * tau);
  }
  return s;
}

// Mean over t in [0, L] of (d^N g)^k for k = 1, 2 (5-point Gauss-Legendre per piece).
void det_moments(const Det& d, unsigned order, double tau, double len, double& m1, double& m2) {
  static const double kX[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                               0.9061798459386640};
  static const double kW[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};
  std::vector<double> br{0.0, len};
  if (d.step != 0.0) {
    for (unsigned j = 0; j <= order; ++j) {
      const double b = d.step_at - static_cast<double>(j) * tau;
      if (b > 0.0 && b < len) br.push_back(b);
    }
  }
  std::sort(br.begin(), br.end());
  double s1 = 0.0;
  double s2 = 0.0;
  for (std::size_t i = 0; i + 1 < br.size(); ++i) {
    const double a = br[i];
    const double b = br[i + 1];
    if (!(b > a)) continue;
    const double h = 0.5 * (b - a);
    const double c = 0.5 * (a + b);
    for (int k = 0; k < 5; ++k) {
      const double v = det_increment(d, order, c + h * kX[k], tau);
      s1 += kW[k] * h * v;
      s2 += kW[k] * h * v * v;
    }
  }
  m1 = len > 0.0 ? s1 / len : 0.0;
  m2 = len > 0.0 ? s2 / len : 0.0;
}

double det_sf(const Det& d, double a1, unsigned order, double tau, const RecordShape& shape) {
  const double len = std::max(shape.duration_s - static_cast<double>(order) * tau, shape.tau0_s);
  double m1 = 0.0;
  double m2 = 0.0;
  if (d.a2 != 0.0 || d.step != 0.0) det_moments(d, order, tau, len, m1, m2);
  if (order == 1U) return tau * tau * a1 * a1 + std::max(0.0, m2 - m1 * m1);
  return m2;
}

}  // namespace

double cosine_integral(double x) {
  if (!(x > 0.0)) return -HUGE_VAL;
  if (x <= 20.0) {
    // Ci(x) = gamma + ln x + sum_k (-x^2)^k / (2k (2k)!)
    double sum = 0.0;
    double term = 1.0;  // (-x^2)^k / (2k)!
    for (int k = 1; k < 60; ++k) {
      term *= -x * x / (static_cast<double>(2 * k - 1) * static_cast<double>(2 * k));
      const double add = term / static_cast<double>(2 * k);
      sum += add;
      if (std::fabs(add) < 1e-17 * (1.0 + std::fabs(sum))) break;
    }
    return kEulerGamma + std::log(x) + sum;
  }
  // Asymptotic: Ci(x) = f(x) sin x - g(x) cos x with f ~ (1/x)(1 - 2/x^2 + 24/x^4), g ~ (1/x^2)(1 - 6/x^2 + 120/x^4)
  const double y = 1.0 / (x * x);
  const double f = (1.0 - 2.0 * y + 24.0 * y * y - 720.0 * y * y * y) / x;
  const double g = y * (1.0 - 6.0 * y + 120.0 * y * y - 5040.0 * y * y * y);
  return f * std::sin(x) - g * std::cos(x);
}

double flicker_d1_factor(double a) {
  if (a < 1e-4) return 1.5 - kEulerGamma - std::log(a);  // error O(a^2)
  return (1.0 - std::cos(a)) / (a * a) + std::sin(a) / a - cosine_integral(a);
}

double expected_component_sf(Component c, const double* p, unsigned order, double tau_s, const RecordShape& shape) {
  switch (c) {
    case Component::kBias: {
      Det d;
      return det_sf(d, p[0], order, tau_s, shape);
    }
    case Component::kRamp: {
      Det d;
      d.a2 = p[0];
      return det_sf(d, 0.0, order, tau_s, shape);
    }
    case Component::kBiasStep: {
      Det d;
      d.step = p[0];
      d.step_at = p[1];
      return det_sf(d, 0.0, order, tau_s, shape);
    }
    case Component::kRrw:
      if (order == 1U) {
        const double len = std::max(shape.duration_s - tau_s, shape.tau0_s);
        return p[0] * p[0] * (tau_s * tau_s * len / 2.0 + tau_s * tau_s * tau_s / 3.0);
      }
      break;
    case Component::kBiasInstability:
      if (order == 1U) {
        const double wl = 2.0 * kPi / std::max(shape.duration_s, tau_s);
        return p[0] * p[0] / kPi * tau_s * tau_s * flicker_d1_factor(wl * tau_s);
      }
      break;
    default: break;
  }
  const model::SfValue v = model::component_sf(c, p, order, tau_s);
  return v.ok() ? v.value : -1.0;
}

double expected_sf(const model::Params& params, unsigned order, double tau_s, const RecordShape& shape) {
  double total = 0.0;
  Det d;
  double a1 = 0.0;
  bool det = false;
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    if (!params.present[i]) continue;
    const auto c = static_cast<Component>(i);
    const double* p = params.value[i];
    if (c == Component::kBias) {
      a1 = p[0];
      det = true;
    } else if (c == Component::kRamp) {
      d.a2 = p[0];
      det = true;
    } else if (c == Component::kBiasStep) {
      d.step = p[0];
      d.step_at = p[1];
      det = true;
    } else {
      const double v = expected_component_sf(c, p, order, tau_s, shape);
      if (v < 0.0) return -1.0;
      total += v;
    }
  }
  if (det) total += det_sf(d, a1, order, tau_s, shape);
  return total;
}

}  // namespace driftwatch::explain
