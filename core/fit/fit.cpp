#include "fit/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "fit/nnls.hpp"
#include "fit/poly_means.hpp"
#include "fit/sinusoid_share.hpp"
#include "fit/special.hpp"
#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"
#include "stats/edf.hpp"

namespace driftwatch::fit {

using model::Component;
using Mat = Eigen::Matrix<double, static_cast<int>(kMaxFitParams), static_cast<int>(kMaxFitParams)>;
using Vec = Eigen::Matrix<double, static_cast<int>(kMaxFitParams), 1>;

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::kOk: return "ok";
    case FitStatus::kNoComponents: return "no components to fit";
    case FitStatus::kNotFittable: return "component cannot be fitted (bias_step)";
    case FitStatus::kTooManyParams: return "too many parameters (max 12)";
    case FitStatus::kTooManyPoints: return "too many points (max 512)";
    case FitStatus::kBadPoint: return "bad point (order outside 1..4, tau <= 0, sf <= 0 or not finite, negative variance or EDF)";
    case FitStatus::kNoWeight: return "point has no variance, EDF or (m, count) to weight it";
    case FitStatus::kTooFewPoints: return "not more usable points than free parameters";
    case FitStatus::kNotConverged: return "did not converge";
    case FitStatus::kSingular: return "parameters not separable by these data (singular normal matrix)";
  }
  return "unknown";
}

ComponentSet paper_set() {
  ComponentSet s;
  s.add(Component::kBias);
  s.add(Component::kArw);
  s.add(Component::kGmAngle);
  return s;
}

ComponentSet all_set() {
  ComponentSet s;
  s.add(Component::kWhiteAngle);
  s.add(Component::kArw);
  s.add(Component::kBiasInstability);
  s.add(Component::kRrw);
  s.add(Component::kBias);
  s.add(Component::kRamp);
  return s;
}

ComponentSet sensor_set() {
  ComponentSet s;
  s.add(Component::kFilteredArw);
  s.add(Component::kBiasInstability);
  s.add(Component::kRrw);
  s.add(Component::kBias);
  return s;
}

bool fittable(Component c) { return c != Component::kBiasStep && c != Component::kCount; }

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

namespace {

constexpr double kLowerSpan = 46.0;  // e^-46 ~ 1e-20
constexpr double kUpperSpan = 23.0;  // e^23 ~ 1e10
constexpr double kH = 1e-5;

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
void fill_params(const Workspace& w, const Vec& theta, model::Params& p) {
  p = w.base;
  for (std::size_t j = 0; j < w.np; ++j) {
    const auto ci = static_cast<std::size_t>(w.slot[j].c);
    p.present[ci] = true;
    p.value[ci][w.slot[j].k] = std::exp(theta(static_cast<Eigen::Index>(j)));
  }
}

// D of one component at point i (0 if not ok).
double comp_sf(const model::Params& p, Component c, const model::SfPoint& pt, double tau_scale = 1.0) {
  const model::SfValue v =
      model::component_sf(c, p.value[static_cast<std::size_t>(c)], pt.order, pt.tau_s * tau_scale);
  return v.ok() ? v.value : 0.0;
}

double total_sf(const model::Params& p, const model::SfPoint& pt, double tau_scale = 1.0) {
  double s = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (p.present[ci]) s += comp_sf(p, static_cast<Component>(ci), pt, tau_scale);
  }
  return s;
}

// The fit's model: the closed forms, or the caller's (FitOptions::model).
bool custom_model(const Workspace& w) { return w.opt->model.eval != nullptr; }

double model_total(const Workspace& w, const model::Params& p, const model::SfPoint& pt, double tau_scale = 1.0) {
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

double nu_at(const Workspace& w, std::size_t i, const model::Params& p) {
  if (w.nu_fixed[i] > 0.0) return w.nu_fixed[i];
  const double up = model_total(w, p, w.pts[i], 1.01);
  const double dn = model_total(w, p, w.pts[i], 1.0 / 1.01);
  const double slope = (up > 0.0 && dn > 0.0) ? std::log(up / dn) / std::log(1.01 * 1.01) : 1.0;
  const double nu = point_edf(w.pts[i], slope);
  return nu > 0.5 ? nu : 0.5;
}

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

// N-th difference coefficients c_j = (-1)^(N-j) C(N, j) (Eq. 4).
void difference_coefficients(unsigned n, double* c) {
  for (unsigned j = 0; j <= n; ++j) c[j] = 0.0;
  c[0] = 1.0;
  for (unsigned k = 0; k < n; ++k) {
    for (unsigned j = k + 1U; j > 0U; --j) c[j] = c[j - 1U] - c[j];
    c[0] = -c[0];
  }
}

// Variogram of the model's random part, white angle excluded (handled exactly below).
double smooth_variogram(const model::Params& p, double tau_s) {
  double g = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!p.present[ci] || static_cast<Component>(ci) == Component::kWhiteAngle) continue;
    g += model::component_variogram(static_cast<Component>(ci), p.value[ci], tau_s);
  }
  return g;
}

