#include "explain/explain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <atomic>

#include "explain/expected_sf.hpp"
#include "explain/parallel.hpp"
#include "explain/periodogram.hpp"
#include "explain/step_locator.hpp"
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

// The model's components with `c` added. filtered_arw is the white rate seen through the sensor's output
// filter, so it takes arw's place (both together are one white rate split in two, degenerate beyond T).
std::vector<Component> with_component(std::vector<Component> cs, Component c) {
  if (c == Component::kFilteredArw) cs.erase(std::remove(cs.begin(), cs.end(), Component::kArw), cs.end());
  cs.push_back(c);
  return cs;
}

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
    case Component::kResonance:
      s = "a narrow-band rate (a damped mode) at f0 = " + fmt("%.4g", p[2]) + " Hz with half-power width beta/pi = " +
          g3(p[1] / kPi) + " Hz (Q = pi f0 / beta = " + g3(kPi * p[2] / p[1]) + ") bumps every order near tau = 0.37/f0 = " +
          g3(0.371 / p[2]) + " s and adds a white-rate-like rise beyond 1/beta = " + g3(1.0 / p[1]) + " s (" + slopes + ")";
      for (const Candidate& cd : cands)
        if (cd.component == Component::kSinusoid && cd.ok)
          s += "; against the baseline it lowers BIC by " + g3(dbic(Component::kResonance)) + ", a sinusoid (a line) by " +
               g3(cd.delta_bic);
      break;
    case Component::kFilteredArw:
      s = "the white rate seen through a moving average of width T = " + g3(1.0 / p[1]) + " s (" +
          g3(1.0 / (p[1] * meas.tau0_s)) + " samples), the sensor's output filter, lowers D^N at the shortest taus (orders " +
          orders_seen(base.misfit, false) + " below the baseline) and leaves N^2 tau beyond T, so N = " + g3(p[0]) +
          " rad/s^0.5 is the white rate's own density (" + slopes + ")";
      break;
    case Component::kBiasStep:
      s = "a bias step adds tau^3/T to D^2 and D^3 like a rate random walk (" + slopes +
          "), but the rate shifts once, by " + g3(p[0]) + " rad/s at t = " + fmt("%.1f", p[1]) +
          " s, lifting the second increments of the windows around it only (lnL of the window means: single step " +
          fmt("%.1f", wt.lnl_step) + " vs random walk " + fmt("%.1f", wt.lnl_rrw) + ")";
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
// is subtracted from half a's counts and the rest of the model is fitted to the corrected half's structure
// functions: fitted together with the step on half a record, the random part trades against it
// (docs/explain.md, step 8). When it lies in half b, half a holds no step to fit (one
// fitted anyway sits at a spurious change point and absorbs part of the random drift) and neither model can
// predict it in half b: the step is left out.
double holdout_error(std::vector<Component> cs, const Halves& h, int a, int b, const RecordSf& full,
                     const FitData& full_data, double step_at_s, const model::Params& fixed, const FitBounds& bounds) {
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
  ModelFit f = fit_model(cs, da, fixed, nullptr, &bounds);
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

namespace {

// Seeds of the Monte Carlo bands. A band of `runs` replicas uses seeds base + r, r < runs (band.hpp), and
// --runs is at most 10000, so bases 10^6 apart never share a replica. Every band's base is derived from
// --seed, so a run is reproducible; two --seed values closer than --runs share most replicas (seed 1 and
// seed 2 share 49 of 50), so an independent repetition needs seeds at least --runs apart.
// The bands that decide gm_rate vs rrw: base seed + kOwnBandSeedOffset + kOwnBandIterationStep * iteration
// + component, so the two candidates and the two iterations each get their own replicas, independent of
// the baseline band's (seed + r for r < 7777).
constexpr std::uint64_t kOwnBandSeedOffset = 7777;
constexpr std::uint64_t kOwnBandIterationStep = 101;
// The band of the model after cause k (k = 1, 2, ...): base seed + k * kCauseBandSeedStep (a prime above
// any --runs); the extended model's band, when the last round did not make one, uses k = 1.
constexpr std::uint64_t kCauseBandSeedStep = 1000003;
// Window counts of the window-mean likelihoods (window_means.hpp): 32 for a single step against a random
// walk, 64 for a Gauss-Markov rate against a random walk.
constexpr std::size_t kStepWindows = 32;
constexpr std::size_t kGmWindows = 64;
// Records shorter than this are refused: too few structure-function points to tell a misfit from noise.
constexpr std::size_t kMinSamples = 512;
// The fraction of gm_rate's beta cap (kMaxRateTau0 / tau0, sf_fit.hpp) from which a gm_rate counts as "at
// its cap" (1/beta within 4 samples), competing with the output filter for the first octaves; those
// octaves end at kFirstOctavesTau0 tau0 (m = 1, 2, 3, 4 of the ladder).
constexpr double kGmAtCapFraction = 0.5;
constexpr double kFirstOctavesTau0 = 4.0;

// What every stage reads: the record, its structure functions, the options and the band settings.
struct Context {
  const ExplainInput& in;
  const ExplainOptions& opt;
  const RecordSf& meas;
  const std::vector<double>& rate;  // rad/s, missing samples hold the last valid rate
  RecordShape shape;
  std::size_t n = 0;                // samples
  BandOptions bands;                // runs, threads, LSB and --seed of the bands
  SpectralPeak sinusoid_peak;       // the named sinusoid's periodogram line (found = false: none yet)
  StepEstimate change_point;
  ResonanceStart resonance_start;   // from the rate's Welch band (usable = false: no resonance candidate)
  double resonance_f0_hz = 0.0;     // the named resonance's f0 and beta, held in the fits after it (0: none yet)
  double resonance_beta = 0.0;
  const RatePeriodogram* periodogram = nullptr;  // the rate's, shared by every round's sinusoid search

  void progress(const std::string& stage, double fraction) const {
    if (opt.progress) opt.progress(stage, fraction);
  }
  // Band of `params` with base seed `seed` and `runs` replicas, reporting progress as `stage`.
  Band band(const model::Params& params, std::uint64_t seed, unsigned runs, unsigned threads,
            const std::string& stage) const {
    BandOptions b = bands;
    b.seed = seed;
    b.runs = runs;
    b.threads = threads;
    if (opt.progress) b.on_run = [this, stage](unsigned done, unsigned total) { progress(stage, double(done) / total); };
    return monte_carlo_band(params, meas, b);
  }
  // Parameters held in the fits: bias_step's time (the change point), a named sinusoid's f (periodogram).
  model::Params held_for(const std::vector<Component>& cs) const {
    model::Params h;
    if (has(cs, Component::kBiasStep)) h.set(Component::kBiasStep, 0.0, change_point.at_s);
    if (has(cs, Component::kSinusoid) && sinusoid_peak.found) h.set(Component::kSinusoid, 0.0, sinusoid_peak.f_hz);
    if (has(cs, Component::kResonance) && resonance_f0_hz > 0.0) h.set(Component::kResonance, 0.0, resonance_beta, resonance_f0_hz);
    return h;
  }
  // Bounds of the fits: a resonance's sigma and beta around its Welch band (resonance_start).
  FitBounds bounds_for(const std::vector<Component>& cs) const {
    FitBounds b;
    if (has(cs, Component::kResonance) && resonance_start.usable) {
      b.lower.set(Component::kResonance, resonance_start.sigma_lo, resonance_start.beta_lo);
      b.upper.set(Component::kResonance, resonance_start.sigma_hi, resonance_start.beta_hi);
    }
    return b;
  }
  // The fit of `cs` with its held parameters and bounds.
  ModelFit fit(const std::vector<Component>& cs, const FitData& d, const model::Params* start) const {
    const FitBounds b = bounds_for(cs);
    return fit_model(cs, d, held_for(cs), start, &b);
  }
};

// Input checks (explain.hpp, "Errors"); returns nothing, throws one clear message.
void check_input(const ExplainInput& in) {
  if (!(in.tau0_s > 0.0) || !(in.lsb_rad_s > 0.0)) throw std::runtime_error("explain: tau0 and LSB must be positive");
  std::size_t valid = 0;
  std::int64_t first = 0;
  bool constant = true;
  for (std::size_t i = 0; i < in.counts.size(); ++i) {
    if (!in.status.empty() && in.status[i] != sf::SampleStatus::kValid) continue;
    if (valid++ == 0U) first = in.counts[i];
    else if (in.counts[i] != first) constant = false;
  }
  if (valid == 0U) throw std::runtime_error(in.name + ": no valid samples (the column is empty or all missing)");
  if (constant)
    throw std::runtime_error(in.name + ": constant data (every valid sample is " +
                             fmt("%.9g", static_cast<double>(first) * in.lsb_rad_s) +
                             " rad/s): the structure functions are a pure bias, there is no noise to explain");
  if (valid < kMinSamples)
    throw std::runtime_error(in.name + ": " + std::to_string(valid) + " valid samples is too short to test a misfit (explain needs >= " +
                             std::to_string(kMinSamples) + ")");
}

// The rate in rad/s with missing samples holding the last valid rate; `valid` marks the measured ones.
std::vector<double> rate_of(const ExplainInput& in, std::vector<bool>& valid) {
  const std::size_t n = in.counts.size();
  std::vector<double> rate(n);
  valid.assign(n, true);
  double last = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool v = in.status.empty() || in.status[i] == sf::SampleStatus::kValid;
    valid[i] = v;
    rate[i] = v ? static_cast<double>(in.counts[i]) * in.lsb_rad_s : last;
    last = rate[i];
  }
  return rate;
}

// Stage 2, the baseline: a rough fit (approximate sd), its Monte Carlo band, a refit with the band's sd and
// bias; the better of the two on the band's weights. Fills res.baseline and the measurement's interval.
struct BaselineStage {
  ModelFit fit;
  FitData data;  // the baseline band's weights
};
BaselineStage fit_baseline(const Context& cx, ExplainResult& res) {
  const ExplainOptions& opt = cx.opt;
  FitData d0;
  d0.points = &cx.meas.points;
  d0.shape = cx.shape;
  d0.sd_ln = rough_sd(cx.meas, opt.sd_floor);
  const model::Params fixed;
  cx.progress("baseline fit", 0.0);
  ModelFit f0 = fit_model(opt.baseline, d0, fixed);
  if (!f0.ok) throw std::runtime_error(cx.in.name + ": the baseline fit failed (no finite model matches the data)");
  const Band band0 = cx.band(f0.params, opt.seed, opt.mc_runs, opt.threads, "baseline band");
  std::vector<double> bias;
  BaselineStage out;
  out.data = make_data(cx.meas, band0, f0.params, opt.sd_floor, bias);
  cx.progress("baseline refit", 0.0);
  ModelFit f1 = fit_model(opt.baseline, out.data, fixed, &f0.params);
  // chi2 of f0 was on the rough weights: compare both on the band's.
  f0.chi2 = chi2_of(f0.params, out.data);
  if (!f1.ok || f1.chi2 > f0.chi2) f1 = f0;
  out.fit = f1;
  res.baseline = view_of(f1, cx.meas, out.data, opt.z_band);
  res.notes.push_back("baseline " + component_list(opt.baseline) + ": chi2/dof " + g3(res.baseline.chi2_dof) + ", " +
                      std::to_string(res.baseline.misfit.size()) + " misfit run(s)");
  for (std::size_t i = 0; i < cx.meas.points.size(); ++i) {
    const double c = std::log(cx.meas.points[i].sf);
    const double s = std::isfinite(band0.sd_ln[i]) ? band0.sd_ln[i] : out.data.sd_ln[i];
    res.meas_ci_lo_ln.push_back(c - s);
    res.meas_ci_hi_ln.push_back(c + s);
  }
  return out;
}

// A model with a resonance from its Welch band (resonance_start): beta held at the band's width (beta_band),
// f0 held at its centroid, then fitted within +-FWHM of it, kept when that lowers chi2 (the same parameter
// count); sigma fitted within the band's bounds. f0_fitted: the second fit was kept.
ModelFit fit_resonance(const Context& cx, const std::vector<Component>& cs, const FitData& dc, const model::Params& start,
                       bool& f0_fitted) {
  const FitBounds bounds = cx.bounds_for(cs);
  model::Params fx = cx.held_for(cs);
  fx.set(Component::kResonance, 0.0, cx.resonance_start.beta_band, cx.resonance_start.f0_hz);
  ModelFit fr = fit_model(cs, dc, fx, &start, &bounds);
  f0_fitted = false;
  if (!fr.ok) return fr;
  model::Params free = fx;
  free.value[idx(Component::kResonance)][2] = 0.0;
  FitBounds fb = bounds;
  fb.lower.value[idx(Component::kResonance)][2] = cx.resonance_start.f0_lo_hz;
  fb.upper.value[idx(Component::kResonance)][2] = cx.resonance_start.f0_hi_hz;
  const ModelFit ff = fit_model(cs, dc, free, &fr.params, &fb);
  if (ff.ok && ff.chi2 < fr.chi2) {
    fr = ff;
    f0_fitted = true;
  }
  return fr;
}

// One candidate added to the current model and fitted. A sinusoid's f is also tried from the rate's
// periodogram with f held (sinusoid_from_periodogram).
Candidate fit_candidate(const Context& cx, Component c, const std::vector<Component>& model_cs,
                        const ModelFit& current, const FitData& dc) {
  const std::vector<Component> cs = with_component(model_cs, c);
  model::Params fx = cx.held_for(cs);
  Candidate cd;
  cd.component = c;
  const FitBounds bounds = cx.bounds_for(cs);
  if (c == Component::kResonance && !cx.resonance_start.usable) return cd;  // no band wider than a line
  ModelFit fr = c == Component::kResonance ? fit_resonance(cx, cs, dc, current.params, cd.f0_fitted)
                                           : fit_model(cs, dc, fx, &current.params, &bounds);
  // The sinusoid's f: the strongest periodogram line within a factor 3 of the structure functions' f, else
  // the strongest of the whole band (the structure functions place a sinusoid only to about a half-octave).
  // The line's f is held when it is the structure functions' line (within 10 %: their f resolution) or when
  // holding it fits the structure functions better (their f sat at a wrong grid start); otherwise the
  // structure functions' sinusoid stands for something other than the strongest line and keeps its own f
  // (docs/explain.md, step 6).
  if (c == Component::kSinusoid && fr.ok) {
    const double f_sf = fr.params.get(Component::kSinusoid, 1);
    SpectralPeak pk = cx.periodogram->peak(f_sf / 3.0, f_sf * 3.0);
    if (!pk.found || pk.peak_to_background < kMinPeakToBackground)
      pk = cx.periodogram->peak(2.0 / cx.shape.duration_s, 0.5 / cx.in.tau0_s);
    if (pk.found && pk.peak_to_background >= kMinPeakToBackground) {
      fx.set(Component::kSinusoid, 0.0, pk.f_hz);
      const ModelFit fp = fit_model(cs, dc, fx, &current.params, &bounds);
      cd.f_sf_hz = f_sf;
      if (fp.ok && (std::fabs(pk.f_hz / f_sf - 1.0) <= 0.1 || fp.chi2 < fr.chi2)) {
        fr = fp;
        cd.peak = pk;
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
  return cd;
}

// Stage 4a, a candidate round: every component not yet in the model, added on its own and fitted, on
// opt.threads (the same results in the same order whatever the thread count).
std::vector<Candidate> candidate_round(const Context& cx, unsigned round, const std::vector<Component>& model_cs,
                                       const ModelFit& current, const FitData& dc) {
  std::vector<Component> todo;
  for (Component c : cx.opt.candidates)
    if (!has(model_cs, c)) todo.push_back(c);
  std::vector<Candidate> cands(todo.size());
  const std::string stage = "candidates, round " + std::to_string(round + 1U);
  std::atomic<unsigned> finished{0};
  cx.progress(stage, 0.0);
  parallel_for(todo.size(), cx.opt.threads, [&](std::size_t q) {
    cands[q] = fit_candidate(cx, todo[q], model_cs, current, dc);
    cx.progress(stage, double(++finished) / double(todo.size()));
  });
  return cands;
}

// A candidate that passed the BIC threshold this round, or nullptr.
const Candidate* passing(const std::vector<Candidate>& cands, Component k, double min_delta_bic) {
  for (const Candidate& cd : cands)
    if (cd.component == k && cd.ok && cd.delta_bic >= min_delta_bic) return &cd;
  return nullptr;
}

// The local step test in words (notes and evidence).
std::string local_step_note(const LocalStep& ls) {
  if (!ls.valid) return "the record is too short to locate a step";
  return "largest local step " + g3(ls.size_rad_s) + " rad/s at t = " + fmt("%.1f", ls.at_s) + " s over windows of " +
         g3(ls.window_s) + " s, " + fmt("%.1f", ls.z) + " robust sd of the record's own (localised from " +
         fmt("%.0f", kLocalisedZ) + ": " + (ls.localised ? "yes" : "no") + ")";
}

// The evidence a pairwise decision leaves for the cause's sentence and the notes.
struct DecisionEvidence {
  StepVsRrw step_rrw;          // window means: single step vs random walk (valid = false: not tested)
  GmVsRrw gm_rrw;              // window means: Gauss-Markov rate vs random walk
  double own_chi2_gm = NAN;    // chi2 of gm_rate and rrw each refitted with its own band (NaN: not run)
  double own_chi2_rrw = NAN;
};

// Decision rule 1, bias_step against the record's wander (bias_step the best): a step and a rate random
// walk (or flicker, or a slow Gauss-Markov rate) all add tau^3/T-like rises to D^2 and D^3, which the
// structure functions alone cannot separate; only a step lifts the second increments of a few windows
// (step_locator.hpp). A best bias step that is not localised is out, and the best other candidate is taken
// (which the caller names only if it passes the BIC threshold). The window means' likelihoods (single step
// vs random walk) are evidence.
Candidate decide_step_vs_rrw(const Context& cx, const std::vector<Candidate>& cands, const Candidate& chosen,
                             double step_noise, DecisionEvidence& ev, ExplainResult& res) {
  if (chosen.component != Component::kBiasStep) return chosen;
  Candidate out = chosen;
  ev.step_rrw = step_vs_rrw(cx.rate, cx.in.tau0_s, step_noise, cx.change_point.at_s);
  const LocalStep& ls = res.local_step;
  if (!ls.localised) {
    const Candidate* next = nullptr;
    for (const Candidate& cd : cands)
      if (cd.ok && cd.component != Component::kBiasStep && (next == nullptr || cd.delta_bic > next->delta_bic)) next = &cd;
    if (next == nullptr) {
      out.ok = false;
    } else {
      out = *next;
    }
  }
  res.notes.push_back("bias_step vs the record's wander: " + local_step_note(ls) + "; window-mean lnL step " +
                      fmt("%.1f", ev.step_rrw.lnl_step) + ", rrw " + fmt("%.1f", ev.step_rrw.lnl_rrw) + " -> " +
                      (out.ok ? model::info(out.component).name : "none"));
  return out;
}

// Decision rule 2, gm_rate vs rrw (either the best, both passing): both add tau^3 in D^2 and D^3 up to
// 1/beta. The first-round chi2 uses the baseline's band, whose sd is far too small at the long taus where
// either dominates, so a random walk's realised long-tau dip can read as a Gauss-Markov bend. Each is
// refitted with its own Monte Carlo band (twice: a band built from a first-round fit far off is itself off),
// and gm_rate is named only when that chi2 is opt.gm_over_rrw_chi2 below rrw's and the record holds
// opt.gm_min_correlation_times of its 1/beta (beta T). The window means' likelihoods (exact covariances,
// window_means.hpp) are evidence but do not decide: they separate the two less well (docs/validation.md).
Candidate decide_gm_vs_rrw(const Context& cx, const std::vector<Candidate>& cands, const Candidate& chosen,
                           const std::vector<Component>& model_cs, DecisionEvidence& ev, ExplainResult& res) {
  const ExplainOptions& opt = cx.opt;
  if (chosen.component != Component::kGmRate && chosen.component != Component::kRrw) return chosen;
  const Candidate* gm = passing(cands, Component::kGmRate, opt.min_delta_bic);
  const Candidate* rw = passing(cands, Component::kRrw, opt.min_delta_bic);
  if (gm == nullptr || rw == nullptr) return chosen;
  model::Params rest_gm = random_part_of(gm->params), rest_rw = random_part_of(rw->params);
  rest_gm.present[idx(Component::kGmRate)] = false;
  rest_rw.present[idx(Component::kRrw)] = false;
  ev.gm_rrw = gm_vs_rrw(cx.rate, cx.in.tau0_s, window_noise(rest_gm, cx.in.tau0_s, cx.n, kGmWindows),
                        window_noise(rest_rw, cx.in.tau0_s, cx.n, kGmWindows));
  struct OwnFit {
    double chi2 = 0.0;
    model::Params params;
  };
  // The two fits are independent (a band's replicas have fixed seeds whatever the thread count): side by
  // side, each on half the threads, so their serial fits overlap too.
  const Candidate* both[2] = {gm, rw};
  OwnFit own[2];
  const unsigned half = opt.threads / 2U;
  const unsigned threads_of[2] = {opt.threads > 1U ? opt.threads - half : 1U, opt.threads > 1U ? half : 1U};
  std::atomic<unsigned> bands_done{0};
  parallel_for(2, opt.threads > 1U ? 2U : 1U, [&](std::size_t w) {
    const Candidate& cd = *both[w];
    const std::vector<Component> cs = with_component(model_cs, cd.component);
    OwnFit& out = own[w];
    out.params = cd.params;
    for (unsigned it = 0; it < 2U; ++it) {
      const std::uint64_t seed = opt.seed + kOwnBandSeedOffset + kOwnBandIterationStep * it +
                                 static_cast<std::uint64_t>(cd.component);
      const Band bd = cx.band(out.params, seed, std::min(opt.mc_runs, kDecisionBandRuns), threads_of[w],
                              "gm_rate vs rrw, own bands");
      std::vector<double> bb;
      const FitData dd = make_data(cx.meas, bd, out.params, opt.sd_floor, bb);
      const ModelFit f = cx.fit(cs, dd, &out.params);
      out.chi2 = chi2_of(out.params, dd);
      if (f.ok && f.chi2 < out.chi2) {
        out.chi2 = f.chi2;
        out.params = f.params;
      }
      cx.progress("gm_rate vs rrw, own bands", double(++bands_done) / 4.0);
    }
  });
  const double c2_gm = own[0].chi2, c2_rw = own[1].chi2;
  const double beta = own[0].params.get(Component::kGmRate, 1);
  const bool resolved = beta * cx.shape.duration_s >= opt.gm_min_correlation_times;
  const Candidate& out = resolved && c2_rw - c2_gm >= opt.gm_over_rrw_chi2 ? *gm : *rw;
  const GmVsRrw& gr = ev.gm_rrw;
  res.notes.push_back("gm_rate vs rrw: chi2 with each one's own band gm_rate " + g3(c2_gm) + ", rrw " + g3(c2_rw) +
                      " (gm_rate needs " + g3(opt.gm_over_rrw_chi2) + " less); window-mean lnL gm_rate " +
                      fmt("%.1f", gr.lnl_gm) + " (1/beta " + g3(gr.beta > 0.0 ? 1.0 / gr.beta : 0.0) + " s), rrw " +
                      fmt("%.1f", gr.lnl_rrw) + "; gm_rate's beta T " + g3(beta * cx.shape.duration_s) + " (needs " +
                      g3(opt.gm_min_correlation_times) + "); own-band fits: gm_rate sigma " +
                      g3(own[0].params.get(Component::kGmRate, 0)) + " rad/s, beta " +
                      g3(own[0].params.get(Component::kGmRate, 1)) + " 1/s; rrw K " +
                      g3(own[1].params.get(Component::kRrw, 0)) + " rad/s^1.5 -> " + model::info(out.component).name);
  ev.own_chi2_gm = c2_gm;
  ev.own_chi2_rrw = c2_rw;
  return out;
}

// Decision rule 3, the record's wander vs bias_step (rrw, bias_instability or gm_rate chosen, or kept over
// gm_rate, while a bias step also passes): a single level shift is named in their place when it is
// localised in time (step_locator.hpp), which none of the three produces.
Candidate decide_rrw_vs_step(const Context& cx, const std::vector<Candidate>& cands, const Candidate& chosen,
                             double step_noise, DecisionEvidence& ev, ExplainResult& res) {
  if (chosen.component != Component::kRrw && chosen.component != Component::kBiasInstability &&
      chosen.component != Component::kGmRate)
    return chosen;
  const Candidate* sc = passing(cands, Component::kBiasStep, cx.opt.min_delta_bic);
  if (sc == nullptr) return chosen;
  if (!ev.step_rrw.valid) ev.step_rrw = step_vs_rrw(cx.rate, cx.in.tau0_s, step_noise, cx.change_point.at_s);
  const Candidate out = res.local_step.localised ? *sc : chosen;
  res.notes.push_back(std::string(model::info(chosen.component).name) + " vs bias_step: " + local_step_note(res.local_step) +
                      "; window-mean lnL step " + fmt("%.1f", ev.step_rrw.lnl_step) + ", rrw " +
                      fmt("%.1f", ev.step_rrw.lnl_rrw) + " -> " + model::info(out.component).name);
  return out;
}

// Decision rule 4, filtered_arw vs gm_rate at its beta cap (either chosen, both passing): a rate correlated
// over about two samples and the output filter both lower the first octaves, but gm_rate does it by
// trading arw against its own white-like long-tau part (docs/explain.md, step 6). The
// one whose fit leaves the smaller chi2 over the first octaves (tau <= kFirstOctavesTau0 tau0, every
// order, on the current model's band) is named; the two chi2, their difference and both dBIC are the
// evidence (res.filter_vs_gm). A gm_rate below its cap is a correlation of its own and does not compete.
Candidate decide_filter_vs_gm(const Context& cx, const std::vector<Candidate>& cands, const Candidate& chosen,
                              const FitData& dc, ExplainResult& res) {
  if (chosen.component != Component::kGmRate && chosen.component != Component::kFilteredArw) return chosen;
  const Candidate* gm = passing(cands, Component::kGmRate, cx.opt.min_delta_bic);
  const Candidate* fa = passing(cands, Component::kFilteredArw, cx.opt.min_delta_bic);
  if (gm == nullptr || fa == nullptr) return chosen;
  const double beta = gm->params.get(Component::kGmRate, 1);
  if (beta * cx.in.tau0_s < kGmAtCapFraction * kMaxRateTau0) return chosen;
  FilterVsGm fg;
  fg.tested = true;
  fg.first_octaves_tau_s = kFirstOctavesTau0 * cx.in.tau0_s;
  const std::vector<double> r_fa = residuals(fa->params, dc), r_gm = residuals(gm->params, dc);
  for (std::size_t i = 0; i < cx.meas.points.size(); ++i) {
    if (cx.meas.points[i].tau_s > fg.first_octaves_tau_s * (1.0 + 1e-9)) continue;
    fg.chi2_first_filter += r_fa[i] * r_fa[i];
    fg.chi2_first_gm += r_gm[i] * r_gm[i];
    ++fg.points;
  }
  fg.delta_bic_filter = fa->delta_bic;
  fg.delta_bic_gm = gm->delta_bic;
  fg.gm_beta = beta;
  fg.filter_window_s = 1.0 / fa->params.get(Component::kFilteredArw, 1);
  const Candidate& out = fg.chi2_first_filter <= fg.chi2_first_gm ? *fa : *gm;
  fg.winner = out.component;
  res.notes.push_back("filtered_arw vs gm_rate at its cap (beta " + g3(beta) + " 1/s): chi2 over the first octaves (tau <= " +
                      g3(fg.first_octaves_tau_s) + " s, " + std::to_string(fg.points) + " points) filtered_arw " +
                      g3(fg.chi2_first_filter) + ", gm_rate " + g3(fg.chi2_first_gm) + "; dBIC filtered_arw " +
                      g3(fg.delta_bic_filter) + ", gm_rate " + g3(fg.delta_bic_gm) + " -> " + model::info(out.component).name);
  if (!res.filter_vs_gm.tested) res.filter_vs_gm = fg;
  return out;
}

// The rule of ResonanceVsTone (explain.hpp): the band's half-power width beta / pi spans at least
// kResonanceMinWidthBins Welch bins and the sinusoid does not lower BIC by min_delta_bic more (a sinusoid that
// does not pass: dbic_tone = -inf).
bool resonance_over_tone(double width_hz, double resolution_hz, double dbic_res, double dbic_tone, double min_delta_bic) {
  return width_hz >= kResonanceMinWidthBins * resolution_hz && dbic_tone - dbic_res < min_delta_bic;
}

// Decision rule 5, resonance vs sinusoid (ResonanceVsTone, explain.hpp; either chosen while the resonance
// passes): the resonance when resonance_over_tone; otherwise the sinusoid when it passes, else the best
// candidate other than the resonance (named only if it passes the BIC threshold).
Candidate decide_resonance_vs_tone(const Context& cx, const std::vector<Candidate>& cands, const Candidate& chosen,
                                   ExplainResult& res) {
  if (chosen.component != Component::kResonance && chosen.component != Component::kSinusoid) return chosen;
  const Candidate* rs = passing(cands, Component::kResonance, cx.opt.min_delta_bic);
  if (rs == nullptr) return chosen;
  const Candidate* tn = passing(cands, Component::kSinusoid, cx.opt.min_delta_bic);
  ResonanceVsTone rt;
  rt.tested = true;
  const double f0 = rs->params.get(Component::kResonance, 2);
  rt.width_hz = cx.resonance_start.width_hz;  // = the held beta / pi
  rt.resolution_hz = res.resonance_band.resolution_hz;
  rt.q = rt.width_hz > 0.0 ? f0 / rt.width_hz : 0.0;
  rt.delta_bic_resonance = rs->delta_bic;
  rt.delta_bic_sinusoid = tn != nullptr ? tn->delta_bic : 0.0;
  Candidate out = chosen;
  if (resonance_over_tone(rt.width_hz, rt.resolution_hz, rs->delta_bic, tn != nullptr ? tn->delta_bic : -HUGE_VAL,
                          cx.opt.min_delta_bic)) {
    out = *rs;
  } else if (tn != nullptr) {
    out = *tn;
  } else {
    const Candidate* next = nullptr;
    for (const Candidate& cd : cands)
      if (cd.ok && cd.component != Component::kResonance && (next == nullptr || cd.delta_bic > next->delta_bic)) next = &cd;
    if (next == nullptr) out.ok = false;
    else out = *next;
  }
  rt.winner = out.component;
  res.notes.push_back("resonance vs sinusoid: resonance dBIC " + g3(rt.delta_bic_resonance) + ", sinusoid " +
                      (tn != nullptr ? "dBIC " + g3(rt.delta_bic_sinusoid) : std::string("not passing")) +
                      "; the resonance's half-power width beta/pi " + g3(rt.width_hz) + " Hz (Q " + g3(rt.q) + ") is " +
                      g3(rt.resolution_hz > 0.0 ? rt.width_hz / rt.resolution_hz : 0.0) + " Welch bins of " +
                      g3(rt.resolution_hz) + " Hz (needs " + g3(kResonanceMinWidthBins) + "; the sinusoid needs dBIC " +
                      g3(cx.opt.min_delta_bic) + " more to win) -> " +
                      (out.ok ? model::info(out.component).name : "none"));
  if (!res.resonance_vs_tone.tested) res.resonance_vs_tone = rt;
  return out;
}

// The model's white rate: filtered_arw when present (it takes arw's place), else arw.
Component white_rate_of(const std::vector<Component>& cs) {
  return has(cs, Component::kFilteredArw) ? Component::kFilteredArw : Component::kArw;
}

// Stage 4c, after each cause: does the extended model still need the baseline's gm_angle (GmAngleReview,
// explain.hpp)? Its rate PSD is white above alpha, so beside the white rate it splits one white rate in two
// and beside a gm_rate at the same rate the three trade. It is refitted away on the current band (dc) and
// dropped when that costs less than min_delta_bic in BIC, the bar a cause clears to enter; the model and its
// fit are then the ones without it.
void review_gm_angle(const Context& cx, unsigned round, std::vector<Component>& model_cs, ModelFit& current,
                     const FitData& dc, ExplainResult& res) {
  if (!has(model_cs, Component::kGmAngle)) return;
  std::vector<Component> without = model_cs;
  without.erase(std::find(without.begin(), without.end(), Component::kGmAngle));
  const ModelFit f = cx.fit(without, dc, &current.params);
  GmAngleReview rv;
  rv.after_cause = round + 1U;
  ModelFit with = current;
  with.chi2 = chi2_of(current.params, dc);
  rv.chi2_with = with.chi2;
  rv.alpha_per_s = current.params.get(Component::kGmAngle, 1);
  for (const SfPoint& p : cx.meas.points) rv.tau_max_s = std::max(rv.tau_max_s, p.tau_s);
  const double sigma = current.params.get(Component::kGmAngle, 0);
  const double gm_white = 2.0 * sigma * sigma * rv.alpha_per_s;
  const Component w = white_rate_of(model_cs);
  rv.white_n_with = current.params.get(w, 0);
  const double total = rv.white_n_with * rv.white_n_with + gm_white;
  rv.white_share = total > 0.0 ? gm_white / total : 0.0;
  ModelFit fw = f;
  if (f.ok) {
    fw.chi2 = chi2_of(f.params, dc);
    rv.chi2_without = fw.chi2;
    rv.delta_bic = fw.bic() - with.bic();
    rv.white_n_without = f.params.get(w, 0);
    rv.dropped = rv.delta_bic < cx.opt.min_delta_bic;
  }
  const std::string wn = model::info(w).name;
  rv.evidence =
      std::string("gm_angle ") + (rv.dropped ? "dropped" : "kept") + " after cause " + std::to_string(rv.after_cause) +
      (f.ok ? ": removing it costs dBIC " + g3(rv.delta_bic) + (rv.dropped ? " < " : " >= ") + g3(cx.opt.min_delta_bic) +
                  " (chi2 " + g3(rv.chi2_with) + " -> " + g3(rv.chi2_without) + ")"
            : ": the fit without it failed") +
      "; 1/alpha " + g3(1.0 / rv.alpha_per_s) + " s " +
      (1.0 / rv.alpha_per_s > rv.tau_max_s ? "beyond the longest tau " + g3(rv.tau_max_s) + " s (white rate over every tau)"
                                           : "within the longest tau " + g3(rv.tau_max_s) + " s") +
      ", its white part above alpha " +
      fmt("%.0f", 100.0 * rv.white_share) + " % of the white rate; " + wn + " N " + g3(rv.white_n_with) +
      (f.ok ? " -> " + g3(rv.white_n_without) : std::string()) + " rad/s^0.5 without it";
  res.notes.push_back(rv.evidence);
  if (rv.dropped) {
    model_cs = without;
    current = fw;
  }
  res.gm_angle_review.push_back(rv);
}

// The sentence the filter decision adds to the named cause's evidence.
std::string filter_vs_gm_evidence(const FilterVsGm& fg) {
  const bool filter = fg.winner == Component::kFilteredArw;
  const double mine = filter ? fg.chi2_first_filter : fg.chi2_first_gm;
  const double other = filter ? fg.chi2_first_gm : fg.chi2_first_filter;
  return std::string("; over the first octaves (tau <= ") + g3(fg.first_octaves_tau_s) + " s, " + std::to_string(fg.points) +
         " points) it leaves chi2 " + g3(mine) + " against " + g3(other) + " for " +
         (filter ? "gm_rate at its beta cap" : "filtered_arw") + " (delta chi2 " + g3(other - mine) + "; dBIC " +
         g3(filter ? fg.delta_bic_filter : fg.delta_bic_gm) + " vs " + g3(filter ? fg.delta_bic_gm : fg.delta_bic_filter) + ")";
}

// The named cause's parameters and standard errors from the current fit: bias_step signed by the change
// point (D^N sees only its square) with its time held, a held sinusoid f with the periodogram's Cramer-Rao sd.
void cause_params_from(Cause& cause, const ModelFit& fit, const Context& cx) {
  for (std::size_t k = 0; k < model::kMaxParams; ++k) {
    cause.params[k] = fit.params.get(cause.component, k);
    cause.stderr_si[k] = fit.stderr_si.get(cause.component, k);
  }
  if (cause.component == Component::kBiasStep) {
    cause.params[0] = std::copysign(cause.params[0], cx.change_point.size_rad_s);
    cause.stderr_si[1] = 0.0;
  }
  if (cause.component == Component::kSinusoid && cx.sinusoid_peak.found) cause.stderr_si[1] = cx.sinusoid_peak.f_stderr_hz;
}

// Stage 4d, after each cause: a named sinusoid against a resonance in its place (the ResonanceVsTone rule on
// the extended model). The first round weighs the two against the baseline, whose other misfits (the output
// filter, the long-tau wander) dominate chi2 there; once those are in the model, the resonance takes the
// sinusoid's place by resonance_over_tone (its band's width spans kResonanceMinWidthBins Welch bins and the
// sinusoid's BIC is not min_delta_bic lower). The cause keeps its round and its evidence says why it changed.
void review_tone(Context& cx, std::vector<Component>& model_cs, ModelFit& current, const FitData& dc,
                 const RecordSf& meas, const ModelView& base, const std::vector<Candidate>& cands, ExplainResult& res) {
  if (!has(model_cs, Component::kSinusoid) || has(model_cs, Component::kResonance) || !cx.resonance_start.usable ||
      !has(cx.opt.candidates, Component::kResonance))
    return;
  std::vector<Component> alt = model_cs;
  std::replace(alt.begin(), alt.end(), Component::kSinusoid, Component::kResonance);
  bool f0_fitted = false;
  const ModelFit fr = fit_resonance(cx, alt, dc, current.params, f0_fitted);
  if (!fr.ok) return;
  ModelFit with = current;
  with.chi2 = chi2_of(current.params, dc);
  const double beta = fr.params.get(Component::kResonance, 1), f0 = fr.params.get(Component::kResonance, 2);
  const double width = cx.resonance_start.width_hz, bins = res.resonance_band.resolution_hz;
  const double gain = with.bic() - fr.bic();
  const bool swap = resonance_over_tone(width, bins, gain, 0.0, cx.opt.min_delta_bic);
  res.notes.push_back("sinusoid vs resonance in its place, on the model with " + std::to_string(res.causes.size()) +
                      " cause(s): BIC lower by " + g3(gain) + " with the resonance (f0 " + fmt("%.5g", f0) +
                      " Hz, beta/pi " + g3(width) + " Hz = " + g3(bins > 0.0 ? width / bins : 0.0) + " Welch bins, Q " +
                      g3(kPi * f0 / beta) + ") -> " + (swap ? "resonance" : "sinusoid"));
  if (!swap) return;
  model_cs = alt;
  current = fr;
  cx.sinusoid_peak = SpectralPeak{};
  cx.resonance_f0_hz = f0;
  cx.resonance_beta = beta;
  for (Cause& c : res.causes) {
    if (c.component != Component::kSinusoid) continue;
    c.component = Component::kResonance;
    c.delta_bic += gain;
    cause_params_from(c, current, cx);
    c.evidence = evidence_for(Component::kResonance, c.params, meas, base, cands, cx.opt.z_band, StepVsRrw{}, GmVsRrw{}) +
                 "; it takes the place of the sinusoid named first: with " + std::to_string(res.causes.size()) +
                 " cause(s) in the model its BIC is " + g3(gain) + " lower (the sinusoid's by less than " +
                 g3(cx.opt.min_delta_bic) + ") and its half-power width spans " +
                 g3(bins > 0.0 ? width / bins : 0.0) + " Welch bins (a line: under " + g3(kResonanceMinWidthBins) + ")";
  }
}

// Stage 6, hold-out: two-fold, the geometric mean of the folds' errors (a one-off event in the predicted
// half is unpredictable by any model and must not swamp the other fold), and the first-to-second fold.
void holdout_gain(const Context& cx, const std::vector<Component>& model_cs, const FitData& d1, ExplainResult& res) {
  Halves h;
  const std::size_t half = cx.n / 2;
  const ExplainInput& in = cx.in;
  for (int k = 0; k < 2; ++k) {
    const std::size_t b = k == 0 ? 0 : half;
    const std::size_t e = k == 0 ? half : cx.n;
    std::vector<std::int64_t> c(in.counts.begin() + static_cast<std::ptrdiff_t>(b),
                                in.counts.begin() + static_cast<std::ptrdiff_t>(e));
    std::vector<sf::SampleStatus> st;
    if (!in.status.empty())
      st.assign(in.status.begin() + static_cast<std::ptrdiff_t>(b), in.status.begin() + static_cast<std::ptrdiff_t>(e));
    h.sf[k] = record_sf(c, st, in.lsb_rad_s, in.tau0_s);
    h.counts[k] = std::move(c);
    h.status[k] = std::move(st);
    h.lsb_rad_s = in.lsb_rad_s;
    h.rate[k].assign(cx.rate.begin() + static_cast<std::ptrdiff_t>(b), cx.rate.begin() + static_cast<std::ptrdiff_t>(e));
    h.offset_s[k] = static_cast<double>(b) * in.tau0_s;
  }
  const bool extended = !res.causes.empty();
  // err[fold][model]: fold 0 trains on the first half, fold 1 on the second; model 0 baseline, 1 extended.
  double err[2][2] = {{NAN, NAN}, {NAN, NAN}};
  std::atomic<unsigned> finished{0};
  cx.progress("hold-out fits", 0.0);
  // Held in the halves' fits: a named resonance's f0 (its band's bounds too); every other parameter is fitted.
  model::Params held;
  if (has(model_cs, Component::kResonance) && cx.resonance_f0_hz > 0.0)
    held.set(Component::kResonance, 0.0, cx.resonance_beta, cx.resonance_f0_hz);
  const model::Params none;
  const FitBounds base_bounds = cx.bounds_for(cx.opt.baseline), ext_bounds = cx.bounds_for(model_cs);
  parallel_for(2, cx.opt.threads, [&](std::size_t fold) {
    const int a = static_cast<int>(fold), b = 1 - a;
    err[fold][0] = holdout_error(cx.opt.baseline, h, a, b, cx.meas, d1, cx.change_point.at_s, none, base_bounds);
    if (extended) err[fold][1] = holdout_error(model_cs, h, a, b, cx.meas, d1, cx.change_point.at_s, held, ext_bounds);
    cx.progress("hold-out fits", double(++finished) / 2.0);
  });
  Gain& g = res.gain;
  const int e = extended ? 1 : 0;
  g.holdout_first_to_second_baseline = err[0][0];
  g.holdout_first_to_second_extended = err[0][e];
  g.holdout_baseline = std::sqrt(err[0][0] * err[1][0]);
  g.holdout_extended = std::sqrt(err[0][e] * err[1][e]);
}

}  // namespace

ExplainResult explain(const ExplainInput& in, const ExplainOptions& opt) {
  ExplainResult res;
  check_input(in);
  std::vector<bool> okv;
  const std::vector<double> rate = rate_of(in, okv);
  res.rate_mean_rad_s = mean_rate(rate);

  // 1. Structure functions.
  if (opt.progress) opt.progress("structure functions", 0.0);
  res.meas = record_sf(in.counts, in.status, in.lsb_rad_s, in.tau0_s);
  const RecordSf& meas = res.meas;
  if (meas.points.size() < 12U) throw std::runtime_error(in.name + ": too few structure-function points to test a misfit");
  Context cx{in, opt, meas, rate, RecordShape{in.tau0_s, static_cast<double>(in.counts.size()) * in.tau0_s},
             in.counts.size(), BandOptions{}, SpectralPeak{}, StepEstimate{}, ResonanceStart{}, 0.0, 0.0};
  const RatePeriodogram periodogram(rate, in.tau0_s);  // computed at the first sinusoid search
  cx.periodogram = &periodogram;
  // The resonance candidate's start: the rate's Welch band (periodogram.hpp), over the band characterise searches.
  if (has(opt.candidates, Component::kResonance)) {
    res.resonance_band = band_peak(rate, in.tau0_s, 0.0, 0.49 / in.tau0_s);
    cx.resonance_start = resonance_start(res.resonance_band);
  }
  cx.bands.runs = opt.mc_runs;
  cx.bands.threads = opt.threads;
  cx.bands.seed = opt.seed;
  cx.bands.lsb_rad_s = in.lsb_rad_s;
  cx.bands.draws = opt.band_draws;

  // 2. Baseline.
  const BaselineStage base = fit_baseline(cx, res);
  const FitData& d1 = base.data;
  res.change_point = change_point(rate, in.tau0_s);
  res.local_step = locate_step(rate, in.tau0_s);
  if (res.local_step.localised) res.change_point = {res.local_step.at_s, res.local_step.size_rad_s};
  cx.change_point = res.change_point;

  // 3-4. Misfit and causes, greedy: each round names the best candidate (BIC), the decision rules may
  // replace it, the model is extended and refitted with its own band, and the search stops when no misfit
  // remains.
  std::vector<Component> model_cs = opt.baseline;
  ModelFit current = base.fit;
  FitData dc = d1;             // band data (sd, bias) of the current model
  bool dc_is_current = false;  // dc comes from a band of `current` (not of the baseline)
  const bool misfits = !res.baseline.misfit.empty();
  if (!misfits) res.notes.push_back("the measurement stays inside the baseline band: the baseline suffices");
  for (unsigned round = 0; misfits && round < opt.max_causes; ++round) {
    const std::vector<Candidate> cands = candidate_round(cx, round, model_cs, current, dc);
    if (round == 0U) res.candidates = cands;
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
    DecisionEvidence ev;
    const double step_noise = window_noise(random_part_of(current.params), in.tau0_s, cx.n, kStepWindows);
    Candidate chosen = decide_resonance_vs_tone(cx, cands, *best, res);
    chosen = decide_step_vs_rrw(cx, cands, chosen, step_noise, ev, res);
    const bool filter_tested_before = res.filter_vs_gm.tested;
    chosen = decide_filter_vs_gm(cx, cands, chosen, dc, res);
    const bool filter_tested_now = res.filter_vs_gm.tested && !filter_tested_before;
    chosen = decide_gm_vs_rrw(cx, cands, chosen, model_cs, ev, res);
    chosen = decide_rrw_vs_step(cx, cands, chosen, step_noise, ev, res);
    if (!chosen.ok || chosen.delta_bic < opt.min_delta_bic) {
      res.notes.push_back("no other candidate lowers BIC by " + g3(opt.min_delta_bic));
      break;
    }

    Cause cause;
    cause.component = chosen.component;
    cause.delta_bic = chosen.delta_bic;
    model_cs = with_component(model_cs, chosen.component);
    if (chosen.component == Component::kSinusoid && chosen.peak.found) {
      cx.sinusoid_peak = chosen.peak;
      res.notes.push_back("sinusoid f from the rate's periodogram: " + fmt("%.6g", cx.sinusoid_peak.f_hz) + " +- " +
                          g3(cx.sinusoid_peak.f_stderr_hz) + " Hz (peak " + g3(cx.sinusoid_peak.peak_to_background) +
                          " x the local background; the structure functions gave " +
                          g3(chosen.f_sf_hz) + " Hz), held in the fits");
    }
    if (chosen.component == Component::kResonance) {
      cx.resonance_f0_hz = chosen.params.get(Component::kResonance, 2);
      cx.resonance_beta = chosen.params.get(Component::kResonance, 1);
      res.notes.push_back("resonance f0 " + fmt("%.6g", cx.resonance_f0_hz) + " Hz (" +
                          (chosen.f0_fitted ? "fitted within +-FWHM of" : "held at") + " the Welch band's centroid " +
                          fmt("%.6g", res.resonance_band.f_hz) + " Hz) and beta " + g3(cx.resonance_beta) +
                          " 1/s (pi x the band's width " + g3(cx.resonance_start.width_hz) + " Hz), held in the fits");
    }
    cx.progress("fit with cause " + std::to_string(round + 1U), 0.0);
    current = cx.fit(model_cs, dc, &current.params);
    cause_params_from(cause, current, cx);
    cause.evidence = evidence_for(chosen.component, cause.params, meas, res.baseline, cands, opt.z_band, ev.step_rrw,
                                  ev.gm_rrw);
    if (std::isfinite(ev.own_chi2_gm) && (chosen.component == Component::kGmRate || chosen.component == Component::kRrw))
      cause.evidence += "; refitted with each one's own Monte Carlo band, chi2 gm_rate " + g3(ev.own_chi2_gm) +
                        " vs rrw " + g3(ev.own_chi2_rrw) +
                        (chosen.component == Component::kGmRate ? " (the bend is needed)" : " (the bend is not needed)");
    if (chosen.component == Component::kBiasStep) cause.evidence += "; " + local_step_note(res.local_step);
    if (filter_tested_now && chosen.component == res.filter_vs_gm.winner)
      cause.evidence += filter_vs_gm_evidence(res.filter_vs_gm);
    res.causes.push_back(cause);
    res.notes.push_back("cause " + std::to_string(round + 1) + ": " + model::info(chosen.component).name +
                        " (dBIC " + g3(chosen.delta_bic) + ")");
    // Re-check against the extended model's own band: stop when no misfit remains.
    dc_is_current = false;
    if (round + 1U < opt.max_causes) {
      const Band band_c = cx.band(current.params, opt.seed + kCauseBandSeedStep * (round + 1U), opt.mc_runs, opt.threads,
                                  "band with cause " + std::to_string(round + 1U));
      std::vector<double> bc;
      dc = make_data(meas, band_c, current.params, opt.sd_floor, bc);
      dc_is_current = true;
      // Refit with the extended model's own band (sd, bias): the baseline's band misstates both when the
      // added component dominates.
      const ModelFit refit = cx.fit(model_cs, dc, &current.params);
      if (refit.ok && refit.chi2 <= chi2_of(current.params, dc)) {
        current = refit;
        cause_params_from(res.causes.back(), current, cx);
      }
      current.chi2 = chi2_of(current.params, dc);
    }
    const std::size_t reviews = res.gm_angle_review.size();
    review_gm_angle(cx, round, model_cs, current, dc, res);
    if (res.gm_angle_review.size() > reviews && res.gm_angle_review.back().dropped) {
      cause_params_from(res.causes.back(), current, cx);
      res.causes.back().evidence += "; " + res.gm_angle_review.back().evidence;
    }
    review_tone(cx, model_cs, current, dc, meas, res.baseline, res.candidates, res);
    if (dc_is_current) {
      const ModelView check = view_of(current, meas, dc, opt.z_band);
      if (check.misfit.empty()) {
        res.notes.push_back("no misfit remains after " + std::string(model::info(chosen.component).name));
        break;
      }
    }
  }

  // 5. The extended model on its own band.
  if (res.causes.empty()) {
    res.extended = res.baseline;
  } else {
    FitData de = dc;
    if (opt.extended_band && !dc_is_current) {
      const Band band_e = cx.band(current.params, opt.seed + kCauseBandSeedStep, opt.mc_runs, opt.threads,
                                  "extended model's band");
      std::vector<double> be_bias;
      de = make_data(meas, band_e, current.params, opt.sd_floor, be_bias);
    }
    res.extended = view_of(current, meas, de, opt.z_band);
    res.extended.fit.chi2 = chi2_of(current.params, de);
    judge_view(res.extended, de);
  }
  if (res.extended.fit.params.has(Component::kBiasStep)) {
    double& s = res.extended.fit.params.value[idx(Component::kBiasStep)][0];
    s = std::copysign(s, res.change_point.size_rad_s);
  }

  // 6. Gain: AIC/BIC on the full record, the hold-out halves, the loop view.
  Gain& g = res.gain;
  {
    const double aic_b = res.baseline.fit.chi2 + 2.0 * static_cast<double>(res.baseline.fit.free_params);
    const double aic_e = chi2_of(res.extended.fit.params, d1) + 2.0 * static_cast<double>(res.extended.fit.free_params);
    const double lnn = std::log(static_cast<double>(meas.points.size()));
    g.aic_delta = aic_e - aic_b;
    g.bic_delta = g.aic_delta + (lnn - 2.0) * static_cast<double>(res.extended.fit.free_params - res.baseline.fit.free_params);
  }
  if (opt.holdout && cx.n >= 2U * kMinSamples) holdout_gain(cx, model_cs, d1, res);
  g.loop.spec = opt.loop;
  g.loop.measured_ms_rad2 = measured_loop_ms(rate, okv, opt.loop, in.tau0_s);
  g.loop.baseline = predict_loop(res.baseline.fit.params, opt.loop, in.tau0_s);
  g.loop.extended = predict_loop(res.extended.fit.params, opt.loop, in.tau0_s);
  return res;
}

}  // namespace driftwatch::explain
