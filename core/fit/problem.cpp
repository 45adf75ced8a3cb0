#include "fit/problem.hpp"

#include <cmath>

#include "fit/special.hpp"
#include "model/structure_function.hpp"
#include "stats/edf.hpp"

namespace driftwatch::fit {

double point_edf(const model::SfPoint& p, double slope) {
  // alpha = 1 - slope for the rate power laws; a flat D^N (slope < 0.5) is white angle (alpha = 2).
  int alpha = 2;
  if (slope >= 0.5) {
    alpha = static_cast<int>(std::lround(1.0 - slope));
    if (alpha > 0) alpha = 0;
    if (alpha < -6) alpha = -6;
  }
  return stats::edf_sf(alpha, p.order, p.m, p.count, p.decimation);
}

namespace detail {

// Component parameters from theta (held parameters from w.base, others zero).
void fill_params(const Workspace& w, const Vec& theta, model::Params& p) {
  p = w.base;
  for (std::size_t j = 0; j < w.np; ++j) {
    const auto ci = static_cast<std::size_t>(w.slot[j].c);
    p.present[ci] = true;
    p.value[ci][w.slot[j].k] = std::exp(theta(static_cast<Eigen::Index>(j)));
  }
}

// D of one component at point i (0 if not ok).
double comp_sf(const model::Params& p, Component c, const model::SfPoint& pt, double tau_scale) {
  const model::SfValue v =
      model::component_sf(c, p.value[static_cast<std::size_t>(c)], pt.order, pt.tau_s * tau_scale);
  return v.ok() ? v.value : 0.0;
}

double total_sf(const model::Params& p, const model::SfPoint& pt, double tau_scale) {
  double s = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (p.present[ci]) s += comp_sf(p, static_cast<Component>(ci), pt, tau_scale);
  }
  return s;
}


double model_total(const Workspace& w, const model::Params& p, const model::SfPoint& pt, double tau_scale) {
  if (!custom_model(w)) return total_sf(p, pt, tau_scale);
  return w.opt->model.eval(w.opt->model.context, p, pt.order, pt.tau_s * tau_scale);
}

// D of component c alone under the fit's model (0 where undefined).
double comp_model(const Workspace& w, const model::Params& p, Component c, const model::SfPoint& pt) {
  if (!custom_model(w)) return comp_sf(p, c, pt);
  model::Params q;
  const auto ci = static_cast<std::size_t>(c);
  q.present[ci] = true;
  for (std::size_t k = 0; k < model::kMaxParams; ++k) q.value[ci][k] = p.value[ci][k];
  const double v = w.opt->model.eval(w.opt->model.context, q, pt.order, pt.tau_s);
  return (v > 0.0 && std::isfinite(v)) ? v : 0.0;
}

// d D / d theta_j at pt, central difference (h = kH in theta): of slot j's component alone (the closed forms
// add up), or of the whole caller's model (its terms may interact).
double d_model(const Workspace& w, const model::Params& p, std::size_t j, double th, const model::SfPoint& pt) {
  const Slot s = w.slot[j];
  const auto ci = static_cast<std::size_t>(s.c);
  model::Params q = p;
  q.value[ci][s.k] = std::exp(th + kH);
  const double dp = custom_model(w) ? model_total(w, q, pt) : comp_sf(q, s.c, pt);
  q.value[ci][s.k] = std::exp(th - kH);
  const double dm = custom_model(w) ? model_total(w, q, pt) : comp_sf(q, s.c, pt);
  return (dp - dm) / (2.0 * kH);
}

namespace {

// The EDF of point i: the point's own, else from the local slope of the model at it (point_edf).
double nu_at(const Workspace& w, std::size_t i, const model::Params& p) {
  if (w.nu_fixed[i] > 0.0) return w.nu_fixed[i];
  const double up = model_total(w, p, w.pts[i], 1.01);
  const double dn = model_total(w, p, w.pts[i], 1.0 / 1.01);
  const double slope = (up > 0.0 && dn > 0.0) ? std::log(up / dn) / std::log(1.01 * 1.01) : 1.0;
  const double nu = point_edf(w.pts[i], slope);
  return nu > 0.5 ? nu : 0.5;
}

}  // namespace

// Variance of ln D_hat_i and its mean offset from ln D_i: the caller's (FitOptions::ln_sd, ln_bias) or those of
// ln(chi2_nu / nu) with the point's EDF.
void point_weight(const Workspace& w, std::size_t i, const model::Params& p, double& var, double& bias) {
  const FitOptions& o = *w.opt;
  const model::SfPoint& pt = w.pts[i];
  const bool has_edf = w.nu_fixed[i] > 0.0 || (pt.m > 0U && pt.count > 0U && pt.decimation > 0U);
  if (o.ln_sd != nullptr && (o.ln_bias != nullptr || !has_edf)) {
    var = o.ln_sd[i] * o.ln_sd[i];
    bias = o.ln_bias != nullptr ? o.ln_bias[i] : 0.0;
    return;
  }
  const double nu = nu_at(w, i, p);
  var = o.ln_sd != nullptr ? o.ln_sd[i] * o.ln_sd[i] : log_chi2_variance(nu);
  bias = o.ln_bias != nullptr ? o.ln_bias[i] : log_chi2_bias(nu);
}

// chi2 and (optionally) the normal equations at theta.
double evaluate(const Workspace& w, const Vec& theta, Mat* a, Vec* g) {
  model::Params p;
  fill_params(w, theta, p);
  if (a != nullptr) a->setZero();
  if (g != nullptr) g->setZero();
  double chi2 = 0.0;
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    const model::SfPoint& pt = w.pts[i];
    const double d = model_total(w, p, pt);
    if (!(d > 0.0) || !std::isfinite(d)) return HUGE_VAL;
    double var = 0.0;
    double bias = 0.0;
    point_weight(w, i, p, var, bias);
    const double r = w.y[i] - (std::log(d) + bias);
    chi2 += r * r / var;
    if (a == nullptr) continue;
    Vec jrow = Vec::Zero();
    for (std::size_t j = 0; j < w.np; ++j) {
      if (!w.active[j]) continue;
      jrow(static_cast<Eigen::Index>(j)) = d_model(w, p, j, theta(static_cast<Eigen::Index>(j)), pt) / d;
    }
    (*a).noalias() += jrow * jrow.transpose() / var;
    (*g) += jrow * (r / var);
  }
  return chi2;
}

