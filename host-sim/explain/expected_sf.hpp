// The expected value of the measured D^N(tau) of a model over a record of finite length T: what the
// estimator (record_sf.hpp) returns on average, which the fit compares with the measurement.
//
// Stationary random components (white_angle, arw, gm_angle, gm_rate, sinusoid with random phase, and rrw,
// bias_instability for N >= 2) have D^N(tau) independent of T: model::component_sf (core/model). For the
// rest this file adds what a finite record does (docs/explain.md has the derivations):
//  - Deterministic terms (Eq. 1, Eq. 8): the record average over start times t in [0, L], L = T - N tau,
//        D^N_det = (1/L) int_0^L (d^N g(t))^2 dt,
//    g(t) = a2 t^2 / 2 (ramp) + size (t - at)_+ (bias_step), by 5-point Gauss-Legendre on the pieces between
//    the breakpoints at - j tau (exact: the integrand is a polynomial of degree <= 2 on each piece). For
//    N = 1 the bias enters as tau^2 a1^2 and g only through its variance over t (the cross term belongs to
//    the record mean, which a1 absorbs): D^1_det = tau^2 a1^2 + Var_t(d^1 g). So "bias a1" is the record's
//    mean drift rate, sign-free. With a ramp alone, D^2 = a2^2 tau^4, D^3 = 0 (Eq. 9, docs/paper.md note 1).
//  - rrw at N = 1 (divergent D^1, Omega(0) = 0 as driftsim generates it): the record average of
//    E[(d^1)^2] = K^2 (t tau^2 + tau^3 / 3), i.e. K^2 (tau^2 L / 2 + tau^3 / 3).
//  - bias_instability at N = 1: the flicker variogram with the record's own low cut-off omega_l = 2 pi / T
//    (slower components look like a bias and a1 absorbs them):
//        D^1 = (B^2 / pi) tau^2 F(omega_l tau),  F(a) = (1 - cos a) / a^2 + sin a / a - Ci(a)
//    (= int_a^inf 2 (1 - cos u) / u^3 du; F(a) ~ 3/2 - gamma - ln a for small a).
//    This is an approximation of what the Monte Carlo band generates (band.hpp: a stationary sum of OU rates,
//    poles from 1/T, 2 per decade, whose lowest pole also carries power below 1/T): on the unit test's
//    record (tests/explain, bias_instability at z = 10) the pole sum's D^1 is 1.10x this at tau = T/128,
//    1.29x at T/16 and 1.37x at T/11, its D^2 and D^3 0.99x the ideal law at T/128 and 0.88-0.92x at T/11.
//    The band's ln-bias term (FitData::bias_ln = band center - ln E, sf_fit.hpp) carries the difference into
//    the fit.
// Cost: O(N) per stationary component, O(N) Gauss-Legendre pieces for the deterministic part.
#pragma once

#include <cstdint>

#include "model/components.hpp"

namespace driftwatch::explain {

struct RecordShape {
  double tau0_s = 0.01;
  double duration_s = 0.0;  // T = samples * tau0
};

// Expected measured D^N(tau) (rad^2) of one component (p: its parameters, components.hpp units).
// Returns a negative number when the component cannot be evaluated (invalid parameters).
double expected_component_sf(model::Component c, const double* p, unsigned order, double tau_s,
                             const RecordShape& shape);

// Sum over the model's components (Eq. 15), with the deterministic part formed jointly.
double expected_sf(const model::Params& params, unsigned order, double tau_s, const RecordShape& shape);

// Cosine integral Ci(x), x > 0 (series for x <= 20, absolute error < 1e-8 there; asymptotic beyond).
double cosine_integral(double x);
// F(a) above.
double flicker_d1_factor(double a);

}  // namespace driftwatch::explain
