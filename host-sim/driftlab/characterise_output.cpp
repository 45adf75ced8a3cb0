#include "driftlab/characterise_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "driftlab/time_axis_json.hpp"
#include "io/gnuplot.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/time_axis.hpp"
#include "math_constants.hpp"

namespace driftwatch::host {
namespace {

using json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / kPi;
constexpr double kMg = 1e-3 * io::kStandardGravity_m_s2;  // m/s^2 per mg
constexpr double kFlickerFloor = 0.664;                   // sigma_min = 0.664 B (IEEE Std 952)

std::string g(double v, int digits = 4) {
  if (!std::isfinite(v)) return "nan";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

json number(double x) { return std::isfinite(x) ? json(x) : json(); }

const char* sensor_name(SensorKind k) { return k == SensorKind::kGyro ? "gyro" : "accelerometer"; }

struct RoleInfo {
  Role role;
  const char* gyro_name;
  const char* accel_name;
  const char* gyro_si;
  const char* accel_si;
};
constexpr RoleInfo kRoles[] = {
    {Role::kWhite, "arw", "vrw", "rad/s/sqrt(Hz)", "m/s^2/sqrt(Hz)"},
    {Role::kFlicker, "flicker_b", "flicker_b", "rad/s", "m/s^2"},
    {Role::kWalk, "rrw", "acceleration_random_walk", "rad/s^2/sqrt(Hz)", "m/s^3/sqrt(Hz)"},
    {Role::kRamp, "rate_ramp", "acceleration_ramp", "rad/s^2", "m/s^3"},
    {Role::kQuant, "quantisation", "quantisation", "rad", "m/s"},
    {Role::kBias, "bias", "bias", "rad/s", "m/s^2"},
};

const Parameter& param(const AxisResult& a, Role r) {
  switch (r) {
    case Role::kWhite: return a.white;
    case Role::kFlicker: return a.flicker;
    case Role::kWalk: return a.walk;
    case Role::kRamp: return a.ramp;
    case Role::kQuant: return a.quant;
    case Role::kBias: return a.bias;
  }
  return a.white;
}

const char* role_name(SensorKind k, const RoleInfo& r) { return k == SensorKind::kGyro ? r.gyro_name : r.accel_name; }

// The classic read-off of a role, SI (NaN where there is none).
double classic_value(const AxisResult& a, Role r) {
  const Classic& c = a.classic;
  if (r == Role::kWhite) return c.have_sigma_1s ? c.sigma_1s : NAN;
  if (r == Role::kFlicker) return c.sigma_min > 0.0 ? c.bias_instability : NAN;
  if (r == Role::kWalk) return c.have_rw ? c.rw : NAN;
  return NAN;
}

std::string pm(const Parameter& p, double scale) {
  if (!p.present) return "-";
  if (p.unresolved) return "0 (unresolved)";
  return g(p.value * scale) + " +- " + g(p.stderr_si * scale, 2);
}

json param_json(const AxisResult& a, const RoleInfo& ri) {
  const Parameter& p = param(a, ri.role);
  const ShownUnit u = shown_unit(a.kind, ri.role);
  json j;
  j["fitted"] = p.present;
  if (!p.present) return j;
  j["value_si"] = p.unresolved ? json(0.0) : number(p.value);
  j["stderr_si"] = p.unresolved ? json() : number(p.stderr_si);
  j["unit_si"] = a.kind == SensorKind::kGyro ? ri.gyro_si : ri.accel_si;
  j["value"] = p.unresolved ? json(0.0) : number(p.value * u.scale);
  j["stderr"] = p.unresolved ? json() : number(p.stderr_si * u.scale);
  j["unit"] = u.unit;
  j["unresolved"] = p.unresolved;
  if (!p.unresolved && ri.role != Role::kBias) {
    j["tau_range_s"] = {number(p.tau_lo_s), number(p.tau_hi_s)};
    j["peak_share"] = number(p.peak_share);
  }
  // The classic sigma_min / 0.664 is the reading of the bias instability (bias_instability_floor), not of B.
  const double c = ri.role == Role::kFlicker ? NAN : classic_value(a, ri.role);
  if (std::isfinite(c)) {
    j["classic_si"] = c;
    j["classic"] = c * u.scale;
  }
  return j;
}

// A spectral search's outcome: kept or not, and chi2/dof with and without the added component where it was fitted.
void fitted_json(json& j, bool present, bool tried, double chi2_dof_without, double chi2_dof_with) {
  j["fitted"] = present;
  if (!tried) return;
  j["chi2_dof_without"] = number(chi2_dof_without);
  j["chi2_dof_with"] = number(chi2_dof_with);
}

json resonance_json(const AxisResult& a) {
  const Resonance& r = a.resonance;
  const ShownUnit u = shown_unit(a.kind, Role::kBias);
  json j;
  j["searched"] = r.searched;
  if (!r.searched) return j;
  j["welch_band"] = {{"f_hz", number(r.band_f_hz)}, {"peak_to_baseline", number(r.band_ratio)},
                     {"fwhm_hz", number(r.band_fwhm_hz)}, {"resolution_hz", number(r.band_resolution_hz)},
                     {"excess_rms", number(r.band_rms * u.scale)}, {"threshold", kBandPeakRatio},
                     {"min_width_bins", kBandMinBins}};
  fitted_json(j, r.present, r.tried, r.chi2_dof_without, r.chi2_dof_with);
  if (!r.present) return j;
  j["f0_hz"] = number(r.f0_hz);
  j["f0_held"] = !r.f0_fitted;
  j["f0_stderr_hz"] = number(r.f0_stderr_hz);
  j["beta_per_s"] = number(r.beta);
  j["beta_stderr_per_s"] = number(r.beta_stderr);
  j["beta_from"] = "structure_functions";  // explain holds beta at the Welch band's width instead (docs/characterise.md)
  j["fwhm_hz"] = number(r.beta / kPi);
  j["q"] = number(r.q);
  j["sigma_si"] = number(r.sigma);
  j["sigma_stderr_si"] = number(r.sigma_stderr);
  j["unit_si"] = a.kind == SensorKind::kGyro ? "rad/s" : "m/s^2";
  j["sigma"] = number(r.sigma * u.scale);
  j["sigma_stderr"] = number(r.sigma_stderr * u.scale);
  j["sigma_after_filter"] = number(r.sigma_fit * u.scale);
  j["filter_gain"] = number(r.filter_gain);
  j["unit"] = u.unit;
  j["meaning"] = "narrow-band rate, autocovariance sigma^2 exp(-beta |t|) cos(2 pi f0 t): rms sigma before the output "
                 "filter (sigma_after_filter / |H(f0)|), half-power width beta / pi Hz, Q = pi f0 / beta";
  return j;
}

json tone_json(const AxisResult& a) {
  const Tone& t = a.tone;
  const ShownUnit u = shown_unit(a.kind, Role::kBias);
  json j;
  j["searched"] = t.searched;
  if (!t.searched) return j;
  j["periodogram"] = {{"f_hz", number(t.peak_f_hz)}, {"f_stderr_hz", number(t.peak_f_stderr_hz)},
                      {"peak_to_background", number(t.peak_ratio)}, {"amplitude_samples", number(t.peak_amplitude * u.scale)},
                      {"threshold", kTonePeakRatio}};
  fitted_json(j, t.present, t.tried, t.chi2_dof_without, t.chi2_dof_with);
  if (!t.present) return j;
  j["f_hz"] = number(t.f_hz);
  j["f_held"] = true;
  j["amplitude_si"] = number(t.amplitude);
  j["amplitude_stderr_si"] = number(t.amplitude_stderr);
  j["unit_si"] = a.kind == SensorKind::kGyro ? "rad/s" : "m/s^2";
  j["amplitude"] = number(t.amplitude * u.scale);
  j["amplitude_stderr"] = number(t.amplitude_stderr * u.scale);
  j["amplitude_samples"] = number(t.amplitude_samples * u.scale);
  j["unit"] = u.unit;
  j["filter_gain"] = number(t.filter_gain);
  j["meaning"] = "sinusoidal rate A sin(2 pi f t): amplitude A at the output filter's input (the fitted line / |H(f)|, "
                 "H = sinc(pi f T)); amplitude_samples: the line in the rate samples (fitted line * sinc(pi f tau0))";
  return j;
}

json axis_json(const AxisResult& a) {
  json j;
  j["input"] = a.source;
  j["column"] = a.column;
  j["sensor"] = sensor_name(a.kind);
  j["unit"] = a.unit->name;
  j["unit_from"] = a.unit_from;
  j["samples"] = a.samples;
  j["missing"] = a.missing;
  j["tau0_s"] = a.tau0_s;
  j["rate_hz"] = 1.0 / a.tau0_s;
  if (a.timed) j["time_axis"] = time_axis_json(a.time_axis);
  j["status"] = a.verdict.text;
  j["hint"] = a.verdict.hint;
  j["fit"] = {{"fit_status", fit::to_string(a.fit_status)},
              {"chi2_dof", number(a.fit.chi2_dof)},
              {"chi2_dof_limit", number(a.verdict.limit)},
              {"dof", a.fit.dof},
              {"points_used", a.fit.points_used},
              {"converged", a.fit.converged}};
  json comps = json::array();
  for (const model::ComponentInfo& ci : model::kComponents) {
    if (a.fit.params.has(ci.id)) comps.push_back(ci.name);
  }
  j["fit"]["components"] = comps;
  json params;
  for (const RoleInfo& ri : kRoles) params[role_name(a.kind, ri)] = param_json(a, ri);
  if (a.floor.present) {
    const ShownUnit u = shown_unit(a.kind, Role::kFlicker);
    params["bias_instability_floor"] = {
        {"value_si", number(a.floor.value)}, {"stderr_si", number(a.floor.stderr_si)},
        {"unit_si", a.kind == SensorKind::kGyro ? "rad/s" : "m/s^2"}, {"value", number(a.floor.value * u.scale)},
        {"stderr", number(a.floor.stderr_si * u.scale)}, {"unit", u.unit}, {"tau_s", number(a.floor.tau_lo_s)},
        {"classic", std::isfinite(classic_value(a, Role::kFlicker)) ? number(classic_value(a, Role::kFlicker) * u.scale) : json()},
        {"classic_tau_s", number(a.classic.tau_min_s)},
        {"meaning", "the IEEE Std 952 bias instability (the headline): min of the fitted model's sigma(tau) over "
                    "1 s..T/9, read at tau_s, divided by 0.664; classic: the data's sigma_min / 0.664 at classic_tau_s"}};
  }
  if (params.contains("flicker_b")) {
    params["flicker_b"]["meaning"] = "the flicker (1/f) component's coefficient B, two-sided rate PSD B^2 / (2 pi f): "
                                     "the bias instability only where flicker alone sets the floor";
  }
  params["tone"] = tone_json(a);
  params["resonance"] = resonance_json(a);
  j["parameters"] = params;
  json filt;
  filt["fitted"] = a.filter_window.present;
  if (a.filter_window.present) {
    filt["window_s"] = a.filter_window.unresolved ? json() : number(a.filter_window.value);
    filt["window_stderr_s"] = a.filter_window.unresolved ? json() : number(a.filter_window.stderr_si);
    filt["window_over_tau0"] = a.filter_window.unresolved ? json() : number(a.filter_window.value / a.tau0_s);
    filt["unresolved"] = a.filter_window.unresolved;
    filt["meaning"] = "moving average of width T on the white noise (filtered_arw, docs/model.md); unresolved: no "
                      "filter visible at these taus";
  }
  j["filter"] = filt;
  const Classic& c = a.classic;
  const ShownUnit pu = plot_unit(a);
  j["classic"] = {{"sigma_1s", c.have_sigma_1s ? number(c.sigma_1s * pu.scale) : json()},
                  {"tau_min_s", number(c.tau_min_s)},
                  {"sigma_min", number(c.sigma_min * pu.scale)},
                  {"random_walk_tau_s", c.have_rw ? number(c.rw_tau_s) : json()},
                  {"random_walk_bound_only", c.rw_bound_only},
                  {"unit", pu.unit},
                  {"rules", "N = sigma(1 s); B = sigma_min / 0.664 (sigma_min from 1 s to T/9); K = min sigma(tau) "
                            "sqrt(3 / tau) over tau >= tau_min (the +1/2 line read at 3 s)"}};
  json t = json::array();
  for (const AllanPoint& p : a.allan) {
    t.push_back({number(p.tau_s), number(p.adev * pu.scale), number(p.lo * pu.scale), number(p.hi * pu.scale),
                 number(p.edf), p.count});
  }
  j["allan"] = {{"unit", pu.unit},
                {"interval", "68.3 % (Greenhall-Riley EDF, chi-square)"},
                {"columns", {"tau_s", "adev", "lo", "hi", "edf", "terms"}},
                {"rows", t}};
  return j;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (const char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string gp_text(const std::string& s) {
  std::string o;
  for (const char c : s) o += c == '\'' ? std::string("''") : std::string(1, c);
  return o;
}

std::string basename_of(const std::string& p) {
  const std::size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1U);
}

std::string tone_line(const AxisResult& a) {
  const Tone& t = a.tone;
  if (!t.searched) return "";
  const ShownUnit u = shown_unit(a.kind, Role::kBias);
  std::string s = "    tone              ";
  if (t.present) {
    s += "A " + g(t.amplitude * u.scale) + " +- " + g(t.amplitude_stderr * u.scale, 2) + " " + u.unit + " at f " +
         g(t.f_hz, 6) + " Hz (in the samples " + g(t.amplitude_samples * u.scale) + ", periodogram " +
         g(t.peak_amplitude * u.scale) + "; peak " + g(t.peak_ratio, 3) + "x background; chi2/dof " +
         g(t.chi2_dof_without, 3) + " without it)\n";
  } else if (t.tried) {
    s += "none kept (periodogram peak " + g(t.peak_ratio, 3) + "x background at " + g(t.peak_f_hz, 5) +
         " Hz; with it chi2/dof " + g(t.chi2_dof_with, 3) + ", without " + g(t.chi2_dof_without, 3) + ")\n";
  } else {
    s += "none (largest periodogram peak " + g(t.peak_ratio, 3) + "x background at " + g(t.peak_f_hz, 5) + " Hz, below " +
         g(kTonePeakRatio, 3) + "x)\n";
  }
  return s;
}

std::string resonance_line(const AxisResult& a) {
  const Resonance& r = a.resonance;
  if (!r.searched) return "";
  const ShownUnit u = shown_unit(a.kind, Role::kBias);
  std::string s = "    resonance         ";
  const std::string band = "Welch band " + g(r.band_ratio, 3) + "x baseline at " + g(r.band_f_hz, 5) + " Hz, FWHM " +
                           g(r.band_fwhm_hz, 3) + " Hz";
  if (r.present) {
    s += "sigma " + g(r.sigma * u.scale) + " +- " + g(r.sigma_stderr * u.scale, 2) + " " + u.unit + " rms at f0 " +
         g(r.f0_hz, 5) + (r.f0_fitted ? " Hz (fitted), Q " : " Hz (held), Q ") + g(r.q, 3) + " (beta " + g(r.beta, 3) + " 1/s fitted to D^N; " + band + "; chi2/dof " +
         g(r.chi2_dof_without, 3) + " without it)\n";
  } else if (r.tried) {
    s += "none kept (" + band + "; with it chi2/dof " + g(r.chi2_dof_with, 3) + ", without " + g(r.chi2_dof_without, 3) + ")\n";
  } else {
    s += "none (" + band + "; a resonance stands " + g(kBandPeakRatio, 3) + "x above, wider than " + g(kBandMinBins, 2) +
         " bins)\n";
  }
  return s;
}

}  // namespace

ShownUnit shown_unit(SensorKind kind, Role role) {
  if (kind == SensorKind::kGyro) {
    switch (role) {
      case Role::kWhite: return {kDeg * 60.0, "deg/sqrt(h)"};
      case Role::kFlicker: return {kDeg * 3600.0, "deg/h"};
      case Role::kWalk: return {kDeg * std::pow(3600.0, 1.5), "deg/h/sqrt(h)"};
      case Role::kRamp: return {kDeg * 3600.0 * 3600.0, "deg/h^2"};
      case Role::kQuant: return {kDeg * 3600.0, "arcsec"};
      case Role::kBias: return {kDeg * 3600.0, "deg/h"};
    }
  }
  switch (role) {
    case Role::kWhite: return {60.0, "m/s/sqrt(h)"};
    case Role::kFlicker: return {1.0 / kMg, "mg"};
    case Role::kWalk: return {std::pow(3600.0, 1.5), "m/s/h/sqrt(h)"};
    case Role::kRamp: return {3600.0 * 3600.0, "m/s/h^2"};
    case Role::kQuant: return {1.0, "m/s"};
    case Role::kBias: return {1.0 / kMg, "mg"};
  }
  return {1.0, ""};
}

ShownUnit plot_unit(const AxisResult& a) {
  const std::string n = a.unit->name;
  if (a.kind == SensorKind::kGyro) return n.rfind("deg", 0) == 0 ? ShownUnit{kDeg * 3600.0, "deg/h"} : ShownUnit{1.0, "rad/s"};
  return n == "g" || n == "mg" ? ShownUnit{1.0 / kMg, "mg"} : ShownUnit{1.0, "m/s^2"};
}

std::string text_table(const std::vector<AxisResult>& axes) {
  std::ostringstream s;
  for (const SensorKind kind : {SensorKind::kGyro, SensorKind::kAccelerometer}) {
    const bool any = std::any_of(axes.begin(), axes.end(), [&](const AxisResult& a) { return a.kind == kind; });
    if (!any) continue;
    const ShownUnit w = shown_unit(kind, Role::kWhite), b = shown_unit(kind, Role::kFlicker), k = shown_unit(kind, Role::kWalk);
    const bool gyro = kind == SensorKind::kGyro;
    s << (gyro ? "gyro" : "accelerometer") << " axes: fitted value +- stderr [classic read-off] (tau range it rests on, s)\n";
    s << "  " << (gyro ? "ARW" : "VRW") << " [" << w.unit << "], bias instability and flicker B [" << b.unit << "], "
      << (gyro ? "RRW" : "acceleration random walk") << " [" << k.unit << "], filter window [ms], tone ["
      << shown_unit(kind, Role::kBias).unit << ", Hz]\n";
    for (const AxisResult& a : axes) {
      if (a.kind != kind) continue;
      s << "  " << basename_of(a.source) << " " << a.column << " (" << a.unit->name << " from the " << a.unit_from << ", "
        << a.samples << " samples, " << g(1.0 / a.tau0_s) << " Hz): status " << a.verdict.text << ", chi2/dof "
        << g(a.fit.chi2_dof, 3) << " (misfit above " << g(a.verdict.limit, 3) << ")\n";
      if (a.timed) s << "    " << io::time_axis_line(a.time_axis) << "\n";
      auto row = [&](const char* name, const Parameter& p, double scale, double classic) {
        s << "    " << name << " " << pm(p, scale) << " [" << (std::isfinite(classic) ? g(classic * scale) : std::string("-")) << "]";
        if (p.present && !p.unresolved) s << " (" << g(p.tau_lo_s, 3) << "-" << g(p.tau_hi_s, 3) << ")";
        s << "\n";
      };
      row(gyro ? "ARW              " : "VRW              ", a.white, w.scale, classic_value(a, Role::kWhite));
      if (a.floor.present) {
        s << "    bias instability " << g(a.floor.value * b.scale) << " +- " << g(a.floor.stderr_si * b.scale, 2) << " ["
          << (std::isfinite(classic_value(a, Role::kFlicker)) ? g(classic_value(a, Role::kFlicker) * b.scale) : std::string("-"))
          << " at " << g(a.classic.tau_min_s, 3) << " s] (IEEE 952: min of the fitted sigma / 0.664, at "
          << g(a.floor.tau_lo_s, 3) << " s)\n";
      }
      row("flicker B        ", a.flicker, b.scale, NAN);
      row(gyro ? "RRW              " : "accel random walk", a.walk, k.scale, classic_value(a, Role::kWalk));
      if (a.ramp.present) row("ramp             ", a.ramp, shown_unit(kind, Role::kRamp).scale, NAN);
      if (a.quant.present) row("quantisation     ", a.quant, shown_unit(kind, Role::kQuant).scale, NAN);
      s << tone_line(a);
      s << resonance_line(a);
      if (a.filter_window.present) {
        s << "    filter window     "
          << (a.filter_window.unresolved ? std::string("none visible (unresolved)")
                                         : g(a.filter_window.value * 1e3) + " +- " + g(a.filter_window.stderr_si * 1e3, 2) +
                                               " ms (" + g(a.filter_window.value / a.tau0_s, 3) + " tau0)")
          << "\n";
      }
      if (!a.verdict.hint.empty()) s << "    " << a.verdict.hint << "\n";
    }
  }
  return s.str();
}

std::string json_text(const std::vector<AxisResult>& axes) {
  json arr = json::array();
  for (const AxisResult& a : axes) arr.push_back(axis_json(a));
  return arr.dump(1) + "\n";
}

std::string csv_text(const std::vector<AxisResult>& axes) {
  std::ostringstream s;
  s << "input,column,sensor,unit,samples,rate_hz,status,chi2_dof,chi2_dof_limit";
  for (const char* r : {"white", "flicker", "walk"}) {
    s << "," << r << "_name," << r << "," << r << "_stderr," << r << "_unit," << r << "_classic," << r << "_tau_lo_s," << r
      << "_tau_hi_s";
  }
  s << ",bias_instability_floor,bias_instability_floor_stderr,bias_instability_floor_tau_s,bias_instability_classic,"
       "bias_instability_classic_tau_s,filter_window_s,tone_f_hz,"
       "tone_amplitude,tone_amplitude_stderr,tone_amplitude_samples,tone_unit,resonance_f0_hz,resonance_q,"
       "resonance_sigma,resonance_sigma_stderr,resonance_unit\n";
  for (const AxisResult& a : axes) {
    s << csv_cell(a.source) << "," << csv_cell(a.column) << "," << sensor_name(a.kind) << "," << a.unit->name << ","
      << a.samples << "," << g(1.0 / a.tau0_s, 10) << "," << csv_cell(a.verdict.text) << "," << g(a.fit.chi2_dof, 6) << ","
      << g(a.verdict.limit, 6);
    for (const Role r : {Role::kWhite, Role::kFlicker, Role::kWalk}) {
      const RoleInfo& ri = kRoles[static_cast<int>(r)];
      const Parameter& p = param(a, r);
      const ShownUnit u = shown_unit(a.kind, r);
      const double c = r == Role::kFlicker ? NAN : classic_value(a, r);  // sigma_min / 0.664 reads the floor
      s << "," << role_name(a.kind, ri);
      if (!p.present) {
        s << ",,," << u.unit << ",,,";
        continue;
      }
      s << "," << (p.unresolved ? std::string("0") : g(p.value * u.scale, 6)) << ","
        << (p.unresolved ? std::string("inf") : g(p.stderr_si * u.scale, 3)) << "," << u.unit << ","
        << (std::isfinite(c) ? g(c * u.scale, 6) : std::string()) << "," << (p.unresolved ? std::string() : g(p.tau_lo_s, 4))
        << "," << (p.unresolved ? std::string() : g(p.tau_hi_s, 4));
    }
    const ShownUnit fu = shown_unit(a.kind, Role::kFlicker);
    if (a.floor.present) {
      s << "," << g(a.floor.value * fu.scale, 6) << "," << g(a.floor.stderr_si * fu.scale, 3) << "," << g(a.floor.tau_lo_s, 4);
    } else {
      s << ",,,";
    }
    const double bc = classic_value(a, Role::kFlicker);
    s << "," << (std::isfinite(bc) ? g(bc * fu.scale, 6) : std::string()) << ","
      << (std::isfinite(bc) ? g(a.classic.tau_min_s, 4) : std::string());
    s << "," << (a.filter_window.present && !a.filter_window.unresolved ? g(a.filter_window.value, 6) : std::string());
    const ShownUnit tu = shown_unit(a.kind, Role::kBias);
    if (a.tone.present) {
      s << "," << g(a.tone.f_hz, 8) << "," << g(a.tone.amplitude * tu.scale, 6) << "," << g(a.tone.amplitude_stderr * tu.scale, 3)
        << "," << g(a.tone.amplitude_samples * tu.scale, 6);
    } else {
      s << ",,,,";
    }
    s << "," << tu.unit;
    if (a.resonance.present) {
      s << "," << g(a.resonance.f0_hz, 6) << "," << g(a.resonance.q, 4) << "," << g(a.resonance.sigma * tu.scale, 6) << ","
        << g(a.resonance.sigma_stderr * tu.scale, 3);
    } else {
      s << ",,,,";
    }
    s << "," << tu.unit << "\n";
  }
  return s.str();
}

std::string imu_yaml_text(const std::vector<AxisResult>& axes, const OutputContext& ctx) {
  struct Key {
    const char* name;
    SensorKind kind;
    Role role;
    const char* unit;
    const char* meaning;
  };
  const Key keys[] = {
      {"accelerometer_noise_density", SensorKind::kAccelerometer, Role::kWhite, "m/s^2/sqrt(Hz)", "white noise (VRW)"},
      {"accelerometer_random_walk", SensorKind::kAccelerometer, Role::kWalk, "m/s^3/sqrt(Hz)", "bias random walk"},
      {"gyroscope_noise_density", SensorKind::kGyro, Role::kWhite, "rad/s/sqrt(Hz)", "white noise (ARW)"},
      {"gyroscope_random_walk", SensorKind::kGyro, Role::kWalk, "rad/s^2/sqrt(Hz)", "bias random walk (RRW)"},
  };
  std::ostringstream s;
  s << "# Kalibr IMU noise parameters (continuous time, SI), written by driftlab characterise\n";
  s << "# each value: the largest over the axes of the fitted white-noise / random-walk amplitude (misfit axes\n"
    << "# left out unless every axis of the sensor is one)\n";
  for (const Key& k : keys) {
    double best = 0.0;
    std::string from;
    // A misfit axis's numbers are those of the wrong model: used only when every axis of the kind is one.
    const bool all_misfit = std::none_of(axes.begin(), axes.end(), [&](const AxisResult& a) {
      return a.kind == k.kind && a.verdict.verdict != fit::Verdict::kMisfit;
    });
    for (const AxisResult& a : axes) {
      if (a.kind != k.kind || (!all_misfit && a.verdict.verdict == fit::Verdict::kMisfit)) continue;
      const Parameter& p = param(a, k.role);
      double v = p.present && !p.unresolved ? p.value : 0.0;
      std::string why = a.column + (a.verdict.verdict == fit::Verdict::kMisfit ? " (a misfit axis)" : "");
      if (!(v > 0.0)) {
        v = classic_value(a, k.role);
        why = a.column + ", classic read-off (the fit leaves it unresolved)" + (a.classic.rw_bound_only ? ", an upper bound" : "");
      }
      if (std::isfinite(v) && v > best) {
        best = v;
        from = why;
      }
    }
    if (!(best > 0.0)) throw io::InputError(std::string("imu.yaml: no axis gives ") + k.name + " (no " + k.meaning + " found)");
    char line[256];
    std::snprintf(line, sizeof line, "%-28s %.6e  # %s, %s; from %s\n", (std::string(k.name) + ":").c_str(), best, k.unit,
                  k.meaning, from.c_str());
    s << line;
  }
  char line[128];
  std::snprintf(line, sizeof line, "%-28s %.10g  # Hz, the record's sample rate\n", "update_rate:", ctx.rate_hz);
  s << line << "rostopic:                    /imu0  # the IMU topic of your bag (edit)\n";
  return s.str();
}

void write_report(const std::vector<AxisResult>& axes, const std::string& dir) {
  if (!io::make_dirs(dir)) throw io::OutputError("cannot create report directory '" + dir + "'");
  std::ostringstream gp;
  std::vector<std::string> pngs;
  gp << "set datafile commentschars '#'\nset logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\nset grid\n"
     << "set xlabel 'averaging time {/Symbol t} (s)'\nset key bottom left box opaque\n";
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const AxisResult& a = axes[i];
    const ShownUnit u = plot_unit(a);
    const std::string k = std::to_string(i + 1U);
    std::ostringstream d;
    d << "# tau_s adev lo hi (" << u.unit << ", 68.3 % Greenhall-Riley interval)\n";
    for (const AllanPoint& p : a.allan) d << g(p.tau_s, 9) << ' ' << g(p.adev * u.scale, 9) << ' ' << g(p.lo * u.scale, 9) << ' ' << g(p.hi * u.scale, 9) << '\n';
    io::write_file(dir + "/allan_" + k + ".dat", d.str());
    std::ostringstream m;
    m << "# tau_s model_adev (" << u.unit << ")\n";
    const double t0 = a.tau0_s, t1 = a.allan.empty() ? t0 : a.allan.back().tau_s;
    for (int j = 0; j <= 200; ++j) {
      const double t = t0 * std::pow(t1 / t0, j / 200.0);
      const double v = model_adev(a.fit.params, t);
      if (std::isfinite(v) && v > 0.0) m << g(t, 9) << ' ' << g(v * u.scale, 9) << '\n';
    }
    io::write_file(dir + "/model_" + k + ".dat", m.str());
    // The slope lines through the fitted values: -1/2 white (N/sqrt(tau)), 0 the floor (0.664 BI), +1/2 walk
    // (K sqrt(tau/3)); the read-off points on them at 1 s, tau_min and 3 s; the classic read-offs (open).
    const double n = a.white.present ? a.white.value * u.scale : 0.0;
    // The 0 line through the IEEE 952 bias instability (the fitted curve's floor: 0.664 BI = its minimum).
    const double b = a.floor.present ? a.floor.value * u.scale : 0.0;
    const double kk = a.walk.present ? a.walk.value * u.scale : 0.0;
    std::ostringstream pts;
    pts << "# tau value (fitted read-offs)\n1 " << g(n, 9) << "\n" << g(a.floor.present ? a.floor.tau_lo_s : 1.0, 9)
        << ' ' << g(kFlickerFloor * b, 9) << "\n3 " << g(kk, 9) << "\n";
    io::write_file(dir + "/readoff_" + k + ".dat", pts.str());
    std::ostringstream cl;
    cl << "# tau value (classic read-offs: sigma(1 s), sigma_min, the +1/2 line's touch point)\n";
    if (a.classic.have_sigma_1s) cl << "1 " << g(a.classic.sigma_1s * u.scale, 9) << "\n";
    if (a.classic.sigma_min > 0.0) cl << g(a.classic.tau_min_s, 9) << ' ' << g(a.classic.sigma_min * u.scale, 9) << "\n";
    if (a.classic.have_rw) cl << g(a.classic.rw_tau_s, 9) << ' ' << g(a.classic.rw * std::sqrt(a.classic.rw_tau_s / 3.0) * u.scale, 9) << "\n";
    io::write_file(dir + "/classic_" + k + ".dat", cl.str());
    const std::string png = "allan_" + k + ".png";
    pngs.push_back(png);
    const ShownUnit wu = shown_unit(a.kind, Role::kWhite), bu = shown_unit(a.kind, Role::kFlicker), ku = shown_unit(a.kind, Role::kWalk);
    const bool gyro = a.kind == SensorKind::kGyro;
    double lo = HUGE_VAL, hi = 0.0;
    for (const AllanPoint& p : a.allan) {
      lo = std::fmin(lo, std::isfinite(p.lo) ? p.lo : p.adev);
      hi = std::fmax(hi, std::isfinite(p.hi) ? p.hi : p.adev);
    }
    gp << "set terminal pngcairo size 900,620 font 'sans,10'\nset output '" << png << ".part'\n"
       << "set yrange [" << g(lo * u.scale / 3.0, 6) << ":" << g(hi * u.scale * 2.0, 6) << "]\n"
       << "set title '" << gp_text(basename_of(a.source) + " " + a.column + ": " + (gyro ? "ARW " : "VRW ") +
                                   g(a.white.value * wu.scale, 3) + " " + wu.unit + ", BI " + g(a.floor.value * bu.scale, 3) + " " +
                                   bu.unit + ", " + (gyro ? "RRW " : "RW ") + g(a.walk.value * ku.scale, 3) + " " + ku.unit +
                                   (a.tone.present ? ", tone " + g(a.tone.amplitude * shown_unit(a.kind, Role::kBias).scale, 3) +
                                                         " " + shown_unit(a.kind, Role::kBias).unit + " at " + g(a.tone.f_hz, 4) + " Hz"
                                                   : std::string()) +
                                   (a.resonance.present ? ", resonance " + g(a.resonance.sigma * shown_unit(a.kind, Role::kBias).scale, 3) +
                                                              " " + shown_unit(a.kind, Role::kBias).unit + " rms at " +
                                                              g(a.resonance.f0_hz, 4) + " Hz, Q " + g(a.resonance.q, 3)
                                                        : std::string()) +
                                   " - status " + a.verdict.text)
       << "' noenhanced\nset ylabel 'Allan deviation {/Symbol s}({/Symbol t}) (" << u.unit << ")'\n"
       << "N=" << g(n, 9) << "; B=" << g(b, 9) << "; K=" << g(kk, 9) << "\n"
       << "plot 'allan_" << k << ".dat' u 1:2:3:4 w yerrorbars pt 7 ps 0.5 lc rgb 'black' title 'measured, 68 % interval', "
       << "'model_" << k << ".dat' u 1:2 w l lw 2 lc rgb '#c03020' title 'fitted model', "
       << "(N > 0 ? N/sqrt(x) : 1/0) w l dt 2 lc rgb '#2050a0' title '-1/2: N/sqrt(tau)', "
       << "(B > 0 ? 0.664*B : 1/0) w l dt 2 lc rgb '#208040' title '0: 0.664 BI (fitted floor)', "
       << "(K > 0 ? K*sqrt(x/3) : 1/0) w l dt 2 lc rgb '#a06000' title '+1/2: K sqrt(tau/3)', "
       << "'readoff_" << k << ".dat' u 1:($2 > 0 ? $2 : 1/0) w p pt 5 ps 1.3 lc rgb '#c03020' title 'fitted read-offs (1 s, floor, 3 s)', "
       << "'classic_" << k << ".dat' u 1:2 w p pt 6 ps 1.8 lw 2 lc rgb 'black' title 'classic read-offs'\n";
  }
  // All axes in one figure: one panel per sensor kind (the units differ).
  const bool has_g = std::any_of(axes.begin(), axes.end(), [](const AxisResult& a) { return a.kind == SensorKind::kGyro; });
  const bool has_a = std::any_of(axes.begin(), axes.end(), [](const AxisResult& a) { return a.kind == SensorKind::kAccelerometer; });
  gp << "set autoscale y\nset terminal pngcairo size 1000," << (has_g && has_a ? 1100 : 650) << " font 'sans,10'\nset output 'allan_all.png.part'\n"
     << "set multiplot layout " << (has_g && has_a ? 2 : 1) << ",1\nset key outside right top noenhanced\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#7f7f7f"};
  for (const SensorKind kind : {SensorKind::kGyro, SensorKind::kAccelerometer}) {
    std::string plot;
    std::string unit;
    for (std::size_t i = 0; i < axes.size(); ++i) {
      if (axes[i].kind != kind) continue;
      unit = plot_unit(axes[i]).unit;
      const std::string k = std::to_string(i + 1U);
      const char* c = colours[i % 9U];
      const std::string name = gp_text(basename_of(axes[i].source) + " " + axes[i].column);
      plot += (plot.empty() ? "plot " : ", ") + std::string("'allan_") + k + ".dat' u 1:2:3:4 w yerrorbars pt 7 ps 0.4 lc rgb '" + c +
              "' title '" + name + "', 'model_" + k + ".dat' u 1:2 w l lw 1.5 lc rgb '" + c + "' notitle";
    }
    if (plot.empty()) continue;
    gp << "set title '" << (kind == SensorKind::kGyro ? "gyro" : "accelerometer")
       << " axes: Allan deviation (points, 68 % intervals) and the fitted model (lines)'\n"
       << "set ylabel 'Allan deviation {/Symbol s}({/Symbol t}) (" << unit << ")'\n" << plot << "\n";
  }
  gp << "unset multiplot\n";
  pngs.push_back("allan_all.png");
  io::write_file(dir + "/plot.gp", gp.str());
  const std::string err = io::run_gnuplot(dir, "plot.gp", pngs);
  if (!err.empty()) throw io::InputError(err);
}

}  // namespace driftwatch::host
