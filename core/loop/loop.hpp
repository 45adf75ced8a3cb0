// The drift's effect on a control loop (paper §III). H(s) is the transfer function from the drift ANGLE
// Phi(s) to the loop output Y(s) (for a disturbance entering at the sensor of a unity-feedback loop with open
// loop G(s), H = 1 / (1 + G): an open loop of type k puts k zeros at the origin of H).
//
// Deterministic drift (Eq. 18-20): Phi_D(s) = a1 / s^2 + a2 / s^3 + 2 a3 / s^4 + 6 a4 / s^5 (Eq. 18, consistent
// with Eq. 2's a_k t^k / k), Y_D = Phi_D H (Eq. 19), m_YD = lim_{s->0} s Y_D(s) (Eq. 20). With
// z = zeros - poles of H at the origin and H0(0) = the ratio of the lowest non-zero coefficients, the term
// c_k H(s) / s^k tends to c_k H0(0) for z = k, to 0 for z > k, and is unbounded for z < k (c_k != 0). A bias
// step (bias_step) has the bias's final value. The theorem needs the remaining poles in the open left half
// plane (kUnstable otherwise). Sinusoid: zero mean, its output power goes to sigma_YR.
//
// Random drift (Eq. 21, with 1/(2 pi), docs/paper.md note 4): S_Y = S_psi |H(j omega)|^2 with the angle PSD
// S_psi = S_rate / omega^2 (rate_psd.hpp, two-sided), sigma_YR^2 = integral S_Y d omega / (2 pi), evaluated
// numerically on a logarithmic grid (omega from 1e-14 to 1e14 rad/s, 10 panels per e-fold, 8-point Gauss-
// Legendre). It is reported "unbounded" when a component's spectrum is not integrable through H: near 0,
// S_psi ~ omega^-p needs 2 z - p > -1 (p = 2 arw, gm_rate; 3 bias_instability; 4 rrw; 0 gm_angle,
// white_angle), at infinity S_psi ~ omega^-q needs 2 r + q > 1 (r = relative degree; q = 2 arw, gm_angle;
// 3 bias_instability; 4 rrw, gm_rate; white_angle is band-limited to pi / tau0). Sinusoid: (A/w0)^2 / 2
// |H(j w0)|^2 exactly.
//
// Total: sigma_Y^2 = sigma_YR^2 + m_YD^2.
#pragma once

#include <cstdint>

#include "loop/transfer_function.hpp"
#include "model/components.hpp"

namespace driftwatch::loop {

enum class LoopStatus : std::uint8_t {
  kOk = 0,
  kUnbounded,  // the error grows without bound (loop type too low for this drift)
  kUnstable,   // H has poles in the closed right half plane (besides the origin): no steady state
  kBadModel,   // invalid parameter values (negative amplitude, ...)
  kNeedsTau0,  // white_angle present but tau0_s <= 0
};

const char* to_string(LoopStatus s);

struct MeanError {
  LoopStatus status = LoopStatus::kOk;
  double m_yd_rad = 0.0;   // Eq. 20
  int zeros_net = 0;       // zeros - poles of H at the origin
};

struct RandomError {
  LoopStatus status = LoopStatus::kOk;
  double sigma2_yr_rad2 = 0.0;  // Eq. 21 with 1/(2 pi)
  model::Component culprit = model::Component::kCount;  // component that makes it unbounded
};

struct LoopEffect {
  MeanError mean;
  RandomError random;
  LoopStatus status = LoopStatus::kOk;  // the worse of the two
  double m_yd_rad = 0.0;
  double sigma_yr_rad = 0.0;
  double sigma_y_rad = 0.0;  // sqrt(sigma_YR^2 + m_YD^2)
};

MeanError steady_state_mean_error(const TransferFunction& h, const model::Params& model);
RandomError random_error_variance(const TransferFunction& h, const model::Params& model, double tau0_s);
LoopEffect loop_effect(const TransferFunction& h, const model::Params& model, double tau0_s);

}  // namespace driftwatch::loop
