// fit_sf (fit.hpp): checks the points and parameters, picks the start (data-driven amplitudes, the default
// 6-point grid per time constant or the grid search, grid_start.hpp), runs Levenberg-Marquardt
// (levenberg_marquardt.hpp) and reports values, standard errors (sandwich.hpp), chi2 and where the model misses.
#include "fit/fit.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "fit/grid_start.hpp"
#include "fit/levenberg_marquardt.hpp"
#include "fit/poly_means.hpp"
#include "fit/problem.hpp"
#include "fit/sandwich.hpp"
#include "model/structure_function.hpp"

namespace driftwatch::fit {

using model::Component;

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

namespace {

using namespace detail;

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

// The fit proper (fit_sf below chooses the path and the start search).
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
      const double ones[model::kMaxParams] = {1.0, 1.0, 1.0};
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
      theta(static_cast<Eigen::Index>(j)) = std::log(p0.value[static_cast<std::size_t>(w.slot[j].c)][w.slot[j].k]);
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
    // A resonance's beta and f0 come with the caller's bounds around a spectral estimate (characterise): the
    // grid spans those bounds instead of the whole tau range (which would put every f0 trial at a bound).
    double glo = rate_lo;
    double ghi = rate_hi;
    const auto gci = static_cast<std::size_t>(w.slot[j].c);
    if (w.slot[j].c == Component::kResonance && options.lower[gci][w.slot[j].k] > 0.0 &&
        options.upper[gci][w.slot[j].k] > options.lower[gci][w.slot[j].k]) {
      glo = std::log(options.lower[gci][w.slot[j].k]);
      ghi = std::log(options.upper[gci][w.slot[j].k]);
    }
    for (int gidx = 0; gidx < kGrid; ++gidx) {
      Vec trial = theta;
      trial(static_cast<Eigen::Index>(j)) = glo + (ghi - glo) * (static_cast<double>(gidx) + 0.5) / kGrid;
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
      sandwich_covariance(w, theta, a, ainv, a1_points > 0U, out, cov);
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
