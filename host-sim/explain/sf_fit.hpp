// explain's fits, done by the project's fit (core/fit, fit::fit_sf: weighted Levenberg-Marquardt on log
// parameters) with explain's data and model:
//
//   minimise chi2 = sum_i [(ln E_i(theta) + b_i - ln D_i) / s_i]^2
// with D_i the measured D^N(tau), E_i the expected measured value of the model over this record
// (expected_sf.hpp, given to the fit as FitOptions::model), s_i the standard deviation of ln D_i (from the
// Monte Carlo band, or an approximation before it exists) and b_i the estimator's bias in ln (Monte Carlo
// mean of ln D minus ln E; 0 before): FitOptions::ln_sd and ln_bias. bias_step.at is held at the caller's
// value (a change-point estimate, explain.hpp; FitOptions::fixed). Start values: core/fit's grid search
// (FitOptions::grid_starts = 4: time constants on the ladder's octaves, sinusoid f on 96 + 41 values,
// amplitudes by NNLS), `start` supplying amplitudes the search switches off. Bounds: gm_angle alpha and
// gm_rate beta within 1/(8 tau_max) .. 0.5/tau0 (a correlation time under two samples is white noise, which
// has components of its own), sinusoid f within 0.5/T .. 0.5/tau0.
// stderr: core/fit's (J^T W J)^-1 (the sandwich needs the closed forms, so not here), times
// sqrt(max(1, chi2/dof)); correlations between taus are ignored, so chi2 is a relative measure across models
// on the same data (explain.hpp calibrates its thresholds). Parameters the data cannot tell from zero come back
// as 0 with an infinite stderr (core/fit's `unresolved`).
// Cost: the grid (up to ~70 000 NNLS solves of <= 6 amplitudes for gm_angle + gm_rate + sinusoid at ~110
// points) and 4 LM runs of <= 60 iterations.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "explain/expected_sf.hpp"
#include "explain/record_sf.hpp"
#include "fit/fit.hpp"
#include "model/components.hpp"

namespace driftwatch::explain {

struct FitData {
  const std::vector<SfPoint>* points = nullptr;
  std::vector<double> sd_ln;    // per point
  std::vector<double> bias_ln;  // per point (may be empty: 0)
  RecordShape shape;
  // chi2 of the band's replicas with these sd (band.hpp, replica_chi2): what a correct model gives here.
  double replica_chi2_mean = 0.0;
  double replica_chi2_var = 0.0;
};

struct ModelFit {
  bool ok = false;
  fit::FitStatus status = fit::FitStatus::kNoComponents;
  std::vector<model::Component> components;
  model::Params params;
  model::Params stderr_si;       // same layout, the standard errors (0 for fixed parameters, inf unresolved)
  double chi2 = 0.0;
  std::size_t points = 0;
  std::size_t free_params = 0;   // the model's parameters (bias_step: 1), whether resolved or not
  double chi2_dof() const { return points > free_params ? chi2 / static_cast<double>(points - free_params) : 0.0; }
  double aic() const { return chi2 + 2.0 * static_cast<double>(free_params); }
  double bic() const;
};

// Bounds of one fit that replace fit_model's defaults: every entry > 0 of a component in the model (a
// resonance's beta, sigma and f0 around the rate's Welch band, periodogram.hpp resonance_start).
struct FitBounds {
  model::Params lower;
  model::Params upper;
};

// `fixed` holds bias_step.at when bias_step is in `components`, and any other parameter of a component in
// `components` whose value in `fixed` is non-zero (|value| is held, not fitted: bias_step's size, sinusoid f). `start` (optional): an earlier fit whose
// amplitudes seed components the start search switches off. `bounds` (optional): see FitBounds.
ModelFit fit_model(const std::vector<model::Component>& components, const FitData& data, const model::Params& fixed,
                   const model::Params* start = nullptr, const FitBounds* bounds = nullptr);

// Residuals (ln E + b - ln D) / s of a model on data; chi2 = sum of squares.
std::vector<double> residuals(const model::Params& params, const FitData& data);
double chi2_of(const model::Params& params, const FitData& data);

// Correlation rates (gm_angle alpha, gm_rate beta) are kept below kMaxRateTau0 / tau0 in the fit: a
// correlation time under two samples is white noise (white angle, white rate), which has components of its own.
inline constexpr double kMaxRateTau0 = 0.5;

// Number of free parameters of a component in the fit (bias_step: 1, its time is fixed).
std::size_t free_param_count(model::Component c);

std::string component_list(const std::vector<model::Component>& cs);

}  // namespace driftwatch::explain
