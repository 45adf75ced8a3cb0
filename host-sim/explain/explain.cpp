#include "explain/explain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <thread>

#include "explain/expected_sf.hpp"
#include "explain/periodogram.hpp"
#include "explain/window_means.hpp"
#include "math_constants.hpp"

namespace driftwatch::explain {
namespace {

using model::Component;
// A periodogram peak this many times its local background is a line, not noise: the largest of ~10^5
// exponential bins is about 12 times their mean, so noise alone does not reach it.
constexpr double kMinPeakToBackground = 50.0;
// Monte Carlo runs of the bands that decide gm_rate vs rrw (4 bands per decision): the suite's 30, which the
// rule was calibrated and validated with.
constexpr unsigned kDecisionBandRuns = 30;

std::size_t idx(Component c) { return static_cast<std::size_t>(c); }

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string g3(double v) { return fmt("%.3g", v); }

bool has(const std::vector<Component>& cs, Component c) { return std::find(cs.begin(), cs.end(), c) != cs.end(); }

// sd of ln D before any band exists: ln of a chi2_nu / nu variable has variance ~ 2 / nu, with the EDF of an
// overlapping estimate roughly count / (N m) (white rate; Greenhall & Riley 2003 give the exact values).
std::vector<double> rough_sd(const RecordSf& meas, double floor) {
  std::vector<double> s;
  for (const SfPoint& p : meas.points) {
    const double edf = std::max(1.0, static_cast<double>(p.count) / (static_cast<double>(p.order) * p.m));
    s.push_back(std::sqrt(2.0 / edf + floor * floor));
  }
  return s;
}

struct BandedData {
  FitData data;
  std::vector<double> sd_mc;
};

FitData make_data(const RecordSf& meas, const Band& band, const model::Params& fitted, double floor,
                  std::vector<double>& bias_out) {
  FitData d;
  d.points = &meas.points;
  d.shape = {meas.tau0_s, static_cast<double>(meas.samples) * meas.tau0_s};
  const std::size_t n = meas.points.size();
  d.sd_ln.resize(n);
  d.bias_ln.resize(n);
  const std::vector<double> rough = rough_sd(meas, floor);
  for (std::size_t i = 0; i < n; ++i) {
    const SfPoint& p = meas.points[i];
    const double e = expected_sf(fitted, p.order, p.tau_s, d.shape);
    if (std::isfinite(band.sd_ln[i]) && e > 0.0) {
      d.sd_ln[i] = std::sqrt(band.sd_ln[i] * band.sd_ln[i] + floor * floor);
      d.bias_ln[i] = band.center_ln[i] - std::log(e);
    } else {
      d.sd_ln[i] = rough[i];
      d.bias_ln[i] = 0.0;
    }
  }
  bias_out = d.bias_ln;
  const ReplicaChi2 rc = replica_chi2(band, d.sd_ln);
  d.replica_chi2_mean = rc.mean;
  d.replica_chi2_var = rc.var;
  return d;
}

// The verdict (fit/verdict.hpp) of a model on its own band: chi2 against the band's replicas' chi2
// distribution, Satterthwaite-matched (scale = mean / n, edof = 2 mean^2 / var scaled to dof / n); without
// replicas (no band yet) the points are taken as independent.
void judge_view(ModelView& v, const FitData& d) {
  const double n = static_cast<double>(v.fit.points);
  const double dof = v.fit.points > v.fit.free_params ? n - static_cast<double>(v.fit.free_params) : 0.0;
  double scale = 1.0;
  double edof = dof;
  if (d.replica_chi2_mean > 0.0 && d.replica_chi2_var > 0.0 && n > 0.0) {
    scale = d.replica_chi2_mean / n;
    edof = 2.0 * d.replica_chi2_mean * d.replica_chi2_mean / d.replica_chi2_var * dof / n;
  }
  v.chi2_edof = edof;
  v.chi2_dof_limit = fit::misfit_limit(scale, edof);
  bool unresolved = false;
  for (model::Component c : v.fit.components) {
    const auto ci = static_cast<std::size_t>(c);
    for (std::size_t k = 0; k < model::info(c).param_count; ++k)
      unresolved = unresolved || std::isinf(v.fit.stderr_si.value[ci][k]);
  }
  v.verdict = fit::judge(v.fit.status, dof > 0.0 ? v.chi2_dof : 0.0, v.chi2_dof_limit, unresolved);
  v.status = fit::to_string(v.verdict);
  if (v.verdict == fit::Verdict::kUnresolved) {
    char sep = ':';
    for (model::Component c : v.fit.components) {
      const model::ComponentInfo& ci = model::info(c);
      for (std::size_t k = 0; k < ci.param_count; ++k) {
        if (!std::isinf(v.fit.stderr_si.value[static_cast<std::size_t>(c)][k])) continue;
        v.status += sep + std::string(ci.name) + (ci.param_count > 1U ? "." + std::string(ci.params[k].name) : "");
        sep = ',';
      }
    }
  }
}

ModelView view_of(const ModelFit& fit, const RecordSf& meas, const FitData& d, double z) {
  ModelView v;
  v.fit = fit;
  const std::size_t n = meas.points.size();
  v.center_ln.resize(n);
  v.sd_ln = d.sd_ln;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = expected_sf(fit.params, meas.points[i].order, meas.points[i].tau_s, d.shape);
    v.center_ln[i] = (e > 0.0 ? std::log(e) : -700.0) + d.bias_ln[i];
  }
  const double c2 = chi2_of(fit.params, d);
  v.chi2_dof = fit.points > fit.free_params ? c2 / static_cast<double>(fit.points - fit.free_params) : 0.0;
  v.fit.chi2 = c2;
  v.misfit = find_misfit(meas, v.center_ln, v.sd_ln, z);
  judge_view(v, d);
  return v;
}

// Window noise of a model's stationary random part for `windows` windows: D^1_random(Tw) / Tw^2.
double window_noise(const model::Params& random_part, double tau0, std::size_t n, std::size_t windows) {
  const double tw = static_cast<double>(n / windows) * tau0;
  const RecordShape shape{tau0, static_cast<double>(n) * tau0};
  return std::max(expected_sf(random_part, 1, tw, shape) / (tw * tw), 1e-300);
}

model::Params random_part_of(const model::Params& p) {
  model::Params r = p;
  for (Component c : {Component::kBias, Component::kRamp, Component::kPoly, Component::kBiasStep,
                      Component::kSinusoid})
    r.present[idx(c)] = false;
  return r;
}

// Log-log slope of the excess (measurement minus baseline band center) over the above-band points of one order.
bool excess_slope(const RecordSf& meas, const ModelView& base, unsigned order, double z, double& slope,
                  double& lo, double& hi) {
  std::vector<double> x, y;
  lo = HUGE_VAL;
  hi = 0.0;
  for (std::size_t i = 0; i < meas.points.size(); ++i) {
    const SfPoint& p = meas.points[i];
    if (p.order != order) continue;
    const double zz = (std::log(p.sf) - base.center_ln[i]) / base.sd_ln[i];
    if (zz <= z) continue;
    const double ex = p.sf - std::exp(base.center_ln[i]);
    if (!(ex > 0.0)) continue;
    x.push_back(std::log(p.tau_s));
    y.push_back(std::log(ex));
    lo = std::min(lo, p.tau_s);
    hi = std::max(hi, p.tau_s);
  }
  if (x.size() < 2U) return false;
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(x.size());
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  slope = sxx > 0.0 ? sxy / sxx : 0.0;
  return true;
}

std::string orders_seen(const std::vector<Misfit>& mf, bool above) {
  std::string s;
  for (unsigned n = 1; n <= kOrders; ++n) {
    bool any = false;
    for (const Misfit& m : mf)
      if (m.order == n && m.above == above) any = true;
    if (any) s += (s.empty() ? "" : ",") + std::to_string(n);
  }
  return s.empty() ? "none" : s;
}

std::string evidence_for(Component c, const double* p, const RecordSf& meas, const ModelView& base,
                         const std::vector<Candidate>& cands, double z, const StepVsRrw& wt, const GmVsRrw& gr) {
  std::string slopes;
  for (unsigned n = 1; n <= kOrders; ++n) {
    double sl = 0.0, lo = 0.0, hi = 0.0;
    if (excess_slope(meas, base, n, z, sl, lo, hi))
      slopes += (slopes.empty() ? "" : "; ") + std::string("D^") + std::to_string(n) + " excess slope " + fmt("%.1f", sl) +
                " over " + g3(lo) + "-" + g3(hi) + " s";
  }
  if (slopes.empty()) slopes = "no order has two above-band points";
  const std::string above = orders_seen(base.misfit, true);
  auto dbic = [&](Component k) {
    for (const Candidate& cd : cands)
      if (cd.component == k && cd.ok) return cd.delta_bic;
    return 0.0;
  };
  // "it beats OTHER by dBIC x", when OTHER competed in this round.
  auto beats = [&](Component self, Component other) -> std::string {
    for (const Candidate& cd : cands)
      if (cd.component == other && cd.ok)
        return std::string("; it beats ") + model::info(other).name + " by dBIC " + g3(dbic(self) - cd.delta_bic);
    return std::string("; ") + model::info(other).name + " was already in the model";
  };
  std::string s;
  switch (c) {
    case Component::kRamp:
      s = "a rate ramp adds a2^2 tau^4 to D^2 and nothing to D^3 (Eq. 9): the measurement is above the baseline in "
          "orders " + above + " and the excess is steepest in D^2 (" + slopes + ")";
      break;
    case Component::kWhiteAngle:
      s = "white angle noise is flat in every order at C(2N,N) q^2: the excess sits at the shortest taus in orders " +
          above + " (" + slopes + ")";
      break;
    case Component::kGmRate:
      if (p[1] * meas.tau0_s > 0.2) {
        s = "a rate correlated over only 1/beta = " + g3(1.0 / p[1]) + " s (" + g3(1.0 / (p[1] * meas.tau0_s)) +
            " samples) bends the first octave: D^2 and D^3 fall below the baseline at the shortest taus (orders " +
            orders_seen(base.misfit, false) + " below) as a sensor filter's lag-1 correlation does (" + slopes +
            ")" + beats(Component::kGmRate, Component::kBiasInstability);
        break;
      }
      s = "an exponentially correlated rate adds tau^3 below 1/beta = " + g3(1.0 / p[1]) +
          " s and tau beyond it (" + slopes + ")" + beats(Component::kGmRate, Component::kBiasInstability);
      if (gr.valid)
        s += std::string(gr.lnl_gm > gr.lnl_rrw ? "; the window means, too, fit a Gauss-Markov rate better than a random walk"
                                                : "; the window means alone fit a random walk as well or better") +
             " (lnL " + fmt("%.1f", gr.lnl_gm) + " vs " + fmt("%.1f", gr.lnl_rrw) + ")";
      break;
    case Component::kBiasInstability:
      s = "flicker rate adds tau^2 in D^2 and D^3 (Allan floor) (" + slopes + ")" +
          beats(Component::kBiasInstability, Component::kGmRate);
      break;
    case Component::kRrw:
      s = (gr.valid ? std::string(gr.lnl_rrw >= gr.lnl_gm
                                      ? "the window means fit a random walk at least as well as a Gauss-Markov rate"
                                      : "the window means fit a Gauss-Markov rate slightly better, but its bend is not "
                                        "supported by the structure functions") +
                          " (lnL " + fmt("%.1f", gr.lnl_rrw) + " vs " + fmt("%.1f", gr.lnl_gm) + "); "
                    : std::string()) +
          "rate random walk adds tau^3 in D^2 and D^3 (" + slopes +
          "), present in order 3 so not a ramp; window means wander like a random walk (lnL " +
          fmt("%.1f", wt.lnl_rrw) + " vs single step " + fmt("%.1f", wt.lnl_step) + ")";
      break;
    case Component::kSinusoid:
      s = "a sinusoid bumps every order near tau = 0.37/f = " + g3(0.371 / p[1]) + " s with nulls at multiples of 1/f = " +
          g3(1.0 / p[1]) + " s (" + slopes + ")";
      for (const Candidate& cd : cands)
        if (cd.component == Component::kSinusoid && cd.peak.found)
          s += "; f = " + fmt("%.6g", cd.peak.f_hz) + " +- " + g3(cd.peak.f_stderr_hz) +
               " Hz from the rate's periodogram, a line " + g3(cd.peak.peak_to_background) + " times its local background";
      if (p[1] * meas.tau0_s > 0.1)
        s += "; f is within a factor 5 of the Nyquist frequency, so this may stand for sampling or filter structure "
             "of the sensor rather than a physical oscillation";
      break;
    case Component::kBiasStep:
      s = "a bias step adds tau^3/T to D^2 and D^3 like a rate random walk (" + slopes +
          "), but the window means jump once at t = " + g3(p[1]) + " s (lnL single step " + fmt("%.1f", wt.lnl_step) +
          " vs random walk " + fmt("%.1f", wt.lnl_rrw) + ")";
      break;
    default: s = "lowers BIC by " + g3(dbic(c)) + " (" + slopes + ")"; break;
  }
  return s;
}

struct Halves {
  RecordSf sf[2];
  std::vector<double> rate[2];
  std::vector<std::int64_t> counts[2];
  std::vector<sf::SampleStatus> status[2];
  double lsb_rad_s = 0.0;
  double offset_s[2] = {0.0, 0.0};
};

// sd and bias of a half-record point from the full record's band: variance ~ 1 / length, bias ~ 1 / EDF.
FitData half_data(const RecordSf& half, const RecordSf& full, const FitData& full_data) {
  std::map<std::pair<unsigned, std::uint32_t>, std::size_t> where;
  for (std::size_t i = 0; i < full.points.size(); ++i) where[{full.points[i].order, full.points[i].m}] = i;
  FitData d;
  d.points = &half.points;
  d.shape = {half.tau0_s, static_cast<double>(half.samples) * half.tau0_s};
  for (const SfPoint& p : half.points) {
    auto it = where.find({p.order, p.m});
    if (it == where.end()) {
      d.sd_ln.push_back(1.0);
      d.bias_ln.push_back(0.0);
      continue;
    }
    d.sd_ln.push_back(full_data.sd_ln[it->second] * std::sqrt(2.0));
    d.bias_ln.push_back(full_data.bias_ln[it->second] * 2.0);
  }
  return d;
}

double mean_rate(const std::vector<double>& r) {
  double s = 0.0;
  for (double v : r) s += v;
  return r.empty() ? 0.0 : s / static_cast<double>(r.size());
}

// Hold-out error of a model fitted on half `a`, predicting half `b` (see explain.hpp).
// A bias step is a one-off event. When the full record's change point lies in half a, the step (at that
// time, which the extended model states like its components; size from half a's means before and after it)
// is subtracted from half a's counts and the rest of the
// model is fitted to the corrected half's structure functions: fitted together with the step, the random
// part traded against it (on a half whose long taus the step dominates, arw went to 0 for a short-tau
// gm_angle and under-predicted the other half). When it lies in half b, half a holds no step to fit (one
// fitted anyway sits at a spurious change point and absorbs part of the random drift) and neither model can
// predict it in half b: the step is left out.
double holdout_error(std::vector<Component> cs, const Halves& h, int a, int b, const RecordSf& full,
                     const FitData& full_data, double step_at_s) {
  RecordSf corrected;
  const RecordSf* train = &h.sf[a];
  if (has(cs, Component::kBiasStep)) {
    const double lo = h.offset_s[a];
    const double hi = lo + static_cast<double>(h.rate[a].size()) * full.tau0_s;
    const auto from = static_cast<std::size_t>(std::llround((step_at_s - lo) / full.tau0_s));
    if (step_at_s >= lo && step_at_s < hi && from > 0U && from < h.rate[a].size()) {
      double before = 0.0, after = 0.0;
      for (std::size_t k = 0; k < h.rate[a].size(); ++k) (k < from ? before : after) += h.rate[a][k];
      before /= static_cast<double>(from);
      after /= static_cast<double>(h.rate[a].size() - from);
      const auto step_counts = static_cast<std::int64_t>(std::llround((after - before) / h.lsb_rad_s));
      std::vector<std::int64_t> c = h.counts[a];
      for (std::size_t k = from; k < c.size(); ++k) c[k] -= step_counts;
      corrected = record_sf(c, h.status[a], h.lsb_rad_s, full.tau0_s);
      train = &corrected;
    }
    cs.erase(std::find(cs.begin(), cs.end(), Component::kBiasStep));
  }
  const FitData da = half_data(*train, full, full_data);
  const FitData db = half_data(h.sf[b], full, full_data);
  model::Params fixed;
  ModelFit f = fit_model(cs, da, fixed);
  if (!f.ok) return NAN;
  const std::vector<double> r = residuals(f.params, db);
  double s = 0.0;
  std::size_t used = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (h.sf[b].points[i].order < 2U) continue;  // D^1 carries the unpredictable turn-on bias
    s += r[i] * r[i];
    ++used;
  }
  return used == 0U ? NAN : s / static_cast<double>(used);
}

}  // namespace

