// D^N(tau) of every model component and of a whole model (a sum, Eq. 15), orders N = 1..4, SI units.
//
// Conventions (docs/model.md has the derivations):
//  - The data are angle points x_0 = 0, x_k = tau0 * sum_{i<=k} y_i of rate samples y_i that are interval
//    averages of the continuous rate (an integrating gyro; host-sim/sim's generators). Then x_k = Phi(k tau0)
//    - Phi(0) exactly and the D^N of the points at tau = m tau0 equals the continuous D^N(tau) below for
//    every component except white_angle, which is defined per sample (D^N = C(2N, N) q^2 for every m >= 1).
//  - Every stationary-increment component is evaluated from its (generalised) variogram
//    G(tau) = D^1(tau) by the Eq. 6 identity in its variogram form
//        D^N(tau) = - sum_{d=1..N} r_d G(d tau),   r_d = (-1)^d C(2N, N - d)           (Eq. 6, docs/paper.md note 5)
//    which for rrw and bias_instability holds with the generalised variogram (defined up to a polynomial of
//    degree < 2N in tau, which the sum annihilates for N >= 2); or by the direct closed form where it is
//    simpler and better conditioned:
//      white_angle   C(2N, N) q^2                                          (docs/paper.md closed forms)
//      arw           C(2N-2, N-1) N^2 tau                                  (Eq. 12, 14; docs/paper.md)
//      gm_angle      G = 2 sigma^2 (1 - exp(-alpha tau))                   (Eq. 13, 14)
//      gm_rate       G = 2 sigma^2 / beta^2 (beta tau - 1 + exp(-beta tau))
//      rrw           G = -K^2 |tau|^3 / 6             -> D^N = K^2 tau^3 / 6 sum r_d d^3        (N >= 2)
//      bias_instab.  G = -(B^2/pi) tau^2 ln tau       -> D^N = B^2 tau^2 / pi sum r_d d^2 ln d  (N >= 2)
//                    (two-sided S_rate(f) = B^2 / (2 pi f), i.e. S_rate(omega) = B^2 / |omega|; D^2 / (2 tau^2)
//                    = (2 ln 2 / pi) B^2, the IEEE Std 952 Allan plateau 0.664 B)
//      sinusoid      (A / w0)^2 2^(2N-1) sin^(2N)(w0 tau / 2), w0 = 2 pi f (random-phase average)
//      filtered_arw  G = N^2 (tau - T/3), tau >= T; N^2 (tau^2/T - tau^3/(3 T^2)), tau <= T (T = 1 / inv_T: white
//                    rate through a moving average of width T; tau >= T: N^2 [C(2N-2,N-1) tau - C(2N,N) T / 6])
//      resonance     G = Re[2 sigma^2 / lambda^2 (lambda tau - 1 + exp(-lambda tau))], lambda = beta - i w0,
//                    w0 = 2 pi f0: gm_rate's G with beta -> lambda (G is linear in the autocovariance
//                    sigma^2 e^(-beta|t|) cos(w0 t) = Re[sigma^2 e^(-lambda |t|)]); w0 = 0 is gm_rate
//      bias a1       N = 1: a1^2 tau^2; N >= 2: 0
//      ramp a2       N = 2: a2^2 tau^4; N >= 3: 0; N = 1 time-dependent        (Eq. 8 deterministic term,
//      poly a3, a4   N = 3: 4 a3^2 tau^6 (a4 = 0); N = 4: 36 a4^2 tau^8          ((N-1)!)^2 a_N^2 tau^(2N),
//                                                                                docs/paper.md note 1; Eq. 9)
//  - A component whose D^N at this order is not a function of tau alone (time-dependent polynomial terms of
//    higher degree, Eq. 16-17; the divergent D^1 of flicker rate and rate random walk; a bias step) gives
//    kNotStationary instead of a number.
//
// Cost: O(N) transcendental calls per component. No heap, no exceptions.
#pragma once

#include <cstdint>

#include "model/components.hpp"

namespace driftwatch::model {

inline constexpr unsigned kMaxSfOrder = 4;

enum class SfStatus : std::uint8_t {
  kOk = 0,
  kBadOrder,       // order outside 1..kMaxSfOrder
  kBadTau,         // tau <= 0 or not finite
  kBadParam,       // a parameter is negative, zero where it must be positive, or not finite
  kNotStationary,  // D^N at this order depends on more than tau (see above)
};

const char* to_string(SfStatus s);

struct SfValue {
  double value = 0.0;  // rad^2
  SfStatus status = SfStatus::kOk;
  bool ok() const { return status == SfStatus::kOk; }
};

// Parameters valid for the component (finite; amplitudes >= 0; alpha, beta, f > 0; a1..a4 any sign).
[[nodiscard]] bool params_valid(Component c, const double* p);

// The lowest order N at which the component's D^N is a function of tau alone, for these parameter values
// (ramp: 2 unless a2 == 0; poly: 3, or 4 if a4 != 0; rrw, bias_instability: 2; bias_step: never, 0).
unsigned min_order(Component c, const double* p);

// D^N(tau) of one component with parameters p[0..param_count) (SI, components.hpp), tau in s.
SfValue component_sf(Component c, const double* p, unsigned order, double tau_s);

// D^N(tau) of a model: the sum over its present components (Eq. 15). The first non-ok status wins.
SfValue model_sf(const Params& params, unsigned order, double tau_s);

// Eq. 8's deterministic term with the docs/paper.md note 1 correction: ((N-1)!)^2 a_N^2 tau^(2N).
double deterministic_sf(unsigned order, double a_n, double tau_s);

// Eq. 6 as printed (with docs/paper.md note 5): D^N(tau) = sum_{k=-(N-1)..N-1} (-1)^k C(2(N-1), N-1+k) R(|k| tau),
// from the first-increment autocorrelation r[k] = R_dPhi(k tau), k = 0..N-1.
double sf_from_increment_autocorrelation(unsigned order, const double* r);

// The component's (generalised) variogram G(tau) = E[(Phi(t + tau) - Phi(t))^2] of its RANDOM part, G(0) = 0,
// G(-tau) = G(tau): the quantity every D^N above is built from. For rrw (-K^2 |tau|^3 / 6) and
// bias_instability (-(B^2/pi) tau^2 ln|tau|) it is defined up to a polynomial, so it may only be combined
// with coefficient sets that annihilate polynomials of degree <= 1 (N-th differences with N >= 2).
// white_angle: 2 q^2 for tau != 0 (per sample). Deterministic components (bias, ramp, poly, bias_step): 0.
// Sinusoid: (A / w0)^2 (1 - cos(w0 tau)) (random phase). Used for the covariance between SF estimates.
double component_variogram(Component c, const double* p, double tau_s);

// The variogram form of Eq. 6 for a function G(tau) with G(0) = 0: D^N(tau) = -sum_{d=1..N} r_d G(d tau).
using VariogramFn = double (*)(const void* ctx, double tau_s);
double sf_from_variogram(unsigned order, double tau_s, VariogramFn g, const void* ctx);

}  // namespace driftwatch::model