// Cov(D_hat_a, D_hat_b) of two overlapping SF estimates of the same record under the model (Gaussian
// increments): 2 sum_L C_ab(L)^2 * T / (n_a d_a n_b d_b), C_ab(L) the cross-covariance of the two increment
// sequences at lag L samples (from the variogram, Eq. 6 form), T the common time span in samples. The smooth
// part of C is summed at a lag stride h = max(1, min(m_a, m_b) / 4) over |L| <= 3 (N_a m_a + N_b m_b) + 8;
// the white-angle part (a comb of spikes) exactly.
double estimate_covariance(const model::Params& p, const model::SfPoint& a, const model::SfPoint& b,
                           double* mean_cov = nullptr, bool lag_sums = true) {
  const double tau0 = a.tau_s / static_cast<double>(a.m);
  double ca[5];
  double cb[5];
  difference_coefficients(a.order, ca);
  difference_coefficients(b.order, cb);
  const auto ma = static_cast<std::int64_t>(a.m);
  const auto mb = static_cast<std::int64_t>(b.m);
  const std::int64_t span = static_cast<std::int64_t>(a.order) * ma + static_cast<std::int64_t>(b.order) * mb;
  // The smooth part varies on the scale of the shortest tau in play and of the components' time constants
  // (a sinusoid's oscillation is summed in closed form below, so it sets neither).
  double t_corr = 1e300;  // shortest time constant, s
  double t_long = 0.0;    // longest, s
  for (Component c : {Component::kGmAngle, Component::kGmRate}) {
    const auto ci = static_cast<std::size_t>(c);
    if (!p.present[ci] || !(p.value[ci][1] > 0.0)) continue;
    const double t = 1.0 / p.value[ci][1];
    t_corr = std::fmin(t_corr, t);
    t_long = std::fmax(t_long, t);
  }
  std::int64_t h = std::max<std::int64_t>(1, std::min(ma, mb) / 4);
  if (t_corr < 1e300) h = std::max<std::int64_t>(1, std::min<std::int64_t>(h, static_cast<std::int64_t>(t_corr / tau0 / 4.0)));
  const std::int64_t lmax = 3 * span + 8 + static_cast<std::int64_t>(std::fmin(5.0 * t_long / tau0, 1e6));
  const auto wa_i = static_cast<std::size_t>(Component::kWhiteAngle);
  const double q2 = p.present[wa_i] ? p.value[wa_i][0] * p.value[wa_i][0] : 0.0;
  // The Gaussian part (every random component but the sinusoid, p_noise) and the sinusoid's increment
  // cross-covariance cs: C = cn + cs, and D_hat's covariance is 2 sum (cn^2 + 2 cn cs) plus the sinusoid's phase
  // term (sinusoid_share), not 2 sum C^2 (that would treat the sinusoid as a Gaussian line).
  const auto sin_i = static_cast<std::size_t>(Component::kSinusoid);
  const bool has_sin = p.present[sin_i] && p.value[sin_i][0] > 0.0 && p.value[sin_i][1] > 0.0;
  model::Params p_noise = p;
  p_noise.present[sin_i] = false;
  auto noise_c = [&](std::int64_t lag) {
    double c = 0.0;
    for (unsigned i = 0; i <= a.order; ++i) {
      for (unsigned j = 0; j <= b.order; ++j) {
        const double d = static_cast<double>(static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb - lag);
        c += ca[i] * cb[j] * smooth_variogram(p_noise, d * tau0);
      }
    }
    return -0.5 * c;
  };
  double s = 0.0;   // sum_L (cn^2 + 2 cn cs)
  double s1 = 0.0;  // sum_L cn: the covariance of the noise's mean increments
  for (std::int64_t lag = -(lmax / h) * h; lag <= lmax && lag_sums; lag += h) {
    const double cn = noise_c(lag);
    s += cn * cn;
    s1 += cn;
  }
  s *= static_cast<double>(h);
  s1 *= static_cast<double>(h);
  // The cross term 2 sum_L cn(L) cs(L) in closed form: cs(L) = (A/w)^2 / 2 Re[H_a conj(H_b) e^{-i theta L}]
  // (theta = w tau0, H = (e^{i theta m} - 1)^N; the variogram's constant cancels) and
  // sum_L cn(L) e^{-i theta L} = conj(H_a) H_b S_x(theta), S_x the sampled noise angle's spectrum
  // (model/rate_psd.hpp), so 2 sum cn cs = (A/w)^2 |H_a|^2 |H_b|^2 S_x(theta): the noise at the sinusoid's
  // frequency, seen through both estimates' difference filters. Exact (no lag truncation) and cheap, so it is
  // kept for far-apart taus too.
  if (has_sin) {
    const double w = 2.0 * 3.14159265358979323846 * p.value[sin_i][1];
    const double theta = w * tau0;
    const double amp = p.value[sin_i][0] / w;
    const double ha2 = std::pow(2.0 * std::sin(0.5 * theta * static_cast<double>(ma)), 2.0 * static_cast<double>(a.order));
    const double hb2 = std::pow(2.0 * std::sin(0.5 * theta * static_cast<double>(mb)), 2.0 * static_cast<double>(b.order));
    s += amp * amp * ha2 * hb2 * model::sampled_angle_psd(p_noise, theta, tau0);
  }
  if (q2 > 0.0 && lag_sums) {
    // White angle: C_wa(L) = q^2 sum over (i, j) with i m_a - j m_b = L of c_i c_j; add C_wa^2 + 2 C_wa C_smooth.
    std::int64_t lags[25];
    std::size_t nl = 0;
    for (unsigned i = 0; i <= a.order; ++i) {
      for (unsigned j = 0; j <= b.order; ++j) {
        const std::int64_t lag = static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb;
        bool seen = false;
        for (std::size_t k = 0; k < nl; ++k) seen = seen || lags[k] == lag;
        if (!seen) lags[nl++] = lag;
      }
    }
    for (std::size_t k = 0; k < nl; ++k) {
      double cw = 0.0;
      for (unsigned i = 0; i <= a.order; ++i) {
        for (unsigned j = 0; j <= b.order; ++j) {
          if (static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb == lags[k]) cw += ca[i] * cb[j];
        }
      }
      cw *= q2;
      s += cw * cw + 2.0 * cw * noise_c(lags[k]);
      s1 += cw;
    }
  }
  // Deterministic increment means mu = (N-1)! a_N tau^N (Eq. 8, docs/paper.md note 1 and 7): D_hat = mean (mu + e)^2
  // adds 4 mu_a mu_b Cov(mean e_a, mean e_b).
  auto mean_increment = [&](const model::SfPoint& q) {
    double mu = 0.0;
    const auto coef = [&](Component c, std::size_t k) {
      const auto ci = static_cast<std::size_t>(c);
      return p.present[ci] ? p.value[ci][k] : 0.0;
    };
    const double t = q.tau_s;
    if (q.order == 1U) mu = coef(Component::kBias, 0) * t;
    if (q.order == 2U) mu = coef(Component::kRamp, 0) * t * t;
    if (q.order == 3U) mu = 2.0 * coef(Component::kPoly, 0) * t * t * t;
    if (q.order == 4U) mu = 6.0 * coef(Component::kPoly, 1) * t * t * t * t;
    return mu;
  };
  const double ta = static_cast<double>(a.count) * static_cast<double>(a.decimation);
  const double tb = static_cast<double>(b.count) * static_cast<double>(b.decimation);
  const double overlap = std::fmin(ta, tb) / (ta * tb);
  SinusoidShare sin_share;
  if (has_sin) sin_share = sinusoid_share(p.value[sin_i][0], p.value[sin_i][1], tau0, a, b);
  const double mc = s1 * overlap + sin_share.mean_cov;  // Cov(mean e_a, mean e_b)
  if (mean_cov != nullptr) *mean_cov = mc;
  return 2.0 * s * overlap + 4.0 * mean_increment(a) * mean_increment(b) * mc + sin_share.square_cov;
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

struct LmOutcome {
  double chi2 = HUGE_VAL;
  unsigned iterations = 0;
  bool converged = false;
};

LmOutcome levenberg_marquardt(Workspace& w, Vec& theta, unsigned max_iter, double tol) {
  LmOutcome out;
  Mat a;
  Vec g;
  double chi2 = evaluate(w, theta, &a, &g);
  double lambda = 1e-3;
  for (unsigned it = 0; it < max_iter; ++it) {
    out.iterations = it + 1U;
    if (!std::isfinite(chi2)) break;
    // Parameters pinned at the lower bound with the gradient pushing further down leave the problem.
    for (std::size_t j = 0; j < w.np; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      if (w.active[j] && theta(jj) <= w.lo[j] && g(jj) < 0.0) w.active[j] = false;
    }
    double max_diag = 0.0;
    for (std::size_t j = 0; j < w.np; ++j) {
      if (w.active[j]) max_diag = std::fmax(max_diag, a(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)));
    }
    if (!(max_diag > 0.0)) {
      out.converged = true;
      break;
    }
    bool accepted = false;
    while (!accepted) {
      Mat m = a;
      for (std::size_t j = 0; j < kMaxFitParams; ++j) {
        const auto jj = static_cast<Eigen::Index>(j);
        if (j >= w.np || !w.active[j]) {
          m.row(jj).setZero();
          m.col(jj).setZero();
          m(jj, jj) = 1.0;
        } else {
          m(jj, jj) += lambda * (a(jj, jj) + 1e-12 * max_diag);
        }
      }
      Vec gm = g;
      for (std::size_t j = 0; j < kMaxFitParams; ++j) {
        if (j >= w.np || !w.active[j]) gm(static_cast<Eigen::Index>(j)) = 0.0;
      }
      const Eigen::LDLT<Mat> ldlt(m);
      Vec delta = ldlt.solve(gm);
      // FitOptions::max_step: each step limited in ln p, so that one step cannot push an amplitude to its
      // lower bound (where it is pinned) while a time constant is still far from its value.
      if (w.opt->max_step > 0.0) delta = delta.cwiseMax(-w.opt->max_step).cwiseMin(w.opt->max_step);
      Vec trial = theta + delta;
      clamp(w, trial);
      const double chi2_new = evaluate(w, trial, nullptr, nullptr);
      if (chi2_new <= chi2 && std::isfinite(chi2_new)) {
        const double decrease = chi2 - chi2_new;
        theta = trial;
        chi2 = evaluate(w, theta, &a, &g);
        lambda = std::fmax(lambda * 0.1, 1e-12);
        accepted = true;
        const double step = delta.cwiseAbs().maxCoeff();
        if (decrease <= tol * std::fmax(chi2, 1e-300) && step < 1e-4) {
          out.converged = true;
          out.chi2 = chi2;
          return out;
        }
      } else {
        lambda *= 10.0;
        if (lambda > 1e16) {
          // No step decreases chi2: a minimum to working precision if the Gauss-Newton decrease is tiny.
          out.chi2 = chi2;
          double predicted = 0.0;
          for (std::size_t j = 0; j < w.np; ++j) {
            const auto jj = static_cast<Eigen::Index>(j);
            if (w.active[j] && a(jj, jj) > 0.0) predicted += g(jj) * g(jj) / a(jj, jj);
          }
          out.converged = predicted < 1e-6 * std::fmax(1.0, chi2);
          return out;
        }
      }
    }
  }
  out.chi2 = chi2;
  return out;
}

