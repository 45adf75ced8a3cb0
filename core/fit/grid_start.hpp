// The start search on a grid of the time constants (FitOptions::grid_starts; fit.hpp): for each grid point of
// the shape parameters the amplitudes by NNLS on the weighted relative residuals (nnls.hpp), then
// Levenberg-Marquardt from the best (distinct) grid points. Internal to core/fit.
#pragma once

#include "fit/levenberg_marquardt.hpp"
#include "fit/problem.hpp"

namespace driftwatch::fit::detail {

constexpr unsigned kSinusoidGridStarts = 2;  // LM runs from the grid's best points when a sinusoid is fitted

// theta: in, the start with the held values; out, the best fit. Bounds of the best run are left in w.
LmOutcome grid_search_fit(Workspace& w, Vec& theta, double rate_lo, double rate_hi, double tau_min, double tau_max);

}  // namespace driftwatch::fit::detail
