#include "driftlab/characterise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "explain/periodogram.hpp"
#include "io/input_error.hpp"
#include "io/sf_batch.hpp"
#include "math_constants.hpp"
#include "model/structure_function.hpp"

namespace driftwatch::host {
namespace {

using model::Component;

// sqrt(2 ln 2 / pi) rounded as IEEE Std 952 prints it: the flicker floor sigma_min = 0.664 B.
constexpr double kFlickerFloor = 0.664;
// A component "rests" on the taus where it holds at least this share of the model's sigma^2.
constexpr double kRestShare = 1.0 / 3.0;
constexpr std::size_t kMinSamples = 256;

std::size_t idx(Component c) { return static_cast<std::size_t>(c); }

Parameter parameter_of(const fit::FitResult& fr, Component c, std::size_t k) {
  Parameter p;
  if (!fr.params.has(c)) return p;
  p.present = true;
  p.value = fr.params.value[idx(c)][k];
  p.stderr_si = fr.stderr_si[idx(c)][k];
  p.unresolved = fr.unresolved[idx(c)][k];
  return p;
}

// The tau range where component c holds >= kRestShare of the model's D^2 (Allan variance) on the table.
void rest_range(const model::Params& params, Component c, const std::vector<AllanPoint>& table, Parameter& p) {
  if (!p.present || p.unresolved) return;
  double best = 0.0;
  double best_tau = 0.0;
  for (const AllanPoint& a : table) {
    const model::SfValue all = model::model_sf(params, 2U, a.tau_s);
    const model::SfValue own = model::component_sf(c, params.value[idx(c)], 2U, a.tau_s);
    if (!all.ok() || !own.ok() || !(all.value > 0.0)) continue;
    const double share = own.value / all.value;
    if (share > best) {
      best = share;
      best_tau = a.tau_s;
    }
    if (share >= kRestShare) {
      if (p.tau_lo_s == 0.0) p.tau_lo_s = a.tau_s;
      p.tau_hi_s = a.tau_s;
    }
  }
  p.peak_share = best;
  if (p.tau_lo_s == 0.0) p.tau_lo_s = p.tau_hi_s = best_tau;
}

std::vector<AllanPoint> allan_table(const io::Column& col, const io::InputOptions& o, double factor) {
  io::SfRequest req = io::sf_request(o, col);
  req.orders = {2U};
  req.ladder = io::TauLadder::kList;
  req.m_list = allan_m_grid(col.counts.size(), o.tau0_s);
  req.overlap_p = 0;
  const io::SfResult res = io::run_sf(col.counts, col.status, req);
  std::vector<AllanPoint> out;
  for (const io::SfEstimate& e : res.estimates) {
    const sf::Readout& r = e.readout;
    if (r.order != 2U || !r.valid || r.count < 1U) continue;
    AllanPoint a;
    a.tau_s = r.tau_s;
    a.adev = r.dev * factor;
    a.lo = e.have_stats ? e.dev_low * factor : std::numeric_limits<double>::quiet_NaN();
    a.hi = e.have_stats ? e.dev_high * factor : std::numeric_limits<double>::quiet_NaN();
    a.edf = e.edf;
    a.count = r.count;
    out.push_back(a);
  }
  return out;
}

Classic classic_of(const std::vector<AllanPoint>& t, double tau0_s, std::size_t samples) {
  Classic c;
  const double m1 = std::round(1.0 / tau0_s);
  const double t_max = static_cast<double>(samples) * tau0_s / 9.0;
  c.sigma_min = std::numeric_limits<double>::infinity();
  for (const AllanPoint& a : t) {
    if (m1 >= 1.0 && std::fabs(a.tau_s - m1 * tau0_s) < 0.5 * tau0_s) {
      c.have_sigma_1s = true;
      c.sigma_1s = a.adev;  // N = sigma(1 s) * sqrt(1 s)
    }
    if (a.tau_s >= m1 * tau0_s - 0.5 * tau0_s && a.tau_s <= t_max && a.adev < c.sigma_min) {
      c.sigma_min = a.adev;
      c.tau_min_s = a.tau_s;
    }
  }
  if (!std::isfinite(c.sigma_min)) {
    c.sigma_min = 0.0;
    return c;
  }
  c.bias_instability = c.sigma_min / kFlickerFloor;
  double last_tau = 0.0;
  double last = 0.0;
  for (const AllanPoint& a : t) {
    if (a.tau_s <= c.tau_min_s || a.tau_s > t_max) continue;
    const double k = a.adev * std::sqrt(3.0 / a.tau_s);
    if (!c.have_rw || k < c.rw) {
      c.rw = k;
      c.rw_tau_s = a.tau_s;
      c.have_rw = true;
    }
    last_tau = a.tau_s;
    last = a.adev;
  }
  // No rise after the floor: the line through the last point bounds K from above, nothing more.
  c.rw_bound_only = !c.have_rw || !(last > c.sigma_min * std::sqrt(std::sqrt(last_tau / c.tau_min_s)));
  return c;
}

// Minimum of the model's sigma(tau) on 50 taus a decade over [lo, hi], and its stderr (see characterise.hpp).
Parameter model_floor(const fit::FitResult& fr, double lo_s, double hi_s) {
  Parameter p;
  if (!(hi_s > lo_s)) return p;
  double best = std::numeric_limits<double>::infinity();
  double best_tau = 0.0;
  const int steps = static_cast<int>(std::ceil(50.0 * std::log10(hi_s / lo_s)));
  for (int j = 0; j <= steps; ++j) {
    const double t = lo_s * std::pow(hi_s / lo_s, static_cast<double>(j) / steps);
    const double v = model_adev(fr.params, t);
    if (std::isfinite(v) && v < best) {
      best = v;
      best_tau = t;
    }
  }
  if (!std::isfinite(best)) return p;
  const model::SfValue all = model::model_sf(fr.params, 2U, best_tau);
  double rel_var = 0.0;
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    const auto c = static_cast<Component>(i);
    if (!fr.params.present[i] || c == Component::kBias || fr.unresolved[i][0]) continue;
    const model::SfValue own = model::component_sf(c, fr.params.value[i], 2U, best_tau);
    const double amp = fr.params.value[i][0];
    if (!own.ok() || !all.ok() || !(all.value > 0.0) || !(amp > 0.0)) continue;
    const double share = own.value / all.value;
    rel_var += share * share * (fr.stderr_si[i][0] / amp) * (fr.stderr_si[i][0] / amp);
  }
  p.present = true;
  p.value = best / kFlickerFloor;
  p.stderr_si = p.value * std::sqrt(rel_var);
  p.tau_lo_s = p.tau_hi_s = best_tau;
  return p;
}

double sinc(double x) { return std::fabs(x) < 1e-8 ? 1.0 : std::sin(x) / x; }

// |H(f)| of the fitted output filter (filtered_arw's moving average; 1 without one).
double filter_gain_at(const fit::FitResult& fr, double f_hz) {
  if (!fr.params.has(Component::kFilteredArw)) return 1.0;
  return std::fabs(sinc(kPi * f_hz / fr.params.value[static_cast<std::size_t>(Component::kFilteredArw)][1]));
}


// The rate samples in SI, missing ones at the mean of the rest (no power added at any frequency but 0).
std::vector<double> rate_si(const io::Column& col, double factor) {
  double sum = 0.0;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < col.counts.size(); ++i) {
    if (col.status[i] != sf::SampleStatus::kValid) continue;
    sum += col.value(i);
    ++valid;
  }
  const double mean = valid > 0U ? sum / static_cast<double>(valid) : 0.0;
  std::vector<double> y(col.counts.size());
  for (std::size_t i = 0; i < y.size(); ++i) {
    y[i] = factor * (col.status[i] != sf::SampleStatus::kValid ? mean : col.value(i));
  }
  return y;
}