bool is_rate_param(Component c, std::size_t k) {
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

// --- Start search on a grid of the time constants (FitOptions::grid_starts) ---

constexpr std::size_t kMaxGrid = 128;     // values per shape parameter
constexpr std::size_t kMaxStarts = 16;    // best grid points kept
constexpr int kSinusoidGrid = 96;         // coarse log-spaced frequencies
constexpr int kSinusoidFine = 20;         // finer values per coarse step, each side
constexpr unsigned kSinusoidGridStarts = 2;  // LM runs from the grid's best points when a sinusoid is fitted

struct GridStart {
  double chi2 = HUGE_VAL;
  Vec theta = Vec::Zero();
};

// Inserts s into the list sorted by chi2 (at most cap entries), skipping exact duplicates.
void keep_best(GridStart* best, std::size_t& n, std::size_t cap, const GridStart& s) {
  if (!std::isfinite(s.chi2)) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (best[i].theta == s.theta) return;
  }
  std::size_t pos = n;
  while (pos > 0U && best[pos - 1U].chi2 > s.chi2) --pos;
  if (pos >= cap) return;
  const std::size_t last = n < cap ? n : cap - 1U;
  for (std::size_t i = last; i > pos; --i) best[i] = best[i - 1U];
  best[pos] = s;
  if (n < cap) ++n;
}

struct Grid {
  std::size_t shape[kMaxFitParams];  // slots on the grid (time constants)
  std::size_t ns = 0;
  double value[kMaxFitParams][kMaxGrid];
  std::size_t size[kMaxFitParams] = {};
};

