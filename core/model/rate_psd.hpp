// Power spectral density of the drift RATE of every model component.
//
// Convention (named, docs/paper.md note 4, STYLE.md point 2): TWO-SIDED, as a function of angular frequency
// omega (rad/s), normalised so that power = integral over -inf..inf of S(omega) d omega / (2 pi). With this
// measure S(omega) has the same value as the two-sided per-hertz PSD at f = omega / (2 pi); unit
// (rad/s)^2 / Hz. The one-sided per-hertz PSD of NIST SP 1065 is 2 S. The angle PSD of Eq. 11 is
// S_psi(omega) = S(omega) / omega^2.
//
//   arw               S = N^2                                       (Eq. 12: sigma_1^2)
//   bias_instability  S = B^2 / (2 pi f) = B^2 / |omega|            (IEEE Std 952, two-sided)
//   rrw               S = K^2 / omega^2                             (IEEE Std 952: (K / 2 pi)^2 / f^2)
//   gm_rate           S = 2 sigma^2 beta / (omega^2 + beta^2)
//   gm_angle          S = omega^2 * 2 sigma^2 alpha / (omega^2 + alpha^2)   (Eq. 13 is the angle PSD)
//   white_angle       S = omega^2 q^2 tau0 for |omega| < pi / tau0, else 0  (per-sample variance q^2)
//   filtered_arw      S = N^2 |H(omega)|^2, H = sinc(omega T / 2) the moving average of width T = 1 / inv_T
//   resonance         S = sigma^2 beta [1 / (beta^2 + (omega - w0)^2) + 1 / (beta^2 + (omega + w0)^2)], w0 = 2 pi f0
//                     (the transform of sigma^2 e^(-beta|t|) cos(w0 t); power sigma^2; half-power width beta / pi Hz)
//   sinusoid          a line: power A^2 / 2 at omega = +-2 pi f (see rate_line())
//   bias              a line at omega = 0 of power a1^2 (deterministic; not a PSD)
//   ramp, poly, bias_step: not stationary, no PSD (has_rate_psd() false)
#pragma once

#include <cmath>

#include "model/components.hpp"
#include "math_constants.hpp"

namespace driftwatch::model {

// True when the component is described by a continuous PSD (rate_psd) or a line (rate_line).
constexpr bool has_rate_psd(Component c) {
  return c == Component::kArw || c == Component::kBiasInstability || c == Component::kRrw ||
         c == Component::kGmRate || c == Component::kGmAngle || c == Component::kWhiteAngle ||
         c == Component::kFilteredArw || c == Component::kResonance;
}
constexpr bool has_rate_line(Component c) { return c == Component::kSinusoid || c == Component::kBias; }

// Two-sided rate PSD at omega (rad/s), (rad/s)^2/Hz; 0 for components without a continuous PSD.
// tau0_s is used by white_angle only (its band edge and per-sample normalisation).
inline double rate_psd(Component c, const double* p, double omega_rad_s, double tau0_s) {
  const double w = std::fabs(omega_rad_s);
  const double w2 = w * w;
  switch (c) {
    case Component::kArw: return p[0] * p[0];
    case Component::kBiasInstability: return p[0] * p[0] / w;
    case Component::kRrw: return p[0] * p[0] / w2;
    case Component::kGmRate: return 2.0 * p[0] * p[0] * p[1] / (w2 + p[1] * p[1]);
    case Component::kGmAngle: return w2 * 2.0 * p[0] * p[0] * p[1] / (w2 + p[1] * p[1]);
    case Component::kWhiteAngle: return (tau0_s > 0.0 && w < kPi / tau0_s) ? w2 * p[0] * p[0] * tau0_s : 0.0;
    case Component::kFilteredArw: {
      const double x = 0.5 * w / p[1];  // omega T / 2
      const double h = x < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x;
      return p[0] * p[0] * h * h;
    }
    case Component::kResonance: {
      const double w0 = 2.0 * kPi * p[2];
      const double b2 = p[1] * p[1];
      const double dm = w - w0;
      const double dp = w + w0;
      return p[0] * p[0] * p[1] * (1.0 / (b2 + dm * dm) + 1.0 / (b2 + dp * dp));
    }
    default: return 0.0;
  }
}

// Sum over the model's components with a continuous PSD.
inline double model_rate_psd(const Params& params, double omega_rad_s, double tau0_s) {
  double s = 0.0;
  for (std::size_t i = 0; i < kComponentCount; ++i) {
    const auto c = static_cast<Component>(i);
    if (params.present[i] && has_rate_psd(c)) s += rate_psd(c, params.value[i], omega_rad_s, tau0_s);
  }
  return s;
}

// The spectrum of the sampled angle x_k = Phi(k tau0) (the estimator's angle points) per unit lag, at
// theta = omega tau0 (rad per sample): S_x(theta) = sum_L r(L) e^{-i theta L}, r the autocovariance of the
// x_k (for stationary-increment components, of their increments divided by |1 - e^{i theta}|^2), i.e. the
// aliasing sum (1/tau0) sum_k S_psi((theta + 2 pi k) / tau0), S_psi = S / omega^2 the angle PSD (Eq. 11).
// The 1/omega^2 tail of S_psi (c = S at infinity: arw N^2, gm_angle 2 sigma^2 alpha) is summed exactly,
// sum_k 1 / (theta + 2 pi k)^2 = 1 / (4 sin^2(theta / 2)); the rest falls as 1/omega^3 or faster and is
// summed over |k| <= 64 (relative error ~1e-6). White angle gives q^2 (its PSD is band-limited: only k = 0).
// Lines (sinusoid, bias) are not included. theta must not be a multiple of 2 pi. Cost: 129 PSD evaluations.
inline double sampled_angle_psd(const Params& params, double theta, double tau0_s) {
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  const double c_inf = model_rate_psd(params, 1e12 / tau0_s, tau0_s);
  double s = 0.0;
  for (int k = -64; k <= 64; ++k) {
    const double w = (theta + kTwoPi * k) / tau0_s;
    if (w == 0.0) continue;
    s += (model_rate_psd(params, w, tau0_s) - c_inf) / (w * w);
  }
  const double sh = std::sin(0.5 * theta);
  return s / tau0_s + (sh != 0.0 ? c_inf * tau0_s / (4.0 * sh * sh) : 0.0);
}

// A spectral line of the rate: total power `power` ((rad/s)^2) split equally between +-omega.
struct RateLine {
  double omega_rad_s = 0.0;
  double power = 0.0;
};

inline RateLine rate_line(Component c, const double* p) {
  if (c == Component::kSinusoid) return {2.0 * kPi * p[1], 0.5 * p[0] * p[0]};
  if (c == Component::kBias) return {0.0, p[0] * p[0]};
  return {};
}

}  // namespace driftwatch::model
