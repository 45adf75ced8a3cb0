// The fit's problem: parameter slots theta = ln |p|, the points with their weights, the model (closed forms
// or the caller's, FitOptions::model) and chi2 with its normal equations (fit.hpp: residuals, weights,
// central-difference Jacobian, bounds). Internal to core/fit.
#pragma once

#include <Eigen/Dense>
#include <cstddef>

#include "fit/fit.hpp"
#include "model/components.hpp"
#include "model/sf_point.hpp"

namespace driftwatch::fit::detail {

using model::Component;
using Mat = Eigen::Matrix<double, static_cast<int>(kMaxFitParams), static_cast<int>(kMaxFitParams)>;
using Vec = Eigen::Matrix<double, static_cast<int>(kMaxFitParams), 1>;

constexpr double kLowerSpan = 46.0;  // e^-46 ~ 1e-20
constexpr double kUpperSpan = 23.0;  // e^23 ~ 1e10
constexpr double kH = 1e-5;            // central-difference step in theta

struct Slot {
  Component c;
  std::size_t k;  // parameter index within the component
};

struct Workspace {
  // Parameters.
  std::size_t np = 0;
  Slot slot[kMaxFitParams];
  double lo[kMaxFitParams];
  double hi[kMaxFitParams];
  bool active[kMaxFitParams];
  bool fixed[kMaxFitParams];  // held at its value (a1 from the mean increments)
  // Points.
  std::size_t n = 0;
  const model::SfPoint* pts = nullptr;
  bool usable[kMaxPoints];
  double y[kMaxPoints];      // ln sf
  double nu_fixed[kMaxPoints];  // > 0: EDF known from the point
  // At the solution, for the sandwich covariance.
  double jac[kMaxPoints][kMaxFitParams];
  double var[kMaxPoints];  // variance of ln D_hat used as weight
  double dmod[kMaxPoints];
  const ComponentSet* set = nullptr;
  const FitOptions* opt = nullptr;
  model::Params base;  // the set's components present, parameters held by FitOptions::fixed at their values
};

// Component parameters from theta (held parameters from w.base, others zero).
void fill_params(const Workspace& w, const Vec& theta, model::Params& p);
// D of one component at point pt (0 if not ok); of all present components.
double comp_sf(const model::Params& p, Component c, const model::SfPoint& pt, double tau_scale = 1.0);
double total_sf(const model::Params& p, const model::SfPoint& pt, double tau_scale = 1.0);
// The fit's model: the closed forms, or the caller's (FitOptions::model).
inline bool custom_model(const Workspace& w) { return w.opt->model.eval != nullptr; }
double model_total(const Workspace& w, const model::Params& p, const model::SfPoint& pt, double tau_scale = 1.0);
// D of component c alone under the fit's model (0 where undefined).
double comp_model(const Workspace& w, const model::Params& p, Component c, const model::SfPoint& pt);
// d D / d theta_j at pt, central difference (h = kH in theta).
double d_model(const Workspace& w, const model::Params& p, std::size_t j, double th, const model::SfPoint& pt);
// Variance of ln D_hat_i and its mean offset from ln D_i.
void point_weight(const Workspace& w, std::size_t i, const model::Params& p, double& var, double& bias);
// chi2 and (optionally) the normal equations at theta; HUGE_VAL where the model is not positive and finite.
double evaluate(const Workspace& w, const Vec& theta, Mat* a, Vec* g);
// Jacobian rows, log-variances and model values at theta into w (for the covariance).
void store_jacobian(Workspace& w, const Vec& theta);
// Largest |d ln D_i / d theta_j| over the usable points: the parameter's largest share of the model.
double max_sensitivity(const Workspace& w, const Vec& theta, std::size_t j);
// theta into the bounds w.lo .. w.hi.
void clamp(const Workspace& w, Vec& theta);
// Time constants (gm_angle alpha, gm_rate beta, sinusoid f, filtered_arw 1/T), as opposed to amplitudes.
bool is_rate_param(Component c, std::size_t k);
// Amplitude start value from the data (half the smallest that makes the component alone explain a point).
double amplitude_start(const Workspace& w, model::Params p, Component c, std::size_t k);
// Bounds of every parameter for a start theta; also re-activates every slot not held.
void start_bounds(Workspace& w, const Vec& th, double rate_lo, double rate_hi);

}  // namespace driftwatch::fit::detail