// One pass over every combination of the grid values (odometer, first shape fastest): for each, the squared
// amplitudes by NNLS on the weighted relative residuals, then chi2 of the full model. With fixed weights
// (fixed_weights: the caller's ln_sd and ln_bias, which do not depend on the parameters) chi2 is summed from the
// columns (model = known + sum amplitude^2 column): the same number as evaluate() for a model whose components
// add up (the closed forms; explain's finite-record model unless ramp and bias_step are both present), without
// one model evaluation per point and grid point; otherwise evaluate() on the full model.
void grid_pass(Workspace& w, const Grid& grid, const Vec& theta0, const double* target, const double* wt,
               bool fixed_weights, GridStart* best, std::size_t& nbest, std::size_t cap) {
  const FitOptions& o = *w.opt;
  // Amplitude columns: every free amplitude slot; the rest of the model (held amplitudes) is a known part.
  std::size_t amp[kMaxFitParams];
  std::size_t na = 0;
  for (std::size_t j = 0; j < w.np; ++j) {
    if (!is_rate_param(w.slot[j].c, w.slot[j].k) && !w.fixed[j]) amp[na++] = j;
  }
  static_assert(kMaxFitParams <= 16, "column storage");
  double col[kMaxFitParams][kMaxPoints];
  double known[kMaxPoints];
  std::size_t idx[kMaxFitParams] = {};
  Vec th = theta0;
  bool first = true;
  bool changed[kMaxFitParams] = {};  // shape slot changed since the last combination
  for (;;) {
    for (std::size_t s = 0; s < grid.ns; ++s) th(static_cast<Eigen::Index>(grid.shape[s])) = std::log(grid.value[s][idx[s]]);
    model::Params cur;
    fill_params(w, th, cur);
    // Columns whose component's shape changed (all on the first pass): the component alone, unit amplitude.
    for (std::size_t a = 0; a < na; ++a) {
      const Slot sl = w.slot[amp[a]];
      bool redo = first;
      for (std::size_t s = 0; s < grid.ns && !redo; ++s) redo = changed[s] && w.slot[grid.shape[s]].c == sl.c;
      if (!redo) continue;
      model::Params q = cur;
      const auto ci = static_cast<std::size_t>(sl.c);
      for (std::size_t b = 0; b < na; ++b) {
        if (w.slot[amp[b]].c == sl.c) q.value[ci][w.slot[amp[b]].k] = 0.0;
      }
      q.value[ci][sl.k] = 1.0;
      for (std::size_t i = 0; i < w.n; ++i) col[a][i] = w.usable[i] ? comp_model(w, q, sl.c, w.pts[i]) : 0.0;
    }
    // Known part: components with no free amplitude (held by the caller or a1 from the means); again when
    // one of their own time constants moved on the grid.
    bool redo_known = first;
    for (std::size_t s = 0; s < grid.ns && !redo_known; ++s) {
      if (!changed[s]) continue;
      bool has_amp = false;
      for (std::size_t a = 0; a < na; ++a) has_amp = has_amp || w.slot[amp[a]].c == w.slot[grid.shape[s]].c;
      redo_known = !has_amp;
    }
    if (redo_known) {
      model::Params kp = cur;
      for (std::size_t a = 0; a < na; ++a) kp.present[static_cast<std::size_t>(w.slot[amp[a]].c)] = false;
      bool any = false;
      for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) any = any || kp.present[ci];
      for (std::size_t i = 0; i < w.n; ++i) {
        known[i] = 0.0;
        if (!any || !w.usable[i]) continue;
        for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
          if (kp.present[ci]) known[i] += comp_model(w, kp, static_cast<Component>(ci), w.pts[i]);
        }
      }
    }
    // Normal equations of the scaled, weighted relative problem: A_ia = col_a,i / t_i wt_i, b_i = wt_i (1 - known_i / t_i).
    double scale[kMaxFitParams];
    double g[kMaxFitParams * kMaxFitParams];
    double c[kMaxFitParams];
    bool usable = true;
    for (std::size_t a = 0; a < na; ++a) {
      double s2 = 0.0;
      for (std::size_t i = 0; i < w.n; ++i) {
        if (!w.usable[i]) continue;
        const double v = col[a][i] / target[i] * wt[i];
        if (!std::isfinite(v) || v < 0.0) usable = false;
        s2 += v * v;
      }
      scale[a] = s2 > 0.0 ? 1.0 / std::sqrt(s2) : 1.0;
    }
    if (usable) {
      for (std::size_t a = 0; a < na; ++a) {
        c[a] = 0.0;
        for (std::size_t b = 0; b < na; ++b) g[a * na + b] = 0.0;
      }
      for (std::size_t i = 0; i < w.n; ++i) {
        if (!w.usable[i]) continue;
        double row[kMaxFitParams];
        for (std::size_t a = 0; a < na; ++a) row[a] = col[a][i] / target[i] * wt[i] * scale[a];
        const double rhs = wt[i] * (1.0 - known[i] / target[i]);
        for (std::size_t a = 0; a < na; ++a) {
          c[a] += row[a] * rhs;
          for (std::size_t b = 0; b < na; ++b) g[a * na + b] += row[a] * row[b];
        }
      }
      double x[kMaxFitParams];
      (void)nnls_normal<kMaxFitParams>(g, c, na, x);
      GridStart st;
      st.theta = th;
      for (std::size_t a = 0; a < na; ++a) {
        const Slot sl = w.slot[amp[a]];
        double amp2 = x[a] * scale[a];
        if (!(amp2 > 0.0)) {
          // Switched off: the prior's value, else small but alive (1e-4 of its best-fitting size).
          const auto ci = static_cast<std::size_t>(sl.c);
          if (o.prior != nullptr && o.prior->present[ci] && o.prior->value[ci][sl.k] > 0.0) {
            amp2 = o.prior->value[ci][sl.k] * o.prior->value[ci][sl.k];
          } else {
            double mn = HUGE_VAL;
            for (std::size_t i = 0; i < w.n; ++i) {
              if (w.usable[i] && col[a][i] > 0.0) mn = std::fmin(mn, target[i] / col[a][i]);
            }
            amp2 = std::isfinite(mn) ? 1e-4 * mn : 1e-30;
          }
        }
        st.theta(static_cast<Eigen::Index>(amp[a])) = 0.5 * std::log(amp2);
      }
      if (fixed_weights) {
        double chi2 = 0.0;
        for (std::size_t i = 0; i < w.n && std::isfinite(chi2); ++i) {
          if (!w.usable[i]) continue;
          double d = known[i];
          for (std::size_t a = 0; a < na; ++a) d += std::exp(2.0 * st.theta(static_cast<Eigen::Index>(amp[a]))) * col[a][i];
          const double r = d > 0.0 && std::isfinite(d) ? (std::log(target[i]) - std::log(d)) * wt[i] : HUGE_VAL;
          chi2 += r * r;
        }
        st.chi2 = chi2;
      } else {
        st.chi2 = evaluate(w, st.theta, nullptr, nullptr);
      }
      keep_best(best, nbest, cap, st);
    }
    first = false;
    // Next combination.
    for (std::size_t s = 0; s < grid.ns; ++s) changed[s] = false;
    std::size_t s = 0;
    for (; s < grid.ns; ++s) {
      changed[s] = true;
      if (++idx[s] < grid.size[s]) break;
      idx[s] = 0;
    }
    if (s == grid.ns) break;
  }
}