// The tone search of characterise.hpp: the periodogram's peak over 20 cycles per record .. 0.49 / tau0; when
// it stands kTonePeakRatio above its background, the fit with a sinusoid at that f (held) replaces `fr` if it
// lowers chi2 by more than kToneChi2Gain * scale.
Tone search_tone(const io::Column& col, double factor, double tau0_s, const std::vector<model::SfPoint>& pts,
                 const fit::ComponentSet& set, const std::string& where, fit::FitResult& fr, fit::FitStatus& status) {
  Tone t;
  if (set.has(Component::kSinusoid)) return t;  // the user's set has one already (f fitted)
  const double record_s = static_cast<double>(col.counts.size()) * tau0_s;
  const explain::SpectralPeak pk = explain::spectral_peak(rate_si(col, factor), tau0_s, 20.0 / record_s, 0.49 / tau0_s);
  t.searched = true;
  if (!pk.found) return t;
  t.peak_f_hz = pk.f_hz;
  t.peak_f_stderr_hz = pk.f_stderr_hz;
  t.peak_ratio = pk.peak_to_background;
  t.peak_amplitude = pk.amplitude;
  t.chi2_dof_without = fr.chi2_dof;
  if (pk.peak_to_background < kTonePeakRatio) return t;
  t.tried = true;
  fit::ComponentSet with = set;
  with.add(Component::kSinusoid);
  fit::FitOptions opt;
  const auto si = static_cast<std::size_t>(Component::kSinusoid);
  opt.fixed[si][1] = true;
  opt.fixed_value[si][1] = pk.f_hz;
  fit::FitResult tf;
  const fit::FitStatus ts = fit_or_throw(pts, with, where, tf, opt);
  t.chi2_dof_with = tf.chi2_dof;
  if (!(tf.chi2 < fr.chi2 - kToneChi2Gain * fr.chi2_scale) || tf.unresolved[si][0]) return t;
  fr = tf;
  status = ts;
  t.present = true;
  t.f_hz = pk.f_hz;
  t.amplitude_fit = fr.params.value[si][0];
  t.amplitude_samples = t.amplitude_fit * sinc(kPi * t.f_hz * tau0_s);
  t.filter_gain = filter_gain_at(fr, t.f_hz);
  t.amplitude = t.filter_gain > 0.0 ? t.amplitude_fit / t.filter_gain : 0.0;
  t.amplitude_stderr = t.filter_gain > 0.0 ? fr.stderr_si[si][0] / t.filter_gain : 0.0;
  return t;
}

