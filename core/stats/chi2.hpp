// Chi-square distribution: CDF and quantile for non-integer degrees of freedom (the EDF of a
// structure-function estimate is rarely an integer), plus the standard normal quantile they need.
//
// Method (chi2.cpp):
//  - regularised lower incomplete gamma P(a, x) (chi2_cdf(X, nu) = P(nu/2, X/2)): power series for
//    x < a + 1, Lentz continued fraction for the complement Q otherwise (Numerical Recipes §6.2;
//    A&S 6.5.29, 6.5.31); the prefactor x^a e^-x / Gamma(a) is formed as a (log1p(t) - t) + Stirling
//    remainder for a >= 20, so it stays accurate near x ~ a for a up to 1e5; ln Gamma by Lanczos below
//    (std::lgamma is not used: it writes the global signgam).
//  - quantile: Wilson-Hilferty start (A&S 26.4.17), then safeguarded Halley iterations on P (or on Q for
//    p > 1/2) inside a shrinking bracket; relative accuracy <= 1e-11 (measured worst 2.5e-12 against a
//    45-digit mpmath table, dof 0.5 .. 4e5, p 1e-6 .. 1 - 1e-6; the tests require <= 1e-10).
//  - for nu > 1e5 the Cornish-Fisher expansion A&S 26.4.18 (terms to nu^-1.5), whose truncation error is
//    below 1e-15 relative there (checked against mpmath at 40 digits).
// Cost: one quantile costs up to ~10 CDF evaluations of O(1 + sqrt(nu)) operations each (nu <= 1e5), or
// O(1) for nu > 1e5. No heap, no exceptions; invalid arguments give NaN.
//
// NIST SP 1065 (Riley 2008) §5.3.2, Eq. (45): a variance estimate s^2 with nu EDF has the confidence
// interval s^2 nu / chi2((1+c)/2, nu) <= sigma^2 <= s^2 nu / chi2((1-c)/2, nu); see interval.hpp.
#pragma once

namespace driftwatch::stats {

// Standard normal quantile: Phi^-1(p) for 0 < p < 1 (Acklam's rational start + one Halley step on erfc;
// ~1e-15 relative). NaN outside (0, 1).
double normal_quantile(double p);

// Regularised lower incomplete gamma P(a, x), a > 0, x >= 0. NaN for invalid arguments.
double gamma_p(double a, double x);
// Its complement Q(a, x) = 1 - P(a, x), computed directly (accurate when Q is small).
double gamma_q(double a, double x);

// Chi-square CDF: probability that a chi-square variable with `dof` degrees of freedom is <= x.
double chi2_cdf(double x, double dof);

// Chi-square quantile: the x with chi2_cdf(x, dof) = p, for 0 < p < 1 and dof > 0 (non-integer allowed).
// NaN for invalid arguments.
double chi2_quantile(double p, double dof);

// The same quantile at a fraction of the cost, for callers that ask for a new dof at every step (the monitor's
// checks, whose EDF follows the live window's count). Relative error <= 1e-9 against chi2_quantile() for
// p in [0.005, 0.995] and every dof > 0 (tests/stats/test_chi2.cpp checks the bound on a grid of dof 0.5 .. 1e6
// and p; measured worst 5.3e-10):
//  - dof >= kChi2FastCfDof (1000): the Cornish-Fisher expansion A&S 26.4.18 alone (truncation error 2.2e-10
//    at dof 1000 for p = 0.025 and 0.975, falling about as dof^-2.5);
//  - 20 <= dof < 1000: the same start (within 1e-4 there) and one Halley step on the exact CDF (one gamma_p or
//    gamma_q), which is cubic: 7e-13 at dof 20 for p = 0.025 and 0.975;
//  - dof < 20: chi2_quantile() itself.
// Cost: O(1) for dof >= 1000, one CDF evaluation (O(sqrt(dof))) for 20 <= dof < 1000, else chi2_quantile's.
inline constexpr double kChi2FastCfDof = 1000.0;
inline constexpr double kChi2FastHalleyDof = 20.0;
double chi2_quantile_fast(double p, double dof);

// Stable32 emulation, for comparison with Stable32 output ONLY (never for our own intervals).
// Stable32 1.5x/1.6x computes its inverse chi-square by an iterative method for dof <= 100 (agreeing with
// the exact value to ~4 digits; here: the exact quantile) and, for dof > 100, by A&S 26.4.17 with the
// normal quantile of A&S 26.2.22 — whose coefficient a1 = 0.27061 appears in Stable32 as 0.27601
// (A. Wallin, "Fun with chi-squared", 2020; reproduced here: with 0.27601 the Stable32 files in
// $DRIFTWATCH_DATA are matched to the printed digits, with 0.27061 they are not; see docs/stats.md).
double chi2_quantile_stable32(double p, double dof);

}  // namespace driftwatch::stats
