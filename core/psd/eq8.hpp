// Forward SF <- PSD: Eq. 8 by numerical integration, for any two-sided rate PSD (rate_psd.hpp convention).
//
//   D^N_random(tau) = 2^(2N) integral_{-inf..inf} sin^(2N)(omega tau / 2) S(omega) / omega^2 d omega / (2 pi)
//                   = 2^(2N-1) tau / pi * integral_0^inf sin^(2N)(u) S(2u / tau) / u^2 du        (u = omega tau/2)
//
// Convergence: at u -> 0 the integrand ~ u^(2N-2) S, so S ~ omega^-nu needs nu < 2N - 1 (the structure
// function's point (i): D^2 is finite for flicker (nu = 1) and rate random walk (nu = 2); D^1 is not);
// at u -> inf it needs S to grow slower than omega (white angle's omega^2 is band-limited, see rate_psd.hpp).
// Scheme: [0, pi] in 60 geometric sub-panels [pi 2^-(j+1), pi 2^-j] (integrable power-law singularities at 0),
// `panels` - 1 panels of width pi (the period of sin^(2N)), each with 16-point Gauss-Legendre; the tail
// [panels pi, inf) with sin^(2N) replaced by its mean C(2N, N) / 4^N and u = panels pi / t, t in (0, 1] in 40
// geometric sub-panels. Relative accuracy ~1e-6 for smooth power-law and Lorentzian PSDs (tests pin it
// against every closed form); cost ~ 16 (panels + 60) + 320 PSD evaluations.
//
// Eq. 8 with the deterministic term corrected by ((N-1)!)^2 (docs/paper.md note 1): model_sf_eq8().
#pragma once

#include "model/components.hpp"
#include "model/rate_psd.hpp"

namespace driftwatch::psd {

using RatePsdFn = double (*)(const void* ctx, double omega_rad_s);

// Random part of Eq. 8 for the rate PSD s (two-sided, omega). Returns +inf when the integral diverges
// detectably (non-finite integrand values), NaN for order outside 1..4 or tau <= 0.
double sf_from_rate_psd(RatePsdFn s, const void* ctx, unsigned order, double tau_s, unsigned panels = 256);

// A line of total power P at +-omega0: 2^(2N) sin^(2N)(omega0 tau/2) / omega0^2 * P (limit tau^2 P at N = 1,
// omega0 = 0; 0 for N >= 2, omega0 = 0).
double sf_from_line(const model::RateLine& line, unsigned order, double tau_s);

// The whole model by Eq. 8: continuous PSDs integrated numerically, lines exactly, the polynomial terms by
// the corrected deterministic term ((N-1)!)^2 a_N^2 tau^(2N) (bias, ramp, poly; a_M for M > N contributes
// time-dependent terms, reported as NaN), white_angle by its per-sample closed form C(2N, N) q^2 (its
// continuous PSD is not integrable without the band edge). NaN when a component is not stationary here.
double model_sf_eq8(const model::Params& params, unsigned order, double tau_s, double tau0_s);

}  // namespace driftwatch::psd