// The resonance search of characterise.hpp: the Welch band from 1 Hz-equivalent (40 bins) to 0.49 / tau0; when
// it stands kBandPeakRatio above its baseline and is wider than a line, the fit with a resonance near its
// centroid and width replaces `fr` if it lowers chi2 by more than kToneChi2Gain * scale.
Resonance search_resonance(const io::Column& col, double factor, double tau0_s, const std::vector<model::SfPoint>& pts,
                           const fit::ComponentSet& set, const std::string& where, fit::FitResult& fr,
                           fit::FitStatus& status) {
  Resonance r;
  if (set.has(Component::kResonance)) return r;  // the user's set has one already (f0 fitted)
  const std::vector<double> y = rate_si(col, factor);
  const explain::SpectralBand b = explain::band_peak(y, tau0_s, 0.0, 0.49 / tau0_s);
  r.searched = true;
  if (!b.found) return r;
  r.band_f_hz = b.f_hz;
  r.band_ratio = b.peak_to_baseline;
  r.band_fwhm_hz = b.fwhm_hz;
  r.band_resolution_hz = b.resolution_hz;
  r.band_rms = b.excess_rms;
  r.chi2_dof_without = fr.chi2_dof;
  const explain::ResonanceStart st = explain::resonance_start(b);
  if (!st.usable) return r;
  r.tried = true;
  fit::ComponentSet with = set;
  with.add(Component::kResonance);
  fit::FitOptions opt;
  const auto ri = static_cast<std::size_t>(Component::kResonance);
  // beta, sigma and f0 within the bounds of explain::resonance_start; f0 first held at the band's centroid.
  opt.lower[ri][1] = st.beta_lo;
  opt.upper[ri][1] = st.beta_hi;
  opt.lower[ri][0] = st.sigma_lo;
  opt.upper[ri][0] = st.sigma_hi;
  fit::FitOptions held = opt;
  held.fixed[ri][2] = true;
  held.fixed_value[ri][2] = st.f0_hz;
  fit::FitResult rf;
  fit::FitStatus rs = fit_or_throw(pts, with, where, rf, held);
  opt.lower[ri][2] = st.f0_lo_hz;
  opt.upper[ri][2] = st.f0_hi_hz;
  fit::FitResult ff;
  const fit::FitStatus fs = fit_or_throw(pts, with, where, ff, opt);
  r.f0_fitted = ff.chi2 < rf.chi2 - kToneChi2Gain * rf.chi2_scale && !ff.unresolved[ri][2];
  if (r.f0_fitted) {
    rf = ff;
    rs = fs;
  }
  r.chi2_dof_with = rf.chi2_dof;
  if (!(rf.chi2 < fr.chi2 - kToneChi2Gain * fr.chi2_scale) || rf.unresolved[ri][0]) return r;
  fr = rf;
  status = rs;
  r.present = true;
  r.f0_hz = fr.params.value[ri][2];
  r.f0_stderr_hz = fr.stderr_si[ri][2];
  r.beta = fr.params.value[ri][1];
  r.beta_stderr = fr.stderr_si[ri][1];
  r.q = kPi * r.f0_hz / r.beta;
  r.sigma_fit = fr.params.value[ri][0];
  r.filter_gain = filter_gain_at(fr, r.f0_hz);
  r.sigma = r.filter_gain > 0.0 ? r.sigma_fit / r.filter_gain : 0.0;
  r.sigma_stderr = r.filter_gain > 0.0 ? fr.stderr_si[ri][0] / r.filter_gain : 0.0;
  return r;
}

}  // namespace

