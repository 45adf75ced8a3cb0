#include "explain/sf_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace driftwatch::explain {
namespace {

using model::Component;

constexpr double kInf = std::numeric_limits<double>::infinity();
// filtered_arw's window T in samples (tau0): bounds of the fit.
constexpr double kMinFilterTau0 = 0.05;
constexpr double kMaxFilterTau0 = 8.0;

std::size_t idx(Component c) { return static_cast<std::size_t>(c); }

// The fit's model: explain's finite-record expectation (FitOptions::model).
double expected_eval(const void* context, const model::Params& params, unsigned order, double tau_s) {
  return expected_sf(params, order, tau_s, *static_cast<const RecordShape*>(context));
}

}  // namespace

double ModelFit::bic() const {
  return chi2 + static_cast<double>(free_params) * std::log(static_cast<double>(std::max<std::size_t>(points, 1)));
}

std::size_t free_param_count(Component c) {
  switch (c) {
    case Component::kGmAngle:
    case Component::kGmRate:
    case Component::kSinusoid:
    case Component::kFilteredArw: return 2;
    case Component::kResonance: return 3;
    default: return 1;
  }
}

std::string component_list(const std::vector<Component>& cs) {
  std::string s;
  for (Component c : cs) {
    if (!s.empty()) s += " + ";
    s += model::info(c).name;
  }
  return s;
}

std::vector<double> residuals(const model::Params& params, const FitData& data) {
  const std::vector<SfPoint>& pts = *data.points;
  std::vector<double> r(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double e = expected_sf(params, pts[i].order, pts[i].tau_s, data.shape);
    const double b = data.bias_ln.empty() ? 0.0 : data.bias_ln[i];
    const double le = e > 0.0 ? std::log(e) : -700.0;
    r[i] = (le + b - std::log(pts[i].sf)) / data.sd_ln[i];
  }
  return r;
}

double chi2_of(const model::Params& params, const FitData& data) {
  double s = 0.0;
  for (double v : residuals(params, data)) s += v * v;
  return std::isfinite(s) ? s : kInf;
}

ModelFit fit_model(const std::vector<Component>& cs, const FitData& data, const model::Params& fixed,
                   const model::Params* start, const FitBounds* bounds) {
  ModelFit out;
  out.components = cs;
  const std::vector<SfPoint>& pts = *data.points;
  out.points = pts.size();
  for (Component c : cs) out.free_params += free_param_count(c);
  if (out.points <= out.free_params || cs.empty()) return out;

  // The points carry no EDF information: their weights are the band's (ln_sd, ln_bias).
  std::vector<model::SfPoint> mp(pts.size());
  double tau_max = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    mp[i].order = pts[i].order;
    mp[i].tau_s = pts[i].tau_s;
    mp[i].sf = pts[i].sf;
    tau_max = std::max(tau_max, pts[i].tau_s);
  }
  fit::ComponentSet set;
  for (Component c : cs) set.add(c);
  fit::FitOptions o;
  o.max_iterations = 60;
  o.tolerance = 1e-9;
  o.model = {&expected_eval, &data.shape};
  o.ln_sd = data.sd_ln.data();
  if (!data.bias_ln.empty()) o.ln_bias = data.bias_ln.data();
  // Held parameters: bias_step.at always; any other parameter of `fixed` that is non-zero (bias_step's size,
  // sinusoid f), for the components of this model.
  for (Component c : cs) {
    if (!fixed.has(c) && c != Component::kBiasStep) continue;
    for (std::size_t k = 0; k < model::info(c).param_count; ++k) {
      const double v = std::fabs(fixed.get(c, k));
      if (v > 0.0 || (c == Component::kBiasStep && k == 1U)) {
        o.fixed[idx(c)][k] = true;
        o.fixed_value[idx(c)][k] = v;
      }
    }
  }
  for (Component c : {Component::kGmAngle, Component::kGmRate}) {
    o.lower[idx(c)][1] = 1.0 / (8.0 * tau_max);
    o.upper[idx(c)][1] = kMaxRateTau0 / data.shape.tau0_s;
  }
  // The output filter's window T = 1 / inv_T within kMinFilterTau0..kMaxFilterTau0 samples: a moving
  // average over more samples than that is no longer a sensor's output filter but a correlated rate
  // (gm_rate), and below it the filter is invisible (inv_T at its upper bound: plain arw, unresolved).
  o.lower[idx(Component::kFilteredArw)][1] = 1.0 / (kMaxFilterTau0 * data.shape.tau0_s);
  o.upper[idx(Component::kFilteredArw)][1] = 1.0 / (kMinFilterTau0 * data.shape.tau0_s);
  o.lower[idx(Component::kSinusoid)][1] = 0.5 / data.shape.duration_s;
  o.upper[idx(Component::kSinusoid)][1] = 0.5 / data.shape.tau0_s;
  if (bounds != nullptr) {
    for (Component c : cs) {
      for (std::size_t k = 0; k < model::info(c).param_count; ++k) {
        if (bounds->lower.get(c, k) > 0.0) o.lower[idx(c)][k] = bounds->lower.get(c, k);
        if (bounds->upper.get(c, k) > 0.0) o.upper[idx(c)][k] = bounds->upper.get(c, k);
      }
    }
  }
  o.prior = start;
  o.grid_starts = 4;
  // LM steps limited to a factor e^3 per parameter: an unlimited step from a grid start can pin an amplitude at
  // its lower bound while its time constant is still moving (ADIS16405 imu3 z, tests/explain).
  o.max_step = 3.0;
  fit::FitResult r;
  out.status = fit::fit_sf(mp.data(), mp.size(), set, o, r);
  // Not converged within the iteration limit or a singular normal matrix still leave a usable best fit (chi2
  // decides between models); every other status is a misuse or a data problem.
  const bool usable_status = out.status == fit::FitStatus::kOk || out.status == fit::FitStatus::kNotConverged ||
                             out.status == fit::FitStatus::kSingular;
  if (!usable_status || !std::isfinite(r.chi2)) return out;
  out.ok = true;
  out.chi2 = r.chi2;
  out.params = r.params;
  const double scale = std::sqrt(std::max(1.0, out.chi2_dof()));
  for (Component c : cs) {
    out.stderr_si.present[idx(c)] = true;
    for (std::size_t k = 0; k < model::kMaxParams; ++k) out.stderr_si.value[idx(c)][k] = r.stderr_si[idx(c)][k] * scale;
  }
  return out;
}

}  // namespace driftwatch::explain