// The grid search and the LM runs from its best points (FitOptions::grid_starts). theta: in, the start with
// the held values; out, the best fit. Bounds of the best run are left in w.
LmOutcome grid_search_fit(Workspace& w, Vec& theta, double rate_lo, double rate_hi, double tau_min, double tau_max) {
  const FitOptions& o = *w.opt;
  start_bounds(w, theta, rate_lo, rate_hi);
  // Targets and weights of the relative problem: t_i = D_hat_i exp(-bias_i), wt_i = 1 / sd_i, with the
  // EDF-based weights at a white-rate slope when the caller gives none.
  double target[kMaxPoints];
  double wt[kMaxPoints];
  bool fixed_weights = o.ln_sd != nullptr;  // the caller's weights at every point (point_weight's first case)
  {
    model::Params p;
    fill_params(w, theta, p);
    for (std::size_t i = 0; i < w.n; ++i) {
      target[i] = 1.0;
      wt[i] = 0.0;
      if (!w.usable[i]) continue;
      double var = 0.0;
      double bias = 0.0;
      if (o.ln_sd != nullptr) {
        const model::SfPoint& pt = w.pts[i];
        const bool has_edf = w.nu_fixed[i] > 0.0 || (pt.m > 0U && pt.count > 0U && pt.decimation > 0U);
        if (o.ln_bias == nullptr && has_edf) fixed_weights = false;
        point_weight(w, i, p, var, bias);
      } else {
        const double nu = w.nu_fixed[i] > 0.0 ? w.nu_fixed[i] : std::fmax(point_edf(w.pts[i], 1.0), 0.5);
        var = log_chi2_variance(nu);
        bias = log_chi2_bias(nu);
      }
      target[i] = w.pts[i].sf * std::exp(-bias);
      wt[i] = 1.0 / std::sqrt(var);
    }
  }
  // Grid values per time constant, within its bounds.
  Grid grid;
  double taus[kMaxPoints];
  std::size_t nt = 0;
  for (std::size_t i = 0; i < w.n; ++i) {
    if (w.usable[i]) taus[nt++] = w.pts[i].tau_s;
  }
  std::sort(taus, taus + nt);
  double octave[kMaxGrid];  // 1/tau at taus at least a factor 1.9 apart (octaves on octave or half-octave ladders)
  std::size_t no = 0;
  double last = 0.0;
  for (std::size_t i = 0; i < nt && no < kMaxGrid; ++i) {
    if (last > 0.0 && taus[i] < 1.9 * last) continue;
    octave[no++] = 1.0 / taus[i];
    last = taus[i];
  }
  std::size_t sin_shape = kMaxFitParams;
  for (std::size_t j = 0; j < w.np; ++j) {
    if (!is_rate_param(w.slot[j].c, w.slot[j].k) || w.fixed[j]) continue;
    const std::size_t s = grid.ns++;
    grid.shape[s] = j;
    const double lo = std::exp(w.lo[j]);
    const double hi = std::exp(w.hi[j]);
    std::size_t n = 0;
    if (w.slot[j].c == Component::kSinusoid) {
      sin_shape = s;
      const double flo = std::fmax(lo, 0.5 / tau_max);
      const double fhi = std::fmin(hi, 0.45 / tau_min);
      for (int i = 0; i < kSinusoidGrid && fhi > flo; ++i) {
        grid.value[s][n++] = flo * std::pow(fhi / flo, static_cast<double>(i) / (kSinusoidGrid - 1));
      }
    } else {
      for (std::size_t i = no; i-- > 0U;) {  // ascending rates
        if (octave[i] >= lo && octave[i] <= hi) grid.value[s][n++] = octave[i];
      }
    }
    if (n == 0U) grid.value[s][n++] = std::fmin(hi, std::fmax(lo, std::exp(theta(static_cast<Eigen::Index>(j)))));
    grid.size[s] = n;
  }
  const std::size_t k_runs = o.grid_starts < kMaxStarts ? o.grid_starts : kMaxStarts;
  const std::size_t cap = k_runs > 3U ? k_runs : 3U;
  GridStart best[kMaxStarts];
  std::size_t nbest = 0;
  grid_pass(w, grid, theta, target, wt, fixed_weights, best, nbest, cap);
  // The sinusoid's D^N oscillates in tau (nulls at multiples of 1/f), so chi2 is rugged in f: refine around the
  // 3 best coarse points on a grid 20x finer (41 values over +-1 coarse step).
  if (sin_shape < grid.ns && grid.size[sin_shape] > 1U && nbest > 0U) {
    const std::size_t j = grid.shape[sin_shape];
    const double step = std::log(grid.value[sin_shape][1] / grid.value[sin_shape][0]);
    double fine[kMaxGrid];
    std::size_t nf = 0;
    for (std::size_t b = 0; b < nbest && b < 3U; ++b) {
      const double lf = best[b].theta(static_cast<Eigen::Index>(j));
      for (int i = -kSinusoidFine; i <= kSinusoidFine && nf < kMaxGrid; ++i) {
        const double f = lf + step * i / kSinusoidFine;
        if (f >= w.lo[j] && f <= w.hi[j]) fine[nf++] = std::exp(f);
      }
    }
    std::sort(fine, fine + nf);
    if (nf > 0U) {
      for (std::size_t i = 0; i < nf; ++i) grid.value[sin_shape][i] = fine[i];
      grid.size[sin_shape] = nf;
      grid_pass(w, grid, theta, target, wt, fixed_weights, best, nbest, cap);
    }
  }
  LmOutcome out;
  if (nbest == 0U) {
    out = levenberg_marquardt(w, theta, o.max_iterations, o.tolerance);
    return out;
  }
  Vec best_theta = theta;
  Vec best_start = theta;
  for (std::size_t r = 0; r < nbest && r < k_runs; ++r) {
    Vec th = best[r].theta;
    start_bounds(w, th, rate_lo, rate_hi);
    clamp(w, th);
    const Vec start = th;
    const LmOutcome lm = levenberg_marquardt(w, th, o.max_iterations, o.tolerance);
    if (lm.chi2 < out.chi2 || r == 0U) {
      out = lm;
      best_theta = th;
      best_start = start;
    }
  }
  start_bounds(w, best_start, rate_lo, rate_hi);
  theta = best_theta;
  return out;
}

// The fit proper (fit_sf below chooses the path and the start search).
// FitResult's misfit summary: the usable points whose standardised residual exceeds kMisfitZ at theta.
void locate_misfit(const Workspace& w, const Vec& theta, FitResult& out) {
  model::Params p;
  fill_params(w, theta, p);
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    const model::SfPoint& pt = w.pts[i];
    const double d = model_total(w, p, pt);
    if (!(d > 0.0) || !std::isfinite(d)) continue;
    double var = 0.0;
    double bias = 0.0;
    point_weight(w, i, p, var, bias);
    const double z = (w.y[i] - (std::log(d) + bias)) / std::sqrt(var);
    if (std::fabs(z) > std::fabs(out.worst_z)) {
      out.worst_z = z;
      out.worst_tau_s = pt.tau_s;
      out.worst_order = pt.order;
    }
    if (!(std::fabs(z) > kMisfitZ)) continue;
    out.misfit_tau_lo_s = out.misfit_points == 0U ? pt.tau_s : std::fmin(out.misfit_tau_lo_s, pt.tau_s);
    out.misfit_tau_hi_s = out.misfit_points == 0U ? pt.tau_s : std::fmax(out.misfit_tau_hi_s, pt.tau_s);
    out.misfit_orders |= 1U << (pt.order - 1U);
    ++out.misfit_points;
  }
}

