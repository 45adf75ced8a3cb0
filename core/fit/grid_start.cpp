#include "fit/grid_start.hpp"

#include <algorithm>
#include <cmath>

#include "fit/nnls.hpp"
#include "fit/special.hpp"

namespace driftwatch::fit::detail {

namespace {

constexpr std::size_t kMaxGrid = 128;     // values per shape parameter
constexpr std::size_t kMaxStarts = 16;    // best grid points kept
constexpr int kSinusoidGrid = 96;         // coarse log-spaced frequencies
constexpr int kSinusoidFine = 20;         // finer values per coarse step, each side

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

}  // namespace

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

}  // namespace driftwatch::fit::detail
