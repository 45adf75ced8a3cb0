// Likelihood tests on the means of the rate over W equal windows (explain.hpp, step 4), for explanations the
// structure functions cannot tell apart: their points are strongly correlated across tau and orders, so a
// chi2 difference between two models that both fit the long-tau rise is not a likelihood ratio; the window
// means' joint Gaussian likelihood, with each hypothesis' exact covariance, is.
//
// Data: mu_w, w = 0..W-1, the mean rate over window w of length Tw = T / W. Every hypothesis has a free
// constant (profiled by generalised least squares) and white window noise of variance `noise`
// (= D^1_random(Tw) / Tw^2 of the model's remaining random part, given by the caller).
//  - single step at a known time (bias_step): mu_w = c + s h_w, h_w the fraction of window w after the step;
//  - rate random walk K W(t) from t = 0: Cov_ij = K^2 (a_min(i,j) + Tw / 2) for i != j, K^2 (a_i + Tw / 3)
//    for i = j, a_i = i Tw (window averages of a Brownian motion);
//  - Gauss-Markov rate (stationary, variance sigma^2, rate beta), b = beta Tw:
//    Cov_ii = sigma^2 2 (b - 1 + e^-b) / b^2, Cov_ij = sigma^2 (1 - e^-b)^2 e^(-b (|i-j| - 1)) / b^2.
// Amplitudes (K^2, sigma^2) and beta are maximised over grids (then golden-section in ln amplitude).
#pragma once

#include <cstddef>
#include <vector>

namespace driftwatch::explain {

std::vector<double> window_means(const std::vector<double>& rate, std::size_t windows);

// Gaussian log-likelihood of mu under covariance `cov` (row-major W x W) with an unknown constant mean
// profiled out; -inf when cov is not positive definite.
double profiled_lnl(const std::vector<double>& mu, std::vector<double> cov);

struct StepVsRrw {
  double lnl_step = 0.0;
  double lnl_rrw = 0.0;
  bool valid = false;
};
// 32 windows; step at step_at_s (from the record's start).
StepVsRrw step_vs_rrw(const std::vector<double>& rate, double tau0_s, double noise, double step_at_s);

struct GmVsRrw {
  double lnl_gm = 0.0;
  double lnl_rrw = 0.0;
  double beta = 0.0;     // 1/s, the maximum-likelihood beta of the Gauss-Markov hypothesis
  double sigma = 0.0;    // rad/s
  bool valid = false;
};
// 64 windows; noise_gm / noise_rrw: the window noise under each hypothesis (each candidate fit's own random
// part without the candidate component).
GmVsRrw gm_vs_rrw(const std::vector<double>& rate, double tau0_s, double noise_gm, double noise_rrw);

}  // namespace driftwatch::explain
