// Power-law noise types, named by the exponent alpha of the RATE power spectral density S_rate(f) ∝ f^alpha.
//
// The drift rate Omega (rad/s) plays the role of the oscillator's fractional frequency y and the drift
// angle Phi (rad) the role of its phase x (docs/paper.md "Notation"), so alpha is exactly the alpha of the
// frequency-stability literature (NIST SP 1065, Riley 2008, §4.3 and Table 2; IEEE Std 1139): the angle
// PSD is S_angle(f) = S_rate(f) / (2 pi f)^2 ∝ f^(alpha - 2).
//
//   alpha  frequency-stability name        gyro / drift-model name (core/model/components.hpp)
//   +2     white PM                        white angle noise, quantisation: "white_angle" (q, rad)
//   +1     flicker PM                      flicker angle noise (not in the model table; seen in readout chains)
//    0     white FM                        white rate = angle random walk: "arw" (N, rad/s^0.5), Eq. 12 psi_1
//   -1     flicker FM                      flicker rate = bias instability: "bias_instability" (B, rad/s)
//   -2     random-walk FM                  rate random walk: "rrw" (K, rad/s^1.5)
//   -3, -4 flicker-walk / random-run FM    (only reachable by D^3, D^4; no model component)
//
// Structure-function slopes (docs/paper.md closed forms; Eq. 7-9): D^N(tau) ∝ tau^(1 - alpha) for
// 1 - 2N < alpha <= 0 (white rate: slope 1, bias instability: 2, rate random walk: 3); D^N is flat for
// white angle (C(2N, N) q^2) and grows like ln(tau) for flicker angle. D^N exists as a stationary
// quantity only for alpha > 1 - 2N (the condition alpha + 2N > 1 of Greenhall & Riley 2003).
//
// Components that are not power laws map to a range of alpha, depending on tau:
//  - "gm_angle" (Eq. 13, exponentially correlated ANGLE, correlation time 1/alpha_c): alpha = 0 for
//    tau << 1/alpha_c (the angle random-walks), +2 for tau >> 1/alpha_c (D^1 saturates at 2 sigma^2).
//  - "gm_rate" (Gauss-Markov bias, correlation time 1/beta): alpha = -2 for tau << 1/beta, 0 for tau >> 1/beta.
//  - "bias", "ramp", "poly": deterministic; a polynomial rate term of degree k-1 adds tau^(2k) to D^N for
//    N <= k and nothing for N > k (Eq. 8 with the correction of docs/paper.md note 1). A slope near 2N means
//    D^N is dominated by drift, not noise; no alpha describes it (see noise_id.hpp).
//  - "sinusoid": no power law (D^N oscillates in tau).
#pragma once

namespace driftwatch::stats {

inline constexpr int kAlphaWhiteAngle = 2;       // white PM
inline constexpr int kAlphaFlickerAngle = 1;     // flicker PM
inline constexpr int kAlphaWhiteRate = 0;        // white FM, angle random walk
inline constexpr int kAlphaFlickerRate = -1;     // flicker FM, bias instability
inline constexpr int kAlphaRateRandomWalk = -2;  // random-walk FM
inline constexpr int kAlphaMax = 2;              // highest alpha the statistics handle
inline constexpr int kAlphaMin = -6;             // lowest alpha the EDF handles (order 4 only)

// True when D^order is a stationary statistic for this noise (alpha + 2 order > 1), the condition of
// Greenhall & Riley 2003 for their EDF algorithm.
constexpr bool alpha_admissible(int alpha, unsigned order) {
  return alpha <= kAlphaMax && alpha >= kAlphaMin && order >= 1U && order <= 4U &&
         alpha + 2 * static_cast<int>(order) > 1;
}

// Short English name of a noise type ("white angle", ...), or "unknown".
constexpr const char* noise_name(int alpha) {
  switch (alpha) {
    case 2: return "white angle";
    case 1: return "flicker angle";
    case 0: return "white rate";
    case -1: return "flicker rate";
    case -2: return "rate random walk";
    case -3: return "flicker walk rate";
    case -4: return "random run rate";
    default: return "unknown";
  }
}

}  // namespace driftwatch::stats