std::vector<std::uint32_t> allan_m_grid(std::size_t samples, double tau0_s) {
  std::vector<std::uint32_t> m;
  const double m_max = std::floor(static_cast<double>(samples) / 4.0);
  for (int j = 0;; ++j) {
    const double v = std::round(std::pow(10.0, j / 10.0));
    if (v > m_max || v > 4.0e9) break;
    m.push_back(static_cast<std::uint32_t>(v));
  }
  for (const double t : {1.0, 3.0}) {
    const double v = std::round(t / tau0_s);
    if (v >= 1.0 && v <= m_max) m.push_back(static_cast<std::uint32_t>(v));
  }
  std::sort(m.begin(), m.end());
  m.erase(std::unique(m.begin(), m.end()), m.end());
  return m;
}

double model_adev(const model::Params& params, double tau_s) {
  const model::SfValue v = model::model_sf(params, 2U, tau_s);
  if (!v.ok() || !(v.value >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(v.value / (2.0 * tau_s * tau_s));
}

AxisResult characterise_axis(const AxisJob& job, const io::InputOptions& o, const fit::ComponentSet& set,
                             ToneSearch tone) {
  const io::Recording& rec = *job.recording;
  const io::Column& col = rec.columns[job.column];
  AxisResult r;
  r.source = rec.source;
  r.column = col.name;
  r.kind = job.kind;
  r.samples = rec.rows;
  r.missing = col.missing;
  r.tau0_s = o.tau0_s;
  if (job.time_axis != nullptr) {
    r.timed = true;
    r.time_axis = *job.time_axis;
  }
  const io::Quantity q = job.kind == SensorKind::kGyro ? io::Quantity::kRate : io::Quantity::kAcceleration;
  r.unit = &io::resolve_unit(job.unit_option, col.name, q, r.unit_from);
  const std::string where = rec.source + " column '" + col.name + "'";
  if (io::noise_free(col, true)) {
    throw io::InputError(where + ": no noise: every sample is the same value; there is nothing to characterise");
  }
  if (rec.rows < kMinSamples) {
    throw io::InputError(where + ": " + std::to_string(rec.rows) + " samples; characterise needs at least " +
                         std::to_string(kMinSamples) + " (six octaves of tau at order 3 for the fit)");
  }
  const double factor = r.unit->to_si;

  const io::SfResult res = io::run_sf(col.counts, col.status, io::sf_request(o, col));
  std::size_t dropped = 0;
  const std::vector<model::SfPoint> pts = fit_points(res, factor, where, dropped);
  r.fit_status = fit_or_throw(pts, set, where, r.fit);
  r.verdict = verdict_of(r.fit);
  // The periodogram of 10^6 samples costs ~3.5e9 instructions, 2-3x the rest of an axis: only where the set misses.
  if (tone == ToneSearch::kAlways || (tone == ToneSearch::kAuto && r.verdict.verdict == fit::Verdict::kMisfit)) {
    r.tone = search_tone(col, factor, o.tau0_s, pts, set, where, r.fit, r.fit_status);
    // The resonance competes with the set's fit, or with the set and its tone where one was kept (a tone in a
    // band is the band's strongest bin): the lower chi2 wins.
    const fit::ComponentSet base = set;
    r.resonance = search_resonance(col, factor, o.tau0_s, pts, base, where, r.fit, r.fit_status);
    if (r.resonance.present && r.tone.present) {
      const auto si = static_cast<std::size_t>(Component::kSinusoid);
      if (!r.fit.params.present[si]) r.tone.present = false;  // replaced by the resonance
    }
    if (r.tone.present || r.resonance.present) r.verdict = verdict_of(r.fit);
  }

  r.allan = allan_table(col, o, factor);
  r.classic = classic_of(r.allan, o.tau0_s, rec.rows);

  const fit::FitResult& fr = r.fit;
  const Component white = fr.params.has(Component::kFilteredArw) ? Component::kFilteredArw : Component::kArw;
  r.white = parameter_of(fr, white, 0);
  r.flicker = parameter_of(fr, Component::kBiasInstability, 0);
  r.walk = parameter_of(fr, Component::kRrw, 0);
  r.ramp = parameter_of(fr, Component::kRamp, 0);
  r.quant = parameter_of(fr, Component::kWhiteAngle, 0);
  r.bias = parameter_of(fr, Component::kBias, 0);
  rest_range(fr.params, white, r.allan, r.white);
  rest_range(fr.params, Component::kBiasInstability, r.allan, r.flicker);
  rest_range(fr.params, Component::kRrw, r.allan, r.walk);
  rest_range(fr.params, Component::kRamp, r.allan, r.ramp);
  rest_range(fr.params, Component::kWhiteAngle, r.allan, r.quant);
  r.floor = model_floor(fr, std::max(o.tau0_s, std::round(1.0 / o.tau0_s) * o.tau0_s),
                        static_cast<double>(rec.rows) * o.tau0_s / 9.0);
  if (fr.params.has(Component::kFilteredArw)) {
    const Parameter inv = parameter_of(fr, Component::kFilteredArw, 1);
    r.filter_window = inv;
    r.filter_window.value = inv.value > 0.0 ? 1.0 / inv.value : 0.0;
    r.filter_window.stderr_si = inv.value > 0.0 ? inv.stderr_si / (inv.value * inv.value) : 0.0;  // delta method
    r.filter_window.tau_lo_s = o.tau0_s;
    r.filter_window.tau_hi_s = 4.0 * o.tau0_s;  // the first octaves, where the window bends D^N
  }
  return r;
}

}  // namespace driftwatch::host