FitStatus fit_direct(const model::SfPoint* points, std::size_t count, const ComponentSet& set, const FitOptions& options,
                     FitResult& out) {
  out = FitResult{};
  Workspace w;
  w.pts = points;
  w.set = &set;
  w.opt = &options;
  // Parameter slots (parameters held by options.fixed get none: they live in w.base).
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!set.on[ci]) continue;
    const auto c = static_cast<Component>(ci);
    // A bias step has a D^N only over a given record, with its time known: the caller's model, `at` fixed.
    const bool step_ok = c == Component::kBiasStep && options.fixed[ci][1] && options.model.eval != nullptr;
    if (!fittable(c) && !step_ok) return out.status = FitStatus::kNotFittable;
    w.base.present[ci] = true;
    for (std::size_t k = 0; k < model::info(c).param_count; ++k) {
      if (options.fixed[ci][k]) {
        w.base.value[ci][k] = options.fixed_value[ci][k];
        continue;
      }
      if (w.np >= kMaxFitParams) return out.status = FitStatus::kTooManyParams;
      w.slot[w.np++] = Slot{c, k};
    }
  }
  if (w.np == 0U) return out.status = FitStatus::kNoComponents;
  if (count > kMaxPoints) return out.status = FitStatus::kTooManyPoints;
  w.n = count;
  // Points: validity, weights, stationarity for every chosen component (parameters non-zero).
  double tau_min = HUGE_VAL;
  double tau_max = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    const model::SfPoint& p = points[i];
    const bool ok = p.order >= 1U && p.order <= model::kMaxSfOrder && p.tau_s > 0.0 && std::isfinite(p.tau_s) &&
                    p.sf > 0.0 && std::isfinite(p.sf) && p.sf_var >= 0.0 && std::isfinite(p.sf_var) &&
                    p.edf >= 0.0 && std::isfinite(p.edf);
    if (!ok) {
      out.bad_point = i;
      return out.status = FitStatus::kBadPoint;
    }
    if (options.ln_sd != nullptr && !(options.ln_sd[i] > 0.0 && std::isfinite(options.ln_sd[i]))) {
      out.bad_point = i;
      return out.status = FitStatus::kBadPoint;
    }
    if (options.ln_bias != nullptr && !std::isfinite(options.ln_bias[i])) {
      out.bad_point = i;
      return out.status = FitStatus::kBadPoint;
    }
    if (options.ln_sd == nullptr && !(p.edf > 0.0) && !(p.sf_var > 0.0) &&
        (p.count == 0U || p.m == 0U || p.decimation == 0U)) {
      out.bad_point = i;
      return out.status = FitStatus::kNoWeight;
    }
    w.y[i] = std::log(p.sf);
    w.nu_fixed[i] = p.edf > 0.0 ? p.edf : (p.sf_var > 0.0 ? 2.0 * p.sf * p.sf / p.sf_var : 0.0);
    bool usable = true;
    // The caller's model is defined at every point (it covers the finite record's non-stationary terms).
    for (std::size_t ci = 0; ci < model::kComponentCount && options.model.eval == nullptr; ++ci) {
      if (!set.on[ci]) continue;
      const double ones[model::kMaxParams] = {1.0, 1.0};
      if (p.order < model::min_order(static_cast<Component>(ci), ones)) usable = false;
    }
    w.usable[i] = usable;
    if (usable) {
      ++out.points_used;
      tau_min = std::fmin(tau_min, p.tau_s);
      tau_max = std::fmax(tau_max, p.tau_s);
    } else {
      ++out.points_skipped;
    }
  }
  if (out.points_used <= w.np) return out.status = FitStatus::kTooFewPoints;

  // Start values. Rates: the geometric middle of 1/tau; amplitudes from the data.
  Vec theta = Vec::Zero();
  model::Params p0 = w.base;
  for (std::size_t j = 0; j < w.np; ++j) {
    const auto ci = static_cast<std::size_t>(w.slot[j].c);
    p0.present[ci] = true;
    p0.value[ci][w.slot[j].k] = is_rate_param(w.slot[j].c, w.slot[j].k) ? 1.0 / std::sqrt(tau_min * tau_max) : 1.0;
  }
  for (std::size_t j = 0; j < w.np; ++j) {
    if (is_rate_param(w.slot[j].c, w.slot[j].k)) {
      theta(static_cast<Eigen::Index>(j)) = std::log(p0.value[static_cast<std::size_t>(w.slot[j].c)][1]);
    }
  }
  for (std::size_t j = 0; j < w.np; ++j) {
    if (!is_rate_param(w.slot[j].c, w.slot[j].k)) {
      theta(static_cast<Eigen::Index>(j)) = std::log(amplitude_start(w, p0, w.slot[j].c, w.slot[j].k));
    }
  }
  // The bias from the mean first increments (docs/paper.md note 7): mean d^1 = a1 tau + (noise mean), signed,
  // and not traded off against the random part of D^1 as a1^2 tau^2 would be. Held fixed in the D fit.
  for (std::size_t j = 0; j < kMaxFitParams; ++j) w.fixed[j] = false;
  double a1_mean = 0.0;
  std::size_t a1_points = 0;
  std::size_t bias_slot = kMaxFitParams;
  for (std::size_t j = 0; j < w.np; ++j) {
    if (w.slot[j].c == Component::kBias) bias_slot = j;
  }
  if (bias_slot < w.np) {
    for (std::size_t i = 0; i < count; ++i) {
      const model::SfPoint& p = points[i];
      if (w.usable[i] && p.order == 1U && p.has_mean && std::isfinite(p.mean) && p.m > 0U && p.count > 0U) {
        a1_mean += p.mean / p.tau_s;
        ++a1_points;
      }
    }
  }
  if (a1_points > 0U) {
    a1_mean /= static_cast<double>(a1_points);
    w.fixed[bias_slot] = true;
    theta(static_cast<Eigen::Index>(bias_slot)) = std::log(std::fmax(std::fabs(a1_mean), 1e-300));
  }
  const double rate_lo = std::log(0.1 / tau_max);
  const double rate_hi = std::log(10.0 / tau_min);
  auto set_bounds = [&](const Vec& th) { start_bounds(w, th, rate_lo, rate_hi); };
  set_bounds(theta);

  // Amplitudes (re-)started from the data for the current time constants.
  auto restart_amplitudes = [&](Vec& th) {
    model::Params pc;
    fill_params(w, th, pc);
    for (std::size_t jj = 0; jj < w.np; ++jj) {
      if (!is_rate_param(w.slot[jj].c, w.slot[jj].k) && !w.fixed[jj]) {
        th(static_cast<Eigen::Index>(jj)) = std::log(amplitude_start(w, pc, w.slot[jj].c, w.slot[jj].k));
      }
    }
  };
  // Grid over each time constant (sequentially): short LM runs from data-driven amplitudes; keep the rates
  // of the best run only (its amplitudes may have collapsed while the rates were wrong).
  constexpr int kGrid = 6;
  for (std::size_t j = 0; j < w.np && options.grid_starts == 0U; ++j) {
    if (!is_rate_param(w.slot[j].c, w.slot[j].k)) continue;
    Vec best = theta;
    double best_chi2 = HUGE_VAL;
    for (int gidx = 0; gidx < kGrid; ++gidx) {
      Vec trial = theta;
      trial(static_cast<Eigen::Index>(j)) = rate_lo + (rate_hi - rate_lo) * (static_cast<double>(gidx) + 0.5) / kGrid;
      restart_amplitudes(trial);
      set_bounds(trial);
      const LmOutcome o = levenberg_marquardt(w, trial, 40U, 1e-6);
      if (o.chi2 < best_chi2) {
        best_chi2 = o.chi2;
        best = trial;
      }
    }
    for (std::size_t jj = 0; jj < w.np; ++jj) {
      if (is_rate_param(w.slot[jj].c, w.slot[jj].k)) theta(static_cast<Eigen::Index>(jj)) = best(static_cast<Eigen::Index>(jj));
    }
  }
  restart_amplitudes(theta);
  set_bounds(theta);
  const LmOutcome o = options.grid_starts > 0U ? grid_search_fit(w, theta, rate_lo, rate_hi, tau_min, tau_max)
                                               : levenberg_marquardt(w, theta, options.max_iterations, options.tolerance);
  out.iterations = o.iterations;
  out.converged = o.converged;
  out.chi2 = o.chi2;

  // Covariance over the active parameters.
  Mat a;
  Vec g;
  evaluate(w, theta, &a, &g);
  unsigned nfree = 0;
  for (std::size_t j = 0; j < kMaxFitParams; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    // Unresolved: at the lower bound, or its share of the model below 1e-4 at every point (the data cannot
    // tell it from zero; its Jacobian column would make the normal matrix singular).
    const bool act = j < w.np && w.active[j] && theta(jj) > w.lo[j] + 1e-9 && max_sensitivity(w, theta, j) >= 1e-4;
    if (j < w.np && !act && !w.fixed[j]) {
      const Slot s = w.slot[j];
      out.unresolved[static_cast<std::size_t>(s.c)][s.k] = true;
    }
    if (!act) {
      a.row(jj).setZero();
      a.col(jj).setZero();
      a(jj, jj) = 1.0;
    } else {
      ++nfree;
    }
  }
  out.free_params = nfree;
  const Eigen::LDLT<Mat> ldlt(a);
  bool singular = ldlt.info() != Eigen::Success;
  const Vec dvec = ldlt.vectorD();
  const double dmax = dvec.cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < dvec.size(); ++j) {
    if (!(dvec(j) > 1e-14 * dmax)) singular = true;
  }
  Mat cov = Mat::Identity();
  if (!singular) {
    const Mat ainv = ldlt.solve(Mat::Identity());
    // Sandwich A^-1 B A^-1 with B = sum_ab (J_a / v_a) Sigma_ab (J_b / v_b)^T: the estimates of one record
    // are correlated across tau and order; the diagonal weights ignore that, the covariance must not.
    // The correlations come from the closed forms' variograms: not with a caller's model.
    bool can_correlate = options.model.eval == nullptr;
    for (std::size_t i = 0; i < w.n; ++i) {
      if (w.usable[i] && (w.pts[i].m == 0U || w.pts[i].count == 0U || w.pts[i].decimation == 0U)) can_correlate = false;
    }
    out.correlated_covariance = can_correlate;
    if (can_correlate) {
      store_jacobian(w, theta);
      model::Params pm;
      fill_params(w, theta, pm);
      // With a1 taken from the means, D_hat^1 - a1_hat^2 tau^2 does not carry the cross term 2 a1 tau e_bar.
      if (a1_points > 0U) pm.present[static_cast<std::size_t>(Component::kBias)] = false;
      // The correlations are those of the reported model: an unresolved amplitude is reported as 0, so it is 0
      // here too (at its lower bound it would otherwise still count as a deterministic term below, and keep
      // every far-apart pair with its full lag sums for a mean increment of ~1e-20 of its start).
      for (std::size_t j = 0; j < w.np; ++j) {
        const Slot s = w.slot[j];
        if (out.unresolved[static_cast<std::size_t>(s.c)][s.k] && !is_rate_param(s.c, s.k)) {
          pm.value[static_cast<std::size_t>(s.c)][s.k] = 0.0;
        }
      }
      auto deterministic = [&](Component c) {
        const auto ci = static_cast<std::size_t>(c);
        return pm.present[ci] && (pm.value[ci][0] != 0.0 || (c == Component::kPoly && pm.value[ci][1] != 0.0));
      };
      const bool has_deterministic = deterministic(Component::kBias) || deterministic(Component::kRamp) || deterministic(Component::kPoly);
      // A sinusoid correlates every pair of taus (its phase term and its cross term with the noise at its
      // frequency, both closed forms): far-apart pairs get those terms without the lag sums.
      const auto sin_i = static_cast<std::size_t>(Component::kSinusoid);
      const bool has_sinusoid = pm.has(Component::kSinusoid) && pm.value[sin_i][0] > 0.0 && pm.value[sin_i][1] > 0.0;
      Mat bmat = Mat::Zero();
      // tr(W Sigma) and tr((W Sigma)^2) for chi2's distribution (FitResult::chi2_edof).
      double tr1 = 0.0;
      double tr2 = 0.0;
      for (std::size_t i = 0; i < w.n; ++i) {
        if (!w.usable[i]) continue;
        for (std::size_t k = i; k < w.n; ++k) {
          if (!w.usable[k]) continue;
          const double ratio = static_cast<double>(w.pts[i].m) / static_cast<double>(w.pts[k].m);
          // Far-apart taus are weakly correlated through the squares (left out, documented) but not through
          // the deterministic cross term (every mean increment sees the same end-to-end noise).
          const bool far = (ratio > 8.0 || ratio < 0.125) && !has_deterministic;
          if (far && !has_sinusoid) continue;
          const double c = estimate_covariance(pm, w.pts[i], w.pts[k], nullptr, !far) / (w.dmod[i] * w.dmod[k]);
          if (k == i) tr1 += c / w.var[i];
          tr2 += (k == i ? 1.0 : 2.0) * c * c / (w.var[i] * w.var[k]);
          Vec ji = Vec::Zero();
          Vec jk = Vec::Zero();
          for (std::size_t j = 0; j < w.np; ++j) {
            if (!w.fixed[j] && !(a(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)) == 1.0 && !w.active[j])) {
              ji(static_cast<Eigen::Index>(j)) = w.jac[i][j] / w.var[i];
              jk(static_cast<Eigen::Index>(j)) = w.jac[k][j] / w.var[k];
            }
          }
          bmat.noalias() += c * ji * jk.transpose();
          if (k != i) bmat.noalias() += c * jk * ji.transpose();
        }
      }
      for (std::size_t j = 0; j < kMaxFitParams; ++j) {
        const bool act = j < w.np && !w.fixed[j] && !out.unresolved[static_cast<std::size_t>(w.slot[j].c)][w.slot[j].k];
        if (!act) {
          bmat.row(static_cast<Eigen::Index>(j)).setZero();
          bmat.col(static_cast<Eigen::Index>(j)).setZero();
        }
      }
      cov.noalias() = ainv * bmat * ainv;
      if (tr1 > 0.0 && tr2 > 0.0 && std::isfinite(tr1) && std::isfinite(tr2)) {
        const double n_used = static_cast<double>(out.points_used);
        out.chi2_scale = tr1 / n_used;
        out.chi2_edof = tr1 * tr1 / (n_used * tr2);  // per point; times dof below
      }
    } else {
      cov = ainv;
    }
  }
  fill_params(w, theta, out.params);
  // An unresolved amplitude is reported as 0 (the data cannot tell it from zero; its start or bound value
  // would be a meaningless number); an unresolved time constant keeps its value (it must stay > 0).
  for (std::size_t j = 0; j < w.np; ++j) {
    const Slot s = w.slot[j];
    if (out.unresolved[static_cast<std::size_t>(s.c)][s.k] && !is_rate_param(s.c, s.k)) {
      out.params.value[static_cast<std::size_t>(s.c)][s.k] = 0.0;
    }
  }
  for (std::size_t j = 0; j < w.np; ++j) {
    const Slot s = w.slot[j];
    const auto ci = static_cast<std::size_t>(s.c);
    const auto jj = static_cast<Eigen::Index>(j);
    const double v = std::exp(theta(jj));
    out.stderr_si[ci][s.k] = (out.unresolved[ci][s.k] || singular) ? HUGE_VAL : v * std::sqrt(std::fmax(cov(jj, jj), 0.0));
  }
  if (a1_points > 0U) {
    // Signed a1 and its stderr: the variance of the mean first increment under the fitted model / tau^2,
    // averaged over the (almost perfectly correlated) order-1 points.
    model::Params pm;
    fill_params(w, theta, pm);
    double se_sum = 0.0;
    std::size_t se_n = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const model::SfPoint& p = points[i];
      if (!(w.usable[i] && p.order == 1U && p.has_mean && std::isfinite(p.mean) && p.m > 0U && p.count > 0U)) continue;
      double mean_cov = 0.0;
      estimate_covariance(pm, p, p, &mean_cov);
      se_sum += std::sqrt(std::fmax(mean_cov, 0.0)) / p.tau_s;
      ++se_n;
    }
    const auto bi = static_cast<std::size_t>(Component::kBias);
    out.params.value[bi][0] = a1_mean;
    out.stderr_si[bi][0] = se_n > 0U ? se_sum / static_cast<double>(se_n) : HUGE_VAL;
    out.unresolved[bi][0] = false;
    out.bias_from_mean = true;
  }
  out.dof = static_cast<unsigned>(out.points_used) > nfree ? static_cast<unsigned>(out.points_used) - nfree : 0U;
  out.chi2_dof = out.dof > 0U ? out.chi2 / out.dof : HUGE_VAL;
  // Satterthwaite: h = tr(W Sigma)^2 / tr((W Sigma)^2) for the n residuals, scaled to the dof left after the
  // fit (the fitted parameters remove about P of the tr terms' share).
  out.chi2_edof = out.chi2_edof > 0.0 ? out.chi2_edof * out.dof : static_cast<double>(out.dof);
  locate_misfit(w, theta, out);
  if (singular) return out.status = FitStatus::kSingular;
  if (!out.converged) return out.status = FitStatus::kNotConverged;
  return out.status = FitStatus::kOk;
}

}  // namespace