// Jacobian rows, log-variances and model values at theta, for the covariance.
void store_jacobian(Workspace& w, const Vec& theta) {
  model::Params p;
  fill_params(w, theta, p);
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    const model::SfPoint& pt = w.pts[i];
    const double d = model_total(w, p, pt);
    w.dmod[i] = d;
    double bias = 0.0;
    point_weight(w, i, p, w.var[i], bias);
    for (std::size_t j = 0; j < w.np; ++j) {
      w.jac[i][j] = d_model(w, p, j, theta(static_cast<Eigen::Index>(j)), pt) / d;
    }
  }
}

// Largest |d ln D_i / d theta_j| over the usable points: the parameter's largest share of the model.
double max_sensitivity(const Workspace& w, const Vec& theta, std::size_t j) {
  model::Params p;
  fill_params(w, theta, p);
  const double th = theta(static_cast<Eigen::Index>(j));
  double best = 0.0;
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    const double d = model_total(w, p, w.pts[i]);
    if (d > 0.0) best = std::fmax(best, std::fabs(d_model(w, p, j, th, w.pts[i]) / d));
  }
  return best;
}

void clamp(const Workspace& w, Vec& theta) {
  for (std::size_t j = 0; j < w.np; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    if (theta(jj) < w.lo[j]) theta(jj) = w.lo[j];
    if (theta(jj) > w.hi[j]) theta(jj) = w.hi[j];
  }
}

bool is_rate_param(Component c, std::size_t k) {
  if (c == Component::kResonance) return k >= 1U;  // beta [1/s] and f0 [Hz]
  return k == 1U && (c == Component::kGmAngle || c == Component::kGmRate || c == Component::kSinusoid ||
                     c == Component::kFilteredArw);
}

// Amplitude (parameter 0) start value: half the smallest value over the usable points that makes the
// component alone explain the data. Parameters other than the amplitude keep their values in p.
double amplitude_start(const Workspace& w, model::Params p, Component c, std::size_t k) {
  const auto ci = static_cast<std::size_t>(c);
  p.value[ci][k] = 1.0;
  double best = HUGE_VAL;
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    const double u = comp_model(w, p, c, w.pts[i]);
    if (u > 0.0) best = std::fmin(best, std::sqrt(w.pts[i].sf / u));
  }
  return std::isfinite(best) ? 0.5 * best : 1.0;
}

// Bounds of every parameter for a start theta: amplitudes kLowerSpan below .. kUpperSpan above their start,
// time constants within 1/(100 tau_max) .. 100/tau_min; FitOptions::lower / upper replace either where set.
void start_bounds(Workspace& w, const Vec& th, double rate_lo, double rate_hi) {
  for (std::size_t j = 0; j < w.np; ++j) {
    const double t = th(static_cast<Eigen::Index>(j));
    if (is_rate_param(w.slot[j].c, w.slot[j].k)) {
      w.lo[j] = rate_lo - 2.3;  // rates within 1/(100 tau_max) .. 100/tau_min
      w.hi[j] = rate_hi + 2.3;
    } else {
      w.lo[j] = t - kLowerSpan;
      w.hi[j] = t + kUpperSpan;
    }
    const auto ci = static_cast<std::size_t>(w.slot[j].c);
    const double lo = w.opt->lower[ci][w.slot[j].k];
    const double hi = w.opt->upper[ci][w.slot[j].k];
    if (lo > 0.0) w.lo[j] = std::log(lo);
    if (hi > 0.0) w.hi[j] = std::log(hi);
    w.active[j] = !w.fixed[j];
  }
}

}  // namespace detail
}  // namespace driftwatch::fit
