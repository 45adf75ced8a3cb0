#include "explain/report.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "io/gnuplot.hpp"
#include "io/output_file.hpp"

namespace driftwatch::explain {
namespace {

using model::Component;
using nlohmann::json;

std::string g(double v, int digits = 3) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// The filtered_arw vs gm_rate decision (explain.hpp, FilterVsGm); {"tested": false} when they did not compete.
json filter_json(const FilterVsGm& f) {
  if (!f.tested) return {{"tested", false}};
  return {{"tested", true},
          {"winner", model::info(f.winner).name},
          {"first_octaves_tau_max_s", f.first_octaves_tau_s},
          {"points", f.points},
          {"chi2_first_octaves_filtered_arw", f.chi2_first_filter},
          {"chi2_first_octaves_gm_rate", f.chi2_first_gm},
          {"delta_chi2", f.chi2_first_gm - f.chi2_first_filter},
          {"delta_bic_filtered_arw", f.delta_bic_filter},
          {"delta_bic_gm_rate", f.delta_bic_gm},
          {"gm_rate_beta", f.gm_beta},
          {"filter_window_s", f.filter_window_s}};
}

// The resonance vs sinusoid decision (explain.hpp, ResonanceVsTone) and the Welch band it started from.
json resonance_json(const ResonanceVsTone& t, const SpectralBand& b) {
  json band = {{"found", b.found}};
  if (b.found)
    band = {{"found", true},           {"f_hz", b.f_hz},           {"peak_to_baseline", b.peak_to_baseline},
            {"fwhm_hz", b.fwhm_hz},    {"fwhm_lorentz_hz", b.fwhm_lorentz_hz}, {"resolution_hz", b.resolution_hz},
            {"excess_rms", b.excess_rms}};
  json j = {{"tested", t.tested}, {"band", band}};
  if (t.tested) {
    j["winner"] = model::info(t.winner).name;
    j["delta_bic_resonance"] = t.delta_bic_resonance;
    j["delta_bic_sinusoid"] = t.delta_bic_sinusoid;
    j["width_hz"] = t.width_hz;
    j["q"] = t.q;
  }
  return j;
}

json gm_angle_review_json(const std::vector<GmAngleReview>& rs) {
  json a = json::array();
  for (const GmAngleReview& r : rs)
    a.push_back({{"after_cause", r.after_cause},
                 {"dropped", r.dropped},
                 {"chi2_with", r.chi2_with},
                 {"chi2_without", r.chi2_without},
                 {"delta_bic_removal", r.delta_bic},
                 {"alpha", r.alpha_per_s},
                 {"tau_max_s", r.tau_max_s},
                 {"white_share", r.white_share},
                 {"white_n_with", r.white_n_with},
                 {"white_n_without", r.white_n_without},
                 {"evidence", r.evidence}});
  return a;
}

json params_json(const model::Params& p, const std::vector<Component>& cs, bool units) {
  json j = json::object();
  for (Component c : cs) {
    const model::ComponentInfo& ci = model::info(c);
    json q = json::object();
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      const double v = p.get(c, k);
      if (units) {
        q[ci.params[k].name] = ci.params[k].unit;
      } else {
        q[ci.params[k].name] = std::isfinite(v) ? json(v) : json(nullptr);
      }
    }
    j[ci.name] = q;
  }
  return j;
}

json names(const std::vector<Component>& cs) {
  json a = json::array();
  for (Component c : cs) a.push_back(model::info(c).name);
  return a;
}

json misfit_json(const std::vector<Misfit>& mf) {
  json a = json::array();
  for (const Misfit& m : mf)
    a.push_back({{"order", m.order},
                 {"tau_s", {m.tau_lo_s, m.tau_hi_s}},
                 {"direction", m.above ? "above" : "below"},
                 {"factor", m.factor},
                 {"points", m.points},
                 {"max_abs_z", m.max_abs_z}});
  return a;
}

json model_json(const ModelView& v) {
  return {{"components", names(v.fit.components)},
          {"params", params_json(v.fit.params, v.fit.components, false)},
          {"stderr", params_json(v.fit.stderr_si, v.fit.components, false)},
          {"units", params_json(v.fit.params, v.fit.components, true)},
          {"status", v.status},
          {"chi2_dof", v.chi2_dof},
          {"chi2_dof_limit", std::isfinite(v.chi2_dof_limit) ? json(v.chi2_dof_limit) : json(nullptr)},
          {"chi2_effective_dof", v.chi2_edof},
          {"chi2", v.fit.chi2},
          {"points", v.fit.points},
          {"free_params", v.fit.free_params}};
}

std::string h_text(const LoopSpec& l) {
  return "H(s) = s^2 / (s^2 + 2 zeta wn s + wn^2), wn = 2 pi " + g(l.natural_hz) + " Hz, zeta = " + g(l.zeta);
}


std::string param_text(Component c, const double* p, const double* se) {
  const model::ComponentInfo& ci = model::info(c);
  std::string s;
  for (std::size_t k = 0; k < ci.param_count; ++k) {
    if (!s.empty()) s += ", ";
    s += std::string(ci.params[k].name) + " = " + g(p[k]);
    if (se != nullptr && se[k] > 0.0 && std::isfinite(se[k])) s += " ± " + g(se[k], 2);
    s += " " + std::string(ci.params[k].unit);
    // core/fit's `unresolved`: the data cannot tell the parameter from zero (amplitudes are then reported as 0).
    if (se != nullptr && !std::isfinite(se[k])) s += " (unresolved)";
  }
  return s;
}

std::string model_table(const ModelView& v) {
  std::string s = "| component | parameters (SI, ± 1 standard error) |\n|---|---|\n";
  for (Component c : v.fit.components) {
    double p[model::kMaxParams], se[model::kMaxParams];
    for (std::size_t k = 0; k < model::kMaxParams; ++k) {
      p[k] = v.fit.params.get(c, k);
      se[k] = v.fit.stderr_si.get(c, k);
    }
    s += std::string("| ") + model::info(c).name + " | " + param_text(c, p, se) + " |\n";
  }
  s += "\nchi2/dof = " + g(v.chi2_dof) + " (" + std::to_string(v.fit.points) + " points, " +
       std::to_string(v.fit.free_params) + " free parameters; with this model's own Monte Carlo band)\n";
  return s;
}

std::string misfit_table(const std::vector<Misfit>& mf) {
  if (mf.empty()) return "No point leaves the band.\n";
  std::string s = "| order | tau range (s) | direction | factor (measured / band center) | points | max abs z |\n|---|---|---|---|---|---|\n";
  for (const Misfit& m : mf)
    s += "| " + std::to_string(m.order) + " | " + g(m.tau_lo_s) + " – " + g(m.tau_hi_s) + " | " +
         (m.above ? "above" : "below") + " | " + g(m.factor) + " | " + std::to_string(m.points) + " | " + g(m.max_abs_z) + " |\n";
  return s;
}

}  // namespace

