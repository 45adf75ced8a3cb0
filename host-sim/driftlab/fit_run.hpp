// The steps of fitting a recorded column that driftlab fit and driftlab characterise share: the model set
// from --model, the structure-function estimates as fit points (SI), the core fit with its input errors, the
// verdict with its one-line hint (fit/verdict.hpp, docs/model.md "Verdict") and the IEEE Std 952 display
// unit of each gyro parameter. Host code: std::string, std::vector, exceptions (UsageError, InputError).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fit/fit.hpp"
#include "fit/verdict.hpp"
#include "io/sf_batch.hpp"
#include "model/components.hpp"
#include "model/sf_point.hpp"

namespace driftwatch::host {

// "paper", "all", "sensor" or a comma-separated list of component names. Throws UsageError naming --model.
fit::ComponentSet parse_model(const std::string& text);

// The valid estimates of `res` (count >= 2, sf > 0) as fit points in SI: sf * factor^2, mean * factor, with
// (m, count, decimation) for the fit's EDF and correlations. `factor`: input unit -> SI. `dropped` counts
// the rest. Throws InputError (`source` named) beyond fit::kMaxPoints.
std::vector<model::SfPoint> fit_points(const io::SfResult& res, double factor, const std::string& source,
                                       std::size_t& dropped);

// fit::fit_sf on `points`; returns its status when it is a fit (kOk, kNotConverged, kSingular), else throws
// InputError ("SOURCE: fit: STATUS", with the orders to add when too few points are usable).
fit::FitStatus fit_or_throw(const std::vector<model::SfPoint>& points, const fit::ComponentSet& set,
                            const std::string& source, fit::FitResult& out, const fit::FitOptions& options = {});

// The verdict of a fit with its status text ("unresolved:rrw", ...), the misfit limit and a one-line hint
// (which taus miss and what to try; empty for ok).
struct FitVerdict {
  fit::Verdict verdict = fit::Verdict::kOk;
  std::string text;
  double limit = 0.0;
  std::string hint;
};
FitVerdict verdict_of(const fit::FitResult& fr);

// IEEE Std 952 display unit of a gyro parameter (component c, parameter k): the factor from SI and its name.
struct Display {
  double scale;
  const char* unit;
};
Display ieee_unit(model::Component c, std::size_t k);

}  // namespace driftwatch::host
