// The verdict on a fit: one status from a documented set, so that no fitted number leaves a tool without
// saying whether it can be used. driftlab fit, explain and characterise print it (docs/model.md, "Verdict").
//
//   ok               chi2/dof within what the fitted model allows, converged, every parameter resolved
//   misfit           chi2/dof above misfit_limit(): the model does not describe these data, so its parameters
//                    are those of the wrong model (FitResult::misfit_* says which taus miss)
//   not_converged    iteration or damping limit reached with a non-zero gradient
//   not_separable    J^T W J singular at the solution: the data cannot separate the parameters
//   unresolved:<p>   a parameter the data cannot tell from zero (reported as 0, infinite stderr); <p> names
//                    it (`component`, or `component.param` for two-parameter components), comma-separated
// Precedence: the first that applies in that order (a misfit hides the rest: with the wrong model, whether
// it converged or resolves a parameter says nothing about the sensor).
//
// The limit. The fit's chi2 = sum_i r_i^2 / var_i over correlated estimates (overlapping increments, all
// orders from the same points) is not chi2(dof). With Sigma the estimates' covariance of ln D under the
// fitted model (the sandwich's), Satterthwaite's two-moment match gives chi2 ~ g chi2(h) with
// g h = scale dof, h = edof (FitResult::chi2_scale, chi2_edof), so a correct model has chi2/dof above
//     limit = scale * chi2_quantile(1 - kMisfitP, edof) / edof
// in a fraction kMisfitP = 1e-3 of records. Without the correlations (no (m, count) on the points, singular
// normal matrix, a caller's model) scale = 1 and edof = dof: the estimates taken as independent, a stricter
// limit than the correlated one (documented where a tool uses it).
// Cost: one chi-square quantile (core/stats; the Wilson-Hilferty approximation A&S 26.4.17, relative error
// ~1e-3 at edof >= 3, when core/stats is not built). No heap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fit/fit.hpp"

namespace driftwatch::fit {

inline constexpr double kMisfitP = 1e-3;

enum class Verdict : std::uint8_t { kOk = 0, kMisfit, kNotConverged, kNotSeparable, kUnresolved };

// "ok", "misfit", "not_converged", "not_separable", "unresolved".
const char* to_string(Verdict v);

// The chi2/dof above which a fit is a misfit (see above); +inf for edof <= 0 or invalid scale.
double misfit_limit(double scale, double edof);

// The verdict from its parts: the fit's status (kOk, kNotConverged or kSingular; anything else is not a fit
// and gives kNotConverged), chi2/dof, the limit and whether a parameter is unresolved.
Verdict judge(FitStatus status, double chi2_dof, double limit, bool any_unresolved);

// The verdict of a core fit, with misfit_limit(r.chi2_scale, r.chi2_edof).
Verdict judge(const FitResult& r);

// The status text: to_string(v), and for kUnresolved "unresolved:" and the unresolved parameters of the
// components present in r.params. Writes at most `capacity` bytes including the NUL (truncated if needed);
// returns the length it needed (snprintf semantics).
std::size_t status_text(const FitResult& r, Verdict v, char* buf, std::size_t capacity);

}  // namespace driftwatch::fit