json to_json(const ExplainResult& r, const ExplainOptions& o, const ReportContext& ctx) {
  json j;
  j["baseline"] = model_json(r.baseline);
  j["baseline"]["record"] = {{"input", ctx.input},
                             {"column", ctx.column},
                             {"samples", r.meas.samples},
                             {"tau0_s", r.meas.tau0_s},
                             {"mean_rate_rad_s", r.rate_mean_rad_s},
                             {"monte_carlo_runs", o.mc_runs},
                             {"band_z", o.z_band},
                             {"sd_floor_ln", o.sd_floor}};
  j["misfit"] = misfit_json(r.baseline.misfit);
  json causes = json::array();
  for (const Cause& c : r.causes) {
    const model::ComponentInfo& ci = model::info(c.component);
    json p = json::object(), se = json::object();
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      p[ci.params[k].name] = c.params[k];
      se[ci.params[k].name] = std::isfinite(c.stderr_si[k]) ? json(c.stderr_si[k]) : json(nullptr);
    }
    causes.push_back({{"component", ci.name}, {"params", p}, {"stderr", se}, {"evidence", c.evidence}, {"delta_bic", c.delta_bic}});
  }
  j["causes"] = causes;
  j["extended"] = model_json(r.extended);
  j["extended"]["misfit"] = misfit_json(r.extended.misfit);
  json cands = json::array();
  for (const Candidate& c : r.candidates)
    cands.push_back({{"component", model::info(c.component).name}, {"ok", c.ok}, {"chi2", c.chi2}, {"delta_bic", c.delta_bic}});
  const LoopView& l = r.gain.loop;
  j["gain"] = {{"holdout_error_baseline", r.gain.holdout_baseline},
               {"holdout_error_extended", r.gain.holdout_extended},
               {"holdout_first_to_second", {{"baseline", r.gain.holdout_first_to_second_baseline},
                                            {"extended", r.gain.holdout_first_to_second_extended}}},
               {"holdout_metric", "mean over points of ((ln D - ln E - b) / sd)^2, two-fold (fit one half, predict the other)"},
               {"aic_delta", r.gain.aic_delta},
               {"bic_delta", r.gain.bic_delta},
               {"candidates", cands},
               {"filter_vs_gm_rate", filter_json(r.filter_vs_gm)},
               {"resonance_vs_sinusoid", resonance_json(r.resonance_vs_tone, r.resonance_band)},
               {"gm_angle_review", gm_angle_review_json(r.gm_angle_review)},
               {"loop",
                {{"h", h_text(l.spec)},
                 {"natural_hz", l.spec.natural_hz},
                 {"zeta", l.spec.zeta},
                 {"measured_rms_rad", std::sqrt(l.measured_ms_rad2)},
                 {"baseline_rms_rad", std::sqrt(l.baseline.ms_rad2())},
                 {"extended_rms_rad", std::sqrt(l.extended.ms_rad2())},
                 {"baseline_error_ratio", std::sqrt(l.baseline.ms_rad2() / l.measured_ms_rad2)},
                 {"extended_error_ratio", std::sqrt(l.extended.ms_rad2() / l.measured_ms_rad2)}}}};
  return j;
}

