// Levenberg-Marquardt on the fit's problem (problem.hpp): Marquardt's diagonal scaling (J^T W J + lambda diag),
// parameters pinned at their lower bound with the gradient pushing down leave the problem, optional step limit
// (FitOptions::max_step). Internal to core/fit.
#pragma once

#include <cmath>

#include "fit/problem.hpp"

namespace driftwatch::fit::detail {

struct LmOutcome {
  double chi2 = HUGE_VAL;
  unsigned iterations = 0;
  bool converged = false;
};

// From theta (in; out: the last accepted point) for at most max_iter iterations; converged when the relative
// chi2 decrease is below tol with a step below 1e-4 in every ln p, or when no step decreases chi2 and the
// Gauss-Newton decrease is negligible.
LmOutcome levenberg_marquardt(Workspace& w, Vec& theta, unsigned max_iter, double tol);

}  // namespace driftwatch::fit::detail