std::vector<Misfit> find_misfit(const RecordSf& meas, const std::vector<double>& center_ln,
                                const std::vector<double>& sd_ln, double z) {
  std::vector<Misfit> out;
  for (unsigned n = 1; n <= kOrders; ++n) {
    Misfit cur;
    bool open = false;
    for (std::size_t i = 0; i < meas.points.size(); ++i) {
      const SfPoint& p = meas.points[i];
      if (p.order != n) continue;
      const double zz = (std::log(p.sf) - center_ln[i]) / sd_ln[i];
      const bool out_band = std::fabs(zz) > z;
      const bool above = zz > 0.0;
      if (open && (!out_band || above != cur.above)) {
        out.push_back(cur);
        open = false;
      }
      if (!out_band) continue;
      const double factor = std::exp(std::log(p.sf) - center_ln[i]);
      if (!open) {
        cur = Misfit{};
        cur.order = n;
        cur.tau_lo_s = p.tau_s;
        cur.above = above;
        cur.factor = factor;
        open = true;
      }
      cur.tau_hi_s = p.tau_s;
      ++cur.points;
      if (std::fabs(zz) > cur.max_abs_z) {
        cur.max_abs_z = std::fabs(zz);
        cur.factor = factor;
      }
    }
    if (open) out.push_back(cur);
  }
  return out;
}