std::string write_report(const ExplainResult& r, const ExplainOptions& o, const ReportContext& ctx, const std::string& dir) {
  if (!io::make_dirs(dir)) return "cannot create report directory '" + dir + "'";
  // Data files, one per order.
  for (unsigned n = 1; n <= kOrders; ++n) {
    std::ostringstream f;
    f << "# tau_s D_meas ci_lo ci_hi base_center base_lo base_hi ext_center ext_lo ext_hi (rad^2)\n";
    for (std::size_t i = 0; i < r.meas.points.size(); ++i) {
      const SfPoint& p = r.meas.points[i];
      if (p.order != n) continue;
      const double bc = r.baseline.center_ln[i], bs = r.baseline.sd_ln[i];
      const double ec = r.extended.center_ln[i], es = r.extended.sd_ln[i];
      f << g(p.tau_s, 9) << ' ' << g(p.sf, 9) << ' ' << g(std::exp(r.meas_ci_lo_ln[i]), 9) << ' '
        << g(std::exp(r.meas_ci_hi_ln[i]), 9) << ' ' << g(std::exp(bc), 9) << ' ' << g(std::exp(bc - o.z_band * bs), 9) << ' '
        << g(std::exp(bc + o.z_band * bs), 9) << ' ' << g(std::exp(ec), 9) << ' ' << g(std::exp(ec - o.z_band * es), 9) << ' '
        << g(std::exp(ec + o.z_band * es), 9) << '\n';
    }
    io::write_file(dir + "/sf_order" + std::to_string(n) + ".dat", f.str());
  }
  const LoopView& l = r.gain.loop;
  {
    std::ostringstream f;
    f << "# label rms_rad\n";
    f << "0 measured " << g(std::sqrt(l.measured_ms_rad2), 9) << '\n';
    f << "1 baseline " << g(std::sqrt(l.baseline.ms_rad2()), 9) << '\n';
    f << "2 extended " << g(std::sqrt(l.extended.ms_rad2()), 9) << '\n';
    io::write_file(dir + "/loop.dat", f.str());
  }
  const std::string title = ctx.input + " " + ctx.column;
  {
    std::ostringstream f;
    f << "set terminal pngcairo size 900,800 font 'sans,10'\nset datafile commentschars '#'\n";
    for (unsigned n = 1; n <= kOrders; ++n) {
      const std::string dat = "'sf_order" + std::to_string(n) + ".dat'";
      f << "set output 'sf_order" << n << ".png'\nset multiplot layout 2,1 title '" << title << " - D^" << n << "(tau)' noenhanced\n"
        << "set logscale xy\nset format y '10^{%L}'\nset format x '10^{%L}'\nset grid\nset key top left\n"
        << "set lmargin 12\nset ylabel 'D^" << n << " (rad^2)'\nunset xlabel\nset size 1,0.62\nset origin 0,0.36\n"
        << "plot " << dat << " u 1:6:7 w filledcurves lc rgb '#c8d8f0' title 'baseline band (z = " << g(o.z_band) << ")', "
        << dat << " u 1:5 w l lw 2 lc rgb '#2050a0' title 'baseline', "
        << dat << " u 1:8 w l lw 2 dt 2 lc rgb '#c03020' title 'extended', "
        << dat << " u 1:2:3:4 w yerrorbars pt 7 ps 0.6 lc rgb 'black' title 'measured (68 % CI)'\n"
        << "set size 1,0.36\nset origin 0,0\nunset logscale y\nset logscale y\nset format y '%g'\nset xlabel 'tau (s)'\n"
        << "set ylabel 'ratio to baseline'\nset key off\n"
        << "plot " << dat << " u 1:($6/$5):($7/$5) w filledcurves lc rgb '#c8d8f0', "
        << dat << " u 1:($8/$5) w l lw 2 dt 2 lc rgb '#c03020', "
        << dat << " u 1:($2/$5):($3/$5):($4/$5) w yerrorbars pt 7 ps 0.6 lc rgb 'black', 1 w l lc rgb '#2050a0'\n"
        << "unset multiplot\n";
    }
    f << "reset\nset terminal pngcairo size 700,450 font 'sans,10'\nset output 'loop.png'\n"
      << "set title 'loop error rms: " << h_text(l.spec) << "' noenhanced\nset style fill solid 0.6\nset boxwidth 0.6\n"
      << "set ylabel 'rms output error (rad)'\nset yrange [0:*]\nset grid y\n"
      << "plot 'loop.dat' u 1:3:xtic(2) w boxes lc rgb '#2050a0' notitle\n";
    io::write_file(dir + "/plot.gp", f.str());
  }
  std::string plot_note;
  const std::string cmd = "cd '" + dir + "' && gnuplot plot.gp 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) plot_note = "\n**gnuplot failed or is missing: the PNG plots were not made** (data and plot.gp are here).\n";

  std::ostringstream md;
  md << "# driftlab explain: " << title << "\n\n";
  md << "Command: `" << ctx.command << "`\n\n";
  md << "Record: " << r.meas.samples << " samples, tau0 = " << g(r.meas.tau0_s) << " s (T = "
     << g(static_cast<double>(r.meas.samples) * r.meas.tau0_s) << " s), input unit " << ctx.input_unit
     << ", mean rate " << g(r.rate_mean_rad_s) << " rad/s. Structure functions D^N(tau), N = 1..3, on a half-octave tau ladder; "
     << "bands from " << o.mc_runs << " Monte Carlo runs of the fitted model (same length, rate and LSB), z = " << g(o.z_band)
     << ", sd floor " << g(o.sd_floor) << " in ln D.\n" << plot_note << "\n";
  md << "## Baseline: " << component_list(r.baseline.fit.components) << "\n\n" << model_table(r.baseline) << "\n";
  md << "## What the baseline gets wrong\n\n" << misfit_table(r.baseline.misfit) << "\n";
  md << "## Cause\n\n";
  if (r.causes.empty()) {
    md << (r.baseline.misfit.empty() ? "The baseline suffices: the measurement stays inside its band, no cause is named.\n"
                                     : "No added component explains the misfit well enough (see the candidates below); no cause is named.\n");
  } else {
    for (const Cause& c : r.causes)
      md << "- **" << model::info(c.component).name << "** (" << param_text(c.component, c.params, c.stderr_si)
         << "; BIC lower by " << g(c.delta_bic) << "): " << c.evidence << ".\n";
  }
  md << "\nCompeting explanations (each added alone to the baseline; dBIC > 0 is better than the baseline):\n\n| candidate | chi2 | dBIC |\n|---|---|---|\n";
  for (const Candidate& c : r.candidates)
    md << "| " << model::info(c.component).name << " | " << (c.ok ? g(c.chi2, 4) : "fit failed") << " | " << (c.ok ? g(c.delta_bic, 4) : "") << " |\n";
  if (r.filter_vs_gm.tested) {
    const FilterVsGm& f = r.filter_vs_gm;
    md << "\nOutput filter vs gm_rate at its beta cap, chi2 over the first octaves (tau <= " << g(f.first_octaves_tau_s)
       << " s, " << f.points << " points):\n\n| candidate | chi2, first octaves | dBIC | shape |\n|---|---|---|---|\n"
       << "| filtered_arw | " << g(f.chi2_first_filter, 4) << " | " << g(f.delta_bic_filter, 4) << " | T = "
       << g(f.filter_window_s) << " s |\n| gm_rate | " << g(f.chi2_first_gm, 4) << " | " << g(f.delta_bic_gm, 4)
       << " | beta = " << g(f.gm_beta) << " 1/s |\n\nNamed: " << model::info(f.winner).name << " (delta chi2 "
       << g(std::fabs(f.chi2_first_gm - f.chi2_first_filter), 4) << ").\n";
  }
  md << "\nDecisions: ";
  for (const std::string& s : r.notes) md << s << "; ";
  md << "\n\n## Extended model: " << component_list(r.extended.fit.components) << "\n\n" << model_table(r.extended)
     << "\nRemaining misfit of the extended model:\n\n" << misfit_table(r.extended.misfit) << "\n";
  md << "## Gain\n\n| measure | baseline | extended |\n|---|---|---|\n";
  md << "| hold-out error, two-fold (mean squared z of the other half's ln D) | " << g(r.gain.holdout_baseline) << " | "
     << g(r.gain.holdout_extended) << " |\n";
  md << "| hold-out error, first half -> second half | " << g(r.gain.holdout_first_to_second_baseline) << " | "
     << g(r.gain.holdout_first_to_second_extended) << " |\n";
  md << "| loop output rms (rad), measured " << g(std::sqrt(l.measured_ms_rad2)) << " | " << g(std::sqrt(l.baseline.ms_rad2()))
     << " | " << g(std::sqrt(l.extended.ms_rad2())) << " |\n\n";
  md << "AIC(extended) - AIC(baseline) = " << g(r.gain.aic_delta, 4) << ", BIC difference " << g(r.gain.bic_delta, 4)
     << " (negative: the extension pays for its parameters).\n\n";
  md << "Loop: " << h_text(l.spec) << ", driven by the measured drift angle (Tustin at tau0); predictions by Eq. 20-21 "
     << "from each model's rate PSD.\n\n";
  md << "## Plots\n\n";
  for (unsigned n = 1; n <= kOrders; ++n) md << "![D^" << n << "](sf_order" << n << ".png)\n\n";
  md << "![loop](loop.png)\n";
  io::write_file(dir + "/README.md", md.str());
  return "";
}

}  // namespace driftwatch::explain
