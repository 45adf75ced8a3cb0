#include "driftlab/fit_run.hpp"

#include <cmath>
#include <cstdio>

#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/usage_error.hpp"
#include "math_constants.hpp"

namespace driftwatch::host {
namespace {

constexpr double kDeg = 180.0 / kPi;

std::string orders_text(unsigned mask) {
  std::string s;
  for (unsigned n = 1; n <= 4U; ++n) {
    if ((mask & (1U << (n - 1U))) != 0U) s += (s.empty() ? "D^" : ",") + std::to_string(n);
  }
  return s;
}

}  // namespace

fit::ComponentSet parse_model(const std::string& m) {
  if (m == "paper") return fit::paper_set();
  if (m == "all") return fit::all_set();
  if (m == "sensor") return fit::sensor_set();
  fit::ComponentSet s;
  for (const std::string& name : io::split_list(m)) {
    model::Component c{};
    if (!model::component_from_name(name.c_str(), c)) {
      std::string known;
      for (const model::ComponentInfo& ci : model::kComponents) known += (known.empty() ? "" : ", ") + std::string(ci.name);
      throw io::UsageError("--model: unknown component '" + name + "' (known: " + known + ")");
    }
    if (!fit::fittable(c)) throw io::UsageError("--model: component '" + name + "' cannot be fitted");
    if (s.has(c)) throw io::UsageError("--model: component '" + name + "' given twice");
    s.add(c);
  }
  return s;
}

std::vector<model::SfPoint> fit_points(const io::SfResult& res, double factor, const std::string& source,
                                       std::size_t& dropped) {
  std::vector<model::SfPoint> pts;
  dropped = 0;
  for (const io::SfEstimate& e : res.estimates) {
    const sf::Readout& r = e.readout;
    if (!r.valid || r.count < 2U || !(r.sf > 0.0)) {
      ++dropped;
      continue;
    }
    model::SfPoint p;
    p.order = r.order;
    p.tau_s = r.tau_s;
    p.sf = r.sf * factor * factor;
    p.m = r.m;
    p.count = r.count;
    p.decimation = e.decimation;
    p.mean = r.mean * factor;  // the fit estimates a1 (signed) from the order-1 means
    p.has_mean = true;
    pts.push_back(p);
  }
  if (pts.size() > fit::kMaxPoints) {
    throw io::InputError(source + ": " + std::to_string(pts.size()) + " estimates, the fit takes at most " +
                         std::to_string(fit::kMaxPoints) + " (use --taus octave or decade)");
  }
  return pts;
}

fit::FitStatus fit_or_throw(const std::vector<model::SfPoint>& pts, const fit::ComponentSet& set,
                            const std::string& source, fit::FitResult& fr, const fit::FitOptions& options) {
  const fit::FitStatus st = fit::fit_sf(pts.data(), pts.size(), set, options, fr);
  const bool usable = st == fit::FitStatus::kOk || st == fit::FitStatus::kNotConverged || st == fit::FitStatus::kSingular;
  if (!usable) {
    std::string msg = source + ": fit: " + fit::to_string(st);
    if (st == fit::FitStatus::kTooFewPoints) {
      msg += " (" + std::to_string(fr.points_used) + " usable estimates, " + std::to_string(fr.points_skipped) +
             " skipped because a chosen component has no stationary D^N at their order; add --orders 2,3 for "
             "bias_instability, rrw, ramp)";
    }
    throw io::InputError(msg);
  }
  return st;
}

FitVerdict verdict_of(const fit::FitResult& fr) {
  FitVerdict v;
  v.verdict = fit::judge(fr);
  char buf[256];
  fit::status_text(fr, v.verdict, buf, sizeof buf);
  v.text = buf;
  v.limit = fit::misfit_limit(fr.chi2_scale, fr.chi2_edof);
  char h[400] = "";
  if (v.verdict == fit::Verdict::kMisfit) {
    if (fr.misfit_points > 0U) {
      std::snprintf(h, sizeof h,
                    "misfit: chi2/dof %.4g above %.3g; %zu estimates beyond %.0f sd at tau %.3g-%.3g s (%s), worst %s at "
                    "tau %.3g s, data %.1f sd %s the model: a component is missing there, try driftlab explain",
                    fr.chi2_dof, v.limit, fr.misfit_points, fit::kMisfitZ, fr.misfit_tau_lo_s, fr.misfit_tau_hi_s,
                    orders_text(fr.misfit_orders).c_str(), orders_text(1U << (fr.worst_order - 1U)).c_str(),
                    fr.worst_tau_s, std::fabs(fr.worst_z), fr.worst_z > 0.0 ? "above" : "below");
    } else {
      std::snprintf(h, sizeof h, "misfit: chi2/dof %.4g above %.3g with no single estimate beyond %.0f sd: a "
                    "systematic bend over many taus, try driftlab explain", fr.chi2_dof, v.limit, fit::kMisfitZ);
    }
  } else if (v.verdict == fit::Verdict::kUnresolved) {
    std::snprintf(h, sizeof h, "unresolved parameters are reported as 0 with an infinite stderr: the data cannot tell "
                  "them from zero at these taus");
  }
  v.hint = h;
  return v;
}

Display ieee_unit(model::Component c, std::size_t k) {
  using model::Component;
  switch (c) {
    case Component::kBias: return {kDeg * 3600.0, "deg/h"};
    case Component::kRamp: return {kDeg * 3600.0 * 3600.0, "deg/h^2"};
    case Component::kPoly: return k == 0 ? Display{kDeg * std::pow(3600.0, 3), "deg/h^3"} : Display{kDeg * std::pow(3600.0, 4), "deg/h^4"};
    case Component::kWhiteAngle: return {kDeg * 3600.0, "arcsec"};
    case Component::kArw: return {kDeg * 60.0, "deg/sqrt(h)"};
    case Component::kGmAngle: return k == 0 ? Display{kDeg, "deg"} : Display{1.0, "1/s"};
    case Component::kGmRate: return k == 0 ? Display{kDeg * 3600.0, "deg/h"} : Display{1.0, "1/s"};
    case Component::kBiasInstability: return {kDeg * 3600.0, "deg/h"};
    case Component::kRrw: return {kDeg * std::pow(3600.0, 1.5), "deg/h/sqrt(h)"};
    case Component::kSinusoid: return k == 0 ? Display{kDeg * 3600.0, "deg/h"} : Display{1.0, "Hz"};
    case Component::kFilteredArw: return k == 0 ? Display{kDeg * 60.0, "deg/sqrt(h)"} : Display{1.0, "1/s"};
    default: return {1.0, ""};
  }
}

}  // namespace driftwatch::host
