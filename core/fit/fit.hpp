// Weighted nonlinear least squares of model components to multi-order structure-function estimates.
//
// Model: D^N(tau; theta) = sum over the chosen components of component_sf() (model/structure_function.hpp),
// each parameter fitted as theta = ln |p| (amplitudes and rates are positive; a1..a4 enter D^N squared, so
// the fit gives |a_k|: its sign lives in the mean increment, docs/paper.md note 7).
//
// Bias from the means: when the bias is fitted and order-1 points carry their mean increment (has_mean), a1 is
// the average of mean / tau over them (signed; docs/paper.md note 7: the mean first increment is a1 tau plus
// the noise's mean increment), held fixed in the D fit, with stderr = sd(mean increment) / tau under the
// fitted model. Without means, |a1| comes from a1^2 tau^2 in D^1, where it trades off against the random part.
//
// Ramp / poly with means (and a random component): fit_sf hands the fit to fit_sf_poly_means
// (fit/poly_means.hpp): the fitted a1..a4 signed, by generalised least squares on the mean increments with
// their exact finite-record covariance; the random part by this fit on the centred moments sf - mean^2.
//
// Sinusoid: with one in the set and grid_starts == 0, the start search below runs with grid_starts = 2 (its
// chi2 is rugged in f); its share of the sandwich covariance is exact (fit/sinusoid_share.hpp: fixed
// amplitude, random phase; noise x sinusoid term through model::sampled_angle_psd).
//
// Residuals and weights (per point i): an SF estimate is distributed as D chi2(nu_i) / nu_i, nu_i its EDF.
// The fit works on r_i = ln D_hat_i - [ln D_i(theta) + b(nu_i)] with b(nu) = psi(nu/2) - ln(nu/2) (the mean
// of ln chi2_nu / nu: no downward bias at small EDF) and weight 1 / psi'(nu/2) (its variance ~ 2 / nu).
// nu_i comes from the point: its `edf` if > 0; else 2 sf^2 / sf_var if sf_var > 0; else from (m, count,
// decimation) by stats::edf_sf (Greenhall & Riley 2003) with
// the noise type alpha = 1 - (local log-slope of the current model's D^N), re-evaluated every iteration.
// A point where a chosen component has no stationary D^N (min_order(), e.g. bias_instability at N = 1) is
// left out and counted in points_skipped.
//
// Algorithm: Levenberg-Marquardt with Marquardt's diagonal scaling (J^T W J + lambda diag) on theta;
// central-difference Jacobian (h = 1e-5 in theta); parameter bounds theta_init - 46 .. theta_init + 23
// (a factor 1e-20 .. 1e10): a parameter that ends at its lower bound, or whose share of the model
// (|d ln D / d ln p|) is below 1e-4 at every point, is flagged `unresolved` (the data cannot tell it from
// zero), gets an infinite stderr, is excluded from the covariance and, if an amplitude, is reported as 0. Standard errors: stderr(p) = p sqrt(C_jj),
// C = (J^T W J)^-1 at the solution (delta method from theta = ln p); chi2 / dof with dof = points - free
// parameters. The estimates of one record are correlated (overlapping increments, neighbouring taus, all
// orders from the same points), so the weighted fit's (J^T W J)^-1 would understate the errors: the
// covariance is the sandwich C = A^-1 B A^-1, A = J^T W J, B = J^T W Sigma W J, with Sigma_ab = Cov(ln D_a,
// ln D_b) computed from the fitted model (Gaussian increments, their cross-covariance from the components'
// variograms; pairs with m ratio beyond 8 are taken as uncorrelated unless a polynomial term is fitted, whose mean
// increments correlate all taus; Sigma is that of the reported model, so an unresolved amplitude is 0 in it and
// an unresolved bias keeps no pair). It needs (m, count, decimation) on
// every point; without them C = A^-1 (correlated_covariance false). Time constants (gm_angle alpha, gm_rate beta, sinusoid f) are started from a grid of
// 1 / tau over the data's tau range (each candidate refined by a short LM run, the best kept), amplitudes
// from the data: for each component the smallest value over the usable points that would make the
// component alone explain D_hat (an upper bound, halved) — i.e. read off where the data's slope matches it.
//
// Memory: fixed-size Eigen (kMaxFitParams x kMaxFitParams) and a Workspace of kMaxPoints entries inside
// the call frame (~75 KiB of stack, mostly the stored Jacobian); no heap (tests/fit checks with
// EIGEN_RUNTIME_NO_MALLOC). Cost per LM iteration: (2 P + 1) n component evaluations and one P x P LDLT;
// the sandwich covariance once at the end: O(n^2) pairs x O((N m_a + N m_b) / h) lags (~10-50 ms for
// 33 points to m = 1024; more with a non-zero polynomial term, where all pairs are kept: the lags of a pair
// grow with its m ratio); a1's stderr from the means one lag sum per order-1 point, out to 5 Gauss-Markov time
// constants (up to 10^6 lags: most of the paper model's ~0.5 s on a 10^6-sample record). docs/benchmarks.md
// has measured figures.
//
// Files: fit.cpp (this API: checks, start values, result), problem.hpp (slots, weights, model, chi2),
// levenberg_marquardt.hpp, grid_start.hpp (FitOptions::grid_starts), sandwich.hpp (the covariance),
// poly_means.hpp (the polynomial from the means), sets.cpp (paper/all/sensor), verdict.hpp (the status).
#pragma once