StepEstimate change_point(const std::vector<double>& rate, double tau0_s) {
  StepEstimate st;
  const std::size_t n = rate.size();
  if (n < 40U) return st;
  std::vector<double> cum(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) cum[i + 1] = cum[i] + rate[i];
  const double total = cum[n];
  double best = -1.0;
  std::size_t bk = n / 2;
  for (std::size_t k = n / 20; k <= n - n / 20; ++k) {
    const double kk = static_cast<double>(k);
    const double d = cum[k] - kk / static_cast<double>(n) * total;
    const double score = d * d / (kk * (static_cast<double>(n) - kk));
    if (score > best) {
      best = score;
      bk = k;
    }
  }
  st.at_s = static_cast<double>(bk) * tau0_s;
  const double before = cum[bk] / static_cast<double>(bk);
  const double after = (total - cum[bk]) / static_cast<double>(n - bk);
  st.size_rad_s = after - before;
  return st;
}

ExplainResult explain(const ExplainInput& in, const ExplainOptions& opt) {
  ExplainResult res;
  if (!(in.tau0_s > 0.0) || !(in.lsb_rad_s > 0.0)) throw std::runtime_error("explain: tau0 and LSB must be positive");
  const std::size_t n = in.counts.size();
  std::size_t valid = 0;
  std::int64_t first = 0;
  bool constant = true;
  bool seen = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in.status.empty() && in.status[i] != sf::SampleStatus::kValid) continue;
    ++valid;
    if (!seen) {
      first = in.counts[i];
      seen = true;
    } else if (in.counts[i] != first) {
      constant = false;
    }
  }
  if (valid == 0U) throw std::runtime_error(in.name + ": no valid samples (the column is empty or all missing)");
  if (constant)
    throw std::runtime_error(in.name + ": constant data (every valid sample is " +
                             fmt("%.9g", static_cast<double>(first) * in.lsb_rad_s) +
                             " rad/s): the structure functions are a pure bias, there is no noise to explain");
  const std::size_t min_samples = 512;
  if (valid < min_samples)
    throw std::runtime_error(in.name + ": " + std::to_string(valid) + " valid samples is too short to test a misfit (explain needs >= " +
                             std::to_string(min_samples) + ")");

  std::vector<double> rate(n);
  std::vector<bool> okv(n, true);
  {
    double last = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const bool v = in.status.empty() || in.status[i] == sf::SampleStatus::kValid;
      okv[i] = v;
      rate[i] = v ? static_cast<double>(in.counts[i]) * in.lsb_rad_s : last;
      last = rate[i];
    }
  }
  res.rate_mean_rad_s = mean_rate(rate);
  res.meas = record_sf(in.counts, in.status, in.lsb_rad_s, in.tau0_s);
  const RecordSf& meas = res.meas;
  if (meas.points.size() < 12U) throw std::runtime_error(in.name + ": too few structure-function points to test a misfit");
  const RecordShape shape{in.tau0_s, static_cast<double>(n) * in.tau0_s};

  // 2. Baseline: rough fit, band, refit with the band's weights.
  FitData d0;
  d0.points = &meas.points;
  d0.shape = shape;
  d0.sd_ln = rough_sd(meas, opt.sd_floor);
  model::Params fixed;
  ModelFit f0 = fit_model(opt.baseline, d0, fixed);
  if (!f0.ok) throw std::runtime_error(in.name + ": the baseline fit failed (no finite model matches the data)");
  BandOptions bo;
  bo.runs = opt.mc_runs;
  bo.threads = opt.threads;
  bo.seed = opt.seed;
  bo.lsb_rad_s = in.lsb_rad_s;
  const Band band0 = monte_carlo_band(f0.params, meas, bo);
  std::vector<double> bias;
  FitData d1 = make_data(meas, band0, f0.params, opt.sd_floor, bias);
  ModelFit f1 = fit_model(opt.baseline, d1, fixed, &f0.params);
  // Keep the better of the two fits on the band's weights (chi2 of f0 was on the rough weights).
  f0.chi2 = chi2_of(f0.params, d1);
  if (!f1.ok || f1.chi2 > f0.chi2) f1 = f0;
  res.baseline = view_of(f1, meas, d1, opt.z_band);
  res.notes.push_back("baseline " + component_list(opt.baseline) + ": chi2/dof " + g3(res.baseline.chi2_dof) + ", " +
                      std::to_string(res.baseline.misfit.size()) + " misfit run(s)");
  for (std::size_t i = 0; i < meas.points.size(); ++i) {
    const double c = std::log(meas.points[i].sf);
    const double s = std::isfinite(band0.sd_ln[i]) ? band0.sd_ln[i] : d1.sd_ln[i];
    res.meas_ci_lo_ln.push_back(c - s);
    res.meas_ci_hi_ln.push_back(c + s);
  }
  res.change_point = change_point(rate, in.tau0_s);

  // 4. Causes, greedy.
  // Parameters held in the fits: bias_step's time (the change point), a named sinusoid's f (periodogram).
  SpectralPeak sinusoid_peak;
  auto held_for = [&](const std::vector<Component>& cs) {
    model::Params h;
    if (has(cs, Component::kBiasStep)) h.set(Component::kBiasStep, 0.0, res.change_point.at_s);
    if (has(cs, Component::kSinusoid) && sinusoid_peak.found) h.set(Component::kSinusoid, 0.0, sinusoid_peak.f_hz);
    return h;
  };
  std::vector<Component> model_cs = opt.baseline;
  ModelFit current = f1;
  FitData dc = d1;           // band data (sd, bias) of the current model
  bool dc_is_current = false;  // dc comes from a band of `current` (not of the baseline)
  const bool misfits = !res.baseline.misfit.empty();
  if (!misfits) res.notes.push_back("the measurement stays inside the baseline band: the baseline suffices");
  for (unsigned round = 0; misfits && round < opt.max_causes; ++round) {
    std::vector<Candidate> cands;
    // The candidates' fits are independent: spread them over opt.threads threads (same results in the
    // same order whatever the thread count).
    std::vector<Component> todo;
    for (Component c : opt.candidates)
      if (!has(model_cs, c)) todo.push_back(c);
    cands.assign(todo.size(), Candidate{});
    auto fit_candidates = [&](std::size_t start, std::size_t stride) {
      for (std::size_t q = start; q < todo.size(); q += stride) {
        const Component c = todo[q];
        std::vector<Component> cs = model_cs;
        cs.push_back(c);
        model::Params fx = held_for(cs);
        Candidate cd;
        cd.component = c;
        ModelFit fr = fit_model(cs, dc, fx, &current.params);
        // A sinusoid's f from the rate's periodogram, tried in a refit with f held: the strongest line within a
        // factor 3 of the structure functions' estimate, else the strongest line of the whole band (the
        // structure functions' f can be far off: a z = 1000 line at 1.71 Hz was fitted at the 50 Hz bound).
        if (c == Component::kSinusoid && fr.ok) {
          const double f_sf = fr.params.get(Component::kSinusoid, 1);
          SpectralPeak pk = spectral_peak(rate, in.tau0_s, f_sf / 3.0, f_sf * 3.0);
          if (!pk.found || pk.peak_to_background < kMinPeakToBackground)
            pk = spectral_peak(rate, in.tau0_s, 2.0 / shape.duration_s, 0.5 / in.tau0_s);
          if (pk.found && pk.peak_to_background >= kMinPeakToBackground) {
            fx.set(Component::kSinusoid, 0.0, pk.f_hz);
            const ModelFit fp = fit_model(cs, dc, fx, &current.params);
            cd.f_sf_hz = f_sf;
            // The line's f is held when it is the structure functions' line (within 10 %: their f resolution)
            // or when holding it fits the structure functions better (a grid start far off: in the suite, chi2
            // 10^5-10^6 with f free against ~10 with the line). Otherwise the structure functions' "sinusoid"
            // stands for something else than the strongest line (ADIS16405 imu1 z: chi2 5817 with its own f,
            // 12660 at the line) and keeps its own f.
            if (fp.ok) {
              if (std::fabs(pk.f_hz / f_sf - 1.0) <= 0.1 || fp.chi2 < fr.chi2) {
                fr = fp;
                cd.peak = pk;
              }
            }
          }
        }
        cd.ok = fr.ok;
        if (fr.ok) {
          cd.chi2 = fr.chi2;
          cd.bic = fr.bic();
          cd.delta_bic = current.bic() - cd.bic;
          cd.params = fr.params;
        }
        cands[q] = cd;
      }
    };
    {
      const std::size_t nt = std::max<std::size_t>(1U, std::min<std::size_t>(opt.threads, todo.size()));
      std::vector<std::thread> pool;
      for (std::size_t t = 1; t < nt; ++t) pool.emplace_back(fit_candidates, t, nt);
      fit_candidates(0, nt);
      for (std::thread& t : pool) t.join();
    }
    if (round == 0U) res.candidates = cands;
    // Best by BIC.
    const Candidate* best = nullptr;
    for (const Candidate& cd : cands)
      if (cd.ok && (best == nullptr || cd.delta_bic > best->delta_bic)) best = &cd;
    if (best == nullptr || best->delta_bic < opt.min_delta_bic) {
      if (round == 0U)
        res.notes.push_back("no candidate lowers BIC by " + g3(opt.min_delta_bic) + " (best: " +
                            (best ? std::string(model::info(best->component).name) + " " + g3(best->delta_bic) : "none") +
                            "): the misfit is not explained by one added component");
      break;
    }
    Candidate chosen = *best;
    StepVsRrw wt;
    GmVsRrw gr;
    double own_chi2_gm = NAN, own_chi2_rrw = NAN;
    // A candidate that passed the BIC threshold this round, or nullptr.
    auto find_ok = [&](Component k) -> const Candidate* {
      for (const Candidate& cd : cands)
        if (cd.component == k && cd.ok && cd.delta_bic >= opt.min_delta_bic) return &cd;
      return nullptr;
    };
    const double step_noise = window_noise(random_part_of(current.params), in.tau0_s, n, 32);
    // bias_step vs rrw: both add tau^3 / T-like rises to D^2 and D^3 (a step: tau^3 / T), which the structure
    // functions alone cannot separate. A best bias step whose window means do not jump like a single step
    // (the random walk's likelihood is higher) is out, and the best of the other candidates is taken.
    if (chosen.component == Component::kBiasStep && find_ok(Component::kRrw) != nullptr) {
      wt = step_vs_rrw(rate, in.tau0_s, step_noise, res.change_point.at_s);
      if (wt.valid && !(wt.lnl_step > wt.lnl_rrw)) {
        const Candidate* next = nullptr;
        for (const Candidate& cd : cands)
          if (cd.ok && cd.component != Component::kBiasStep && (next == nullptr || cd.delta_bic > next->delta_bic)) next = &cd;
        chosen = *next;
      }
      res.notes.push_back(std::string("bias_step vs rrw: window-mean lnL step ") + fmt("%.1f", wt.lnl_step) + ", rrw " +
                          fmt("%.1f", wt.lnl_rrw) + " -> " + model::info(chosen.component).name);
    }
    // gm_rate vs rrw: both add tau^3 in D^2 and D^3 up to 1/beta and both beat the baseline by far; the
    // first-round chi2 uses the baseline's band, whose sd is far too small at the long taus where either
    // dominates (a rrw record's realised long-tau dip then reads as a gm_rate bend). So each is refitted with
    // its own Monte Carlo band, and gm_rate is named only when it lowers that chi2 below rrw's by
    // opt.gm_over_rrw_chi2 and the record holds opt.gm_min_correlation_times of its 1/beta (beta T; with
    // fewer, a random walk's realisation that dips at long tau fits a Gauss-Markov bend as well; calibrated
    // in docs/explain.md). The
    // window means' likelihoods (window_means.hpp, exact covariances) are reported as evidence; they separate
    // the two less well than the own-band chi2 on the calibration records, so they do not decide.
    if (chosen.component == Component::kGmRate || chosen.component == Component::kRrw) {
      const Candidate* gm = find_ok(Component::kGmRate);
      const Candidate* rw = find_ok(Component::kRrw);
      if (gm != nullptr && rw != nullptr) {
        model::Params rest_gm = random_part_of(gm->params), rest_rw = random_part_of(rw->params);
        rest_gm.present[idx(Component::kGmRate)] = false;
        rest_rw.present[idx(Component::kRrw)] = false;
        gr = gm_vs_rrw(rate, in.tau0_s, window_noise(rest_gm, in.tau0_s, n, 64), window_noise(rest_rw, in.tau0_s, n, 64));
        // chi2 of a candidate refitted with its own band (sd and bias), twice: the first-round fit under the
        // baseline's band can be far off (a rrw K 4x low), and so is a band built from it.
        struct OwnFit {
          double chi2 = 0.0;
          model::Params params;
        };
        auto own_band_fit = [&](const Candidate& cd, unsigned threads) {
          std::vector<Component> cs = model_cs;
          cs.push_back(cd.component);
          OwnFit out;
          out.params = cd.params;
          for (unsigned it = 0; it < 2U; ++it) {
            BandOptions bx = bo;
            bx.seed = opt.seed + 7777U + 101U * it + static_cast<std::uint64_t>(cd.component);
            bx.runs = std::min(bo.runs, kDecisionBandRuns);
            bx.threads = threads;
            const Band bd = monte_carlo_band(out.params, meas, bx);
            std::vector<double> bb;
            const FitData dd = make_data(meas, bd, out.params, opt.sd_floor, bb);
            const ModelFit f = fit_model(cs, dd, held_for(cs), &out.params);
            out.chi2 = chi2_of(out.params, dd);
            if (f.ok && f.chi2 < out.chi2) {
              out.chi2 = f.chi2;
              out.params = f.params;
            }
          }
          return out;
        };
        // The two are independent (a band's runs have fixed seeds, whatever the thread count): side by side
        // when there are threads to spare, so their serial fits overlap too.
        OwnFit own_gm, own_rw;
        if (opt.threads > 1U) {
          const unsigned half = opt.threads / 2U;
          std::thread t([&]() { own_rw = own_band_fit(*rw, half); });
          own_gm = own_band_fit(*gm, opt.threads - half);
          t.join();
        } else {
          own_gm = own_band_fit(*gm, 1U);
          own_rw = own_band_fit(*rw, 1U);
        }
        const double c2_gm = own_gm.chi2, c2_rw = own_rw.chi2;
        const double beta = own_gm.params.get(Component::kGmRate, 1);
        const bool resolved = beta * shape.duration_s >= opt.gm_min_correlation_times;
        const bool gm_wins = resolved && c2_rw - c2_gm >= opt.gm_over_rrw_chi2;
        chosen = gm_wins ? *gm : *rw;
        res.notes.push_back("gm_rate vs rrw: chi2 with each one's own band gm_rate " + g3(c2_gm) + ", rrw " + g3(c2_rw) +
                            " (gm_rate needs " + g3(opt.gm_over_rrw_chi2) + " less); window-mean lnL gm_rate " +
                            fmt("%.1f", gr.lnl_gm) + " (1/beta " + g3(gr.beta > 0.0 ? 1.0 / gr.beta : 0.0) + " s), rrw " +
                            fmt("%.1f", gr.lnl_rrw) + "; gm_rate's beta T " + g3(beta * shape.duration_s) + " (needs " +
                            g3(opt.gm_min_correlation_times) + "); own-band fits: gm_rate sigma " +
                            g3(own_gm.params.get(Component::kGmRate, 0)) + " rad/s, beta " +
                            g3(own_gm.params.get(Component::kGmRate, 1)) + " 1/s; rrw K " +
                            g3(own_rw.params.get(Component::kRrw, 0)) + " rad/s^1.5 -> " + model::info(chosen.component).name);
        own_chi2_gm = c2_gm;
        own_chi2_rrw = c2_rw;
      }
    }
    // rrw chosen over gm_rate (or named first) while a bias step also explains the structure functions: the
    // window means decide between a single jump and a random walk.
    if (chosen.component == Component::kRrw) {
      const Candidate* sc = find_ok(Component::kBiasStep);
      if (sc != nullptr) {
        if (!wt.valid) wt = step_vs_rrw(rate, in.tau0_s, step_noise, res.change_point.at_s);
        if (wt.valid && wt.lnl_step > wt.lnl_rrw) chosen = *sc;
        res.notes.push_back(std::string("rrw vs bias_step: window-mean lnL step ") + fmt("%.1f", wt.lnl_step) + ", rrw " +
                            fmt("%.1f", wt.lnl_rrw) + " -> " + model::info(chosen.component).name);
      }
    }
    Cause cause;
    cause.component = chosen.component;
    cause.delta_bic = chosen.delta_bic;
    model_cs.push_back(chosen.component);
    if (chosen.component == Component::kSinusoid && chosen.peak.found) {
      sinusoid_peak = chosen.peak;
      res.notes.push_back("sinusoid f from the rate's periodogram: " + fmt("%.6g", sinusoid_peak.f_hz) + " +- " +
                          g3(sinusoid_peak.f_stderr_hz) + " Hz (peak " + g3(sinusoid_peak.peak_to_background) +
                          " x the local background; the structure functions gave " +
                          g3(chosen.f_sf_hz) + " Hz), held in the fits");
    }
    const model::Params fx = held_for(model_cs);
    current = fit_model(model_cs, dc, fx, &current.params);
    for (std::size_t k = 0; k < model::kMaxParams; ++k) {
      cause.params[k] = current.params.get(chosen.component, k);
      cause.stderr_si[k] = current.stderr_si.get(chosen.component, k);
    }
    if (chosen.component == Component::kBiasStep) {
      cause.params[0] = std::copysign(cause.params[0], res.change_point.size_rad_s);
      cause.stderr_si[1] = 0.0;
    }
    if (chosen.component == Component::kSinusoid && sinusoid_peak.found) cause.stderr_si[1] = sinusoid_peak.f_stderr_hz;
    cause.evidence = evidence_for(chosen.component, cause.params, meas, res.baseline, cands, opt.z_band, wt, gr);
    if (std::isfinite(own_chi2_gm) && (chosen.component == Component::kGmRate || chosen.component == Component::kRrw))
      cause.evidence += "; refitted with each one's own Monte Carlo band, chi2 gm_rate " + g3(own_chi2_gm) + " vs rrw " +
                        g3(own_chi2_rrw) + (chosen.component == Component::kGmRate ? " (the bend is needed)"
                                                                                   : " (the bend is not needed)");
    res.causes.push_back(cause);
    res.notes.push_back("cause " + std::to_string(round + 1) + ": " + model::info(chosen.component).name +
                        " (dBIC " + g3(chosen.delta_bic) + ")");
    // Re-check against the extended model's own band: stop when no misfit remains.
    dc_is_current = false;
    if (round + 1U < opt.max_causes) {
      BandOptions be = bo;
      be.seed = opt.seed + 1000003ULL * (round + 1U);
      const Band band_c = monte_carlo_band(current.params, meas, be);
      std::vector<double> bc;
      dc = make_data(meas, band_c, current.params, opt.sd_floor, bc);
      dc_is_current = true;
      // Refit with the extended model's own band (sd, bias): the baseline's band misstates both when the
      // added component dominates.
      const ModelFit refit = fit_model(model_cs, dc, fx, &current.params);
      if (refit.ok && refit.chi2 <= chi2_of(current.params, dc)) {
        current = refit;
        Cause& last = res.causes.back();
        for (std::size_t k = 0; k < model::kMaxParams; ++k) {
          last.params[k] = current.params.get(chosen.component, k);
          last.stderr_si[k] = current.stderr_si.get(chosen.component, k);
        }
        if (chosen.component == Component::kBiasStep) {
          last.params[0] = std::copysign(last.params[0], res.change_point.size_rad_s);
          last.stderr_si[1] = 0.0;
        }
        if (chosen.component == Component::kSinusoid && sinusoid_peak.found) last.stderr_si[1] = sinusoid_peak.f_stderr_hz;
      }
      current.chi2 = chi2_of(current.params, dc);
      const ModelView check = view_of(current, meas, dc, opt.z_band);
      if (check.misfit.empty()) {
        res.notes.push_back("no misfit remains after " + std::string(model::info(chosen.component).name));
        break;
      }
    }
  }

  // 5. Extended model and its band.
  if (res.causes.empty()) {
    res.extended = res.baseline;
  } else {
    FitData de = dc;
    if (opt.extended_band && !dc_is_current) {
      BandOptions be = bo;
      be.seed = opt.seed + 1000003ULL;
      const Band band_e = monte_carlo_band(current.params, meas, be);
      std::vector<double> be_bias;
      de = make_data(meas, band_e, current.params, opt.sd_floor, be_bias);
    }
    res.extended = view_of(current, meas, de, opt.z_band);
    res.extended.fit.chi2 = chi2_of(current.params, de);
    judge_view(res.extended, de);
  }
  // Signed bias_step size in the extended params.
  if (res.extended.fit.params.has(Component::kBiasStep)) {
    double& s = res.extended.fit.params.value[idx(Component::kBiasStep)][0];
    s = std::copysign(s, res.change_point.size_rad_s);
  }

  // 6. Gain.
  Gain& g = res.gain;
  {
    const double aic_b = res.baseline.fit.chi2 + 2.0 * static_cast<double>(res.baseline.fit.free_params);
    const double aic_e = chi2_of(res.extended.fit.params, d1) + 2.0 * static_cast<double>(res.extended.fit.free_params);
    const double lnn = std::log(static_cast<double>(meas.points.size()));
    g.aic_delta = aic_e - aic_b;
    g.bic_delta = g.aic_delta + (lnn - 2.0) * static_cast<double>(res.extended.fit.free_params - res.baseline.fit.free_params);
  }
  if (opt.holdout && n >= 2U * min_samples) {
    Halves h;
    const std::size_t half = n / 2;
    for (int k = 0; k < 2; ++k) {
      const std::size_t b = k == 0 ? 0 : half;
      const std::size_t e = k == 0 ? half : n;
      std::vector<std::int64_t> c(in.counts.begin() + static_cast<std::ptrdiff_t>(b),
                                  in.counts.begin() + static_cast<std::ptrdiff_t>(e));
      std::vector<sf::SampleStatus> st;
      if (!in.status.empty())
        st.assign(in.status.begin() + static_cast<std::ptrdiff_t>(b), in.status.begin() + static_cast<std::ptrdiff_t>(e));
      h.sf[k] = record_sf(c, st, in.lsb_rad_s, in.tau0_s);
      h.counts[k] = std::move(c);
      h.status[k] = std::move(st);
      h.lsb_rad_s = in.lsb_rad_s;
      h.rate[k].assign(rate.begin() + static_cast<std::ptrdiff_t>(b), rate.begin() + static_cast<std::ptrdiff_t>(e));
      h.offset_s[k] = static_cast<double>(b) * in.tau0_s;
    }
    double b01 = NAN, b10 = NAN, e01 = NAN, e10 = NAN;
    {
      // The four hold-out fits are independent: two threads when allowed.
      auto first_pair = [&]() {
        b01 = holdout_error(opt.baseline, h, 0, 1, meas, d1, res.change_point.at_s);
        if (!res.causes.empty()) e01 = holdout_error(model_cs, h, 0, 1, meas, d1, res.change_point.at_s);
      };
      auto second_pair = [&]() {
        b10 = holdout_error(opt.baseline, h, 1, 0, meas, d1, res.change_point.at_s);
        if (!res.causes.empty()) e10 = holdout_error(model_cs, h, 1, 0, meas, d1, res.change_point.at_s);
      };
      if (opt.threads > 1U) {
        std::thread t(second_pair);
        first_pair();
        t.join();
      } else {
        first_pair();
        second_pair();
      }
    }
    // Geometric mean of the two folds: a one-off event (a step) in the predicted half is unpredictable by any
    // model and must not swamp the other fold.
    if (res.causes.empty()) {
      g.holdout_first_to_second_baseline = g.holdout_first_to_second_extended = b01;
      g.holdout_baseline = g.holdout_extended = std::sqrt(b01 * b10);
    } else {
      g.holdout_first_to_second_baseline = b01;
      g.holdout_first_to_second_extended = e01;
      g.holdout_baseline = std::sqrt(b01 * b10);
      g.holdout_extended = std::sqrt(e01 * e10);
    }
  }
  g.loop.spec = opt.loop;
  g.loop.measured_ms_rad2 = measured_loop_ms(rate, okv, opt.loop, in.tau0_s);
  g.loop.baseline = predict_loop(res.baseline.fit.params, opt.loop, in.tau0_s);
  g.loop.extended = predict_loop(res.extended.fit.params, opt.loop, in.tau0_s);
  return res;
}

}  // namespace driftwatch::explain