FitStatus fit_sf(const model::SfPoint* points, std::size_t count, const ComponentSet& set, const FitOptions& options,
                 FitResult& out) {
  // Ramp / poly with mean increments: the polynomial from the means, the rest from the centred moments
  // (poly_means.hpp; it fits the rest through this function).
  if (poly_means_applies(points, count, set, options)) return fit_sf_poly_means(points, count, set, options, out);
  // A sinusoid's chi2 is rugged in f: D^N ~ sin^(2N)(pi f tau) has its bump at tau = 1/(2 f) and nulls at
  // multiples of 1/f, sampled at the ladder's taus, so local minima lie ~1/tau_max apart in f while the bump
  // alone places f only within the ladder's spacing. Its start therefore always comes from the grid search
  // (every f on 96 + 41 values scored by the amplitudes' NNLS, i.e. by the whole bump/null pattern, then LM
  // from the 2 best); the default 6-point grid ended in a wrong basin in about half of the sinusoid recovery
  // records (tests/fit/test_fit_recovery.cpp).
  if (set.has(Component::kSinusoid) && options.grid_starts == 0U) {
    FitOptions with_grid = options;
    with_grid.grid_starts = kSinusoidGridStarts;
    return fit_direct(points, count, set, with_grid, out);
  }
  return fit_direct(points, count, set, options, out);
}

}  // namespace driftwatch::fit