#include <cstddef>
#include <cstdint>

#include "model/components.hpp"
#include "model/sf_point.hpp"

namespace driftwatch::fit {

inline constexpr std::size_t kMaxFitParams = 12;
inline constexpr std::size_t kMaxPoints = 512;

// Which components to fit.
struct ComponentSet {
  bool on[model::kComponentCount] = {};
  void add(model::Component c) { on[static_cast<std::size_t>(c)] = true; }
  bool has(model::Component c) const { return on[static_cast<std::size_t>(c)]; }
};

// The paper's model (Eq. 14): bias + arw + gm_angle.
ComponentSet paper_set();
// "all": the IEEE Std 952 set white_angle + arw + bias_instability + rrw + bias + ramp.
ComponentSet all_set();
// "sensor": the IEEE Std 952 rate terms with the sensor's output filter, filtered_arw + bias_instability + rrw +
// bias: the filter models the first octaves, so they no longer bias the white rate's N (docs/model.md).
ComponentSet sensor_set();
// True for components the fit can fit (every component except bias_step).
bool fittable(model::Component c);

enum class FitStatus : std::uint8_t {
  kOk = 0,
  kNoComponents,      // empty set
  kNotFittable,       // a component the fit cannot fit (bias_step)
  kTooManyParams,     // more than kMaxFitParams parameters
  kTooManyPoints,     // more than kMaxPoints points
  kBadPoint,          // order outside 1..4, tau <= 0, sf <= 0 or not finite, negative variance or EDF
  kNoWeight,          // a point without sf_var, edf or (m, count)
  kTooFewPoints,      // usable points <= free parameters
  kNotConverged,      // iteration limit or damping limit reached with a non-zero gradient
  kSingular,          // J^T W J singular at the solution: parameters not separable by these data
};

const char* to_string(FitStatus s);

// A caller's model of the expected measured D^N in place of the stationary closed forms (e.g. a finite
// record's deterministic and low-frequency terms, host-sim/explain/expected_sf.hpp). It receives the whole
// parameter set (components may interact: deterministic terms are formed jointly) and returns D^N in rad^2,
// or a value <= 0 or not finite where the model is undefined. It must be pure and thread-safe (fits may run on
// several threads); the fit calls it O(iterations * points * params) times.
struct SfModelFn {
  double (*eval)(const void* context, const model::Params& params, unsigned order, double tau_s) = nullptr;
  const void* context = nullptr;
};

struct FitOptions {
  unsigned max_iterations = 300;
  double tolerance = 1e-10;  // relative chi2 change and scaled step for convergence

  // --- Used by driftlab explain only (host-sim/explain/sf_fit.cpp: the finite-record fit) and the tests ---
  // Everything below is optional and off by default; driftlab fit uses none of it.

  // The caller's model and weights.
  // The model: with `model.eval` set, every point is used (no min_order skip), the Jacobian is taken on the
  // whole model, and bias_step can be fitted when its `at` is fixed.
  SfModelFn model;
  // Per-point log-domain weights, arrays of `count` (the caller's, e.g. from a Monte Carlo band): ln_sd[i] the
  // standard deviation of ln D_hat_i (replaces sqrt(psi'(nu/2))), ln_bias[i] the mean of ln D_hat_i - ln D_i
  // (replaces psi(nu/2) - ln(nu/2); 0 when ln_sd is given without it and the point has no EDF information).
  const double* ln_sd = nullptr;
  const double* ln_bias = nullptr;

  // Held parameters and bounds.
  // Parameters held at a value (not fitted, not counted as free, stderr 0), e.g. bias_step.at from a
  // change-point estimate.
  bool fixed[model::kComponentCount][model::kMaxParams] = {};
  double fixed_value[model::kComponentCount][model::kMaxParams] = {};
  // Bounds (SI, > 0) replacing the defaults where set (> 0): amplitudes 1e-20..1e10 x start, time constants
  // 1/(100 tau_max)..100/tau_min.
  double lower[model::kComponentCount][model::kMaxParams] = {};
  double upper[model::kComponentCount][model::kMaxParams] = {};

  // Start search and steps (fit/grid_start.hpp, fit/levenberg_marquardt.hpp).
  // Earlier values of the components (e.g. the previous model's fit): used for amplitudes the start search
  // below switches off (only components present with amplitude > 0).
  const model::Params* prior = nullptr;
  // Start search over a grid of the time constants (grid_starts > 0; replaces the default 6-point grid; with a
  // sinusoid in the set the fit uses 2 when this is 0):
  // every component's D^N is linear in its squared amplitude, so for each grid point of the shape parameters
  // (gm_angle alpha, gm_rate beta: 1/tau at octave-spaced taus of the points, within the bounds; sinusoid f:
  // 96 log-spaced values in [0.5/tau_max, 0.45/tau_min] within the bounds, then 41 finer values around the 3
  // best) the amplitudes come from a non-negative least-squares solve of the weighted relative residuals
  // (nnls.hpp). Levenberg-Marquardt runs from the `grid_starts` best (distinct) grid points; the best result is
  // kept. Cost: grid size x (points x amplitudes^2) plus grid_starts LM runs.
  unsigned grid_starts = 0;
  // > 0: every Levenberg-Marquardt step limited to this in each ln p (elementwise), a crude trust region:
  // without it one step on a badly scaled start can send an amplitude to its lower bound, where it stays.
  double max_step = 0.0;
};

struct FitResult {
  FitStatus status = FitStatus::kNoComponents;
  std::size_t bad_point = 0;     // index of the offending point for kBadPoint / kNoWeight
  model::Params params;          // fitted values (SI)
  double stderr_si[model::kComponentCount][model::kMaxParams] = {};  // standard errors (SI)
  bool unresolved[model::kComponentCount][model::kMaxParams] = {};   // ended at the lower bound
  double chi2 = 0.0;
  double chi2_dof = 0.0;
  unsigned dof = 0;
  unsigned free_params = 0;
  std::size_t points_used = 0;
  std::size_t points_skipped = 0;  // not stationary for a chosen component
  unsigned iterations = 0;
  bool converged = false;
  bool correlated_covariance = false;  // stderr from the sandwich with the estimates' correlations
  bool bias_from_mean = false;         // a1 (signed) from the mean first increments, held in the D fit
  // The polynomial from the mean increments (poly_means.hpp; ramp or poly fitted, points with means):
  // bias/ramp/poly values signed, by generalised least squares on mean_rows means with residual mean_chi2
  // on mean_dof degrees of freedom; chi2, dof and points_used are then those of the random part's fit.
  bool poly_from_mean = false;
  unsigned mean_rows = 0;
  double mean_chi2 = 0.0;
  unsigned mean_dof = 0;
  // What chi2 may be under the fitted model (verdict.hpp): the estimates are correlated, so chi2 is close to
  // scale * chi2(edof) rather than chi2(dof) (Satterthwaite's two-moment match, from the sandwich's Sigma:
  // scale = tr(W Sigma) / n, edof = dof * tr(W Sigma)^2 / (n tr((W Sigma)^2)), W = diag(1 / var_i)). Without
  // the correlations (correlated_covariance false): scale 1, edof = dof.
  double chi2_scale = 1.0;
  double chi2_edof = 0.0;
  // Where the model misses: the points whose standardised residual |r_i| / sd_i exceeds kMisfitZ, their tau
  // range, orders (bit N-1) and the worst one (signed: > 0 the data above the model).
  std::size_t misfit_points = 0;
  double misfit_tau_lo_s = 0.0;
  double misfit_tau_hi_s = 0.0;
  unsigned misfit_orders = 0;
  double worst_z = 0.0;
  double worst_tau_s = 0.0;
  unsigned worst_order = 0;
};

// |standardised residual| beyond which a point counts in FitResult::misfit_points (3 sd: ~0.3 % of the
// points of a correct model).
inline constexpr double kMisfitZ = 3.0;

// Fits `set` to points[0..count). Returns out.status.
FitStatus fit_sf(const model::SfPoint* points, std::size_t count, const ComponentSet& set, const FitOptions& options,
                 FitResult& out);

// The EDF the fit uses for point p when it has neither edf nor sf_var: alpha from the local slope
// `slope` = d ln D / d ln tau of the model at the point.
double point_edf(const model::SfPoint& p, double slope);

}  // namespace driftwatch::fit
