// The fit's verdict (fit/verdict.hpp): the misfit limit against published chi-square quantiles, the
// precedence of the statuses, and on exact model values: a model lacking a component the data carry is a
// misfit located at the taus where that component shows, the complete model is ok, a component absent from
// the data is named unresolved.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "fit/fit.hpp"
#include "fit/verdict.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

namespace {
// Exact D^N on an octave ladder, EDF 200 per point (ln D_hat sd ~0.1, so a 10 % model error is 1 sd).
std::size_t exact_points(const model::Params& truth, model::SfPoint* pts) {
  std::size_t n = 0;
  for (unsigned order = 2; order <= 3; ++order) {
    for (double tau = 1.0; tau <= 4096.0; tau *= 2.0) {
      const model::SfValue v = model::model_sf(truth, order, tau);
      REQUIRE(v.ok());
      pts[n].order = order;
      pts[n].tau_s = tau;
      pts[n].sf = v.value;
      pts[n].edf = 200.0;
      ++n;
    }
  }
  return n;
}
}  // namespace

TEST_CASE("the misfit limit is the chi-square 0.999 quantile per effective dof, times the scale") {
  // Published quantiles (e.g. NIST/SEMATECH e-Handbook, Table 1.3.6.7.4): chi2_0.999(1) = 10.828,
  // chi2_0.999(10) = 29.588, chi2_0.999(50) = 86.661.
  CHECK(fit::misfit_limit(1.0, 1.0) == Approx(10.828).epsilon(2e-4));
  CHECK(fit::misfit_limit(1.0, 10.0) == Approx(2.9588).epsilon(2e-4));
  CHECK(fit::misfit_limit(1.0, 50.0) == Approx(86.661 / 50.0).epsilon(2e-4));
  CHECK(fit::misfit_limit(2.0, 10.0) == Approx(2.0 * 2.9588).epsilon(2e-4));
  CHECK(std::isinf(fit::misfit_limit(1.0, 0.0)));
  CHECK(std::isinf(fit::misfit_limit(0.0, 10.0)));
}

TEST_CASE("a misfit outranks every other status; unresolved only when all else is fine") {
  using fit::FitStatus;
  using fit::Verdict;
  CHECK(fit::judge(FitStatus::kOk, 1.0, 2.0, false) == Verdict::kOk);
  CHECK(fit::judge(FitStatus::kOk, 2.5, 2.0, false) == Verdict::kMisfit);
  CHECK(fit::judge(FitStatus::kSingular, 2.5, 2.0, true) == Verdict::kMisfit);
  CHECK(fit::judge(FitStatus::kNotConverged, 2.5, 2.0, false) == Verdict::kMisfit);
  CHECK(fit::judge(FitStatus::kSingular, 1.0, 2.0, true) == Verdict::kNotSeparable);
  CHECK(fit::judge(FitStatus::kNotConverged, 1.0, 2.0, true) == Verdict::kNotConverged);
  CHECK(fit::judge(FitStatus::kOk, 1.0, 2.0, true) == Verdict::kUnresolved);
  CHECK(std::string(fit::to_string(Verdict::kMisfit)) == "misfit");
  CHECK(std::string(fit::to_string(Verdict::kNotSeparable)) == "not_separable");
}

TEST_CASE("a model lacking the data's rate random walk is a misfit at the long taus; the full model is ok") {
  model::Params truth;
  truth.set(Component::kArw, 1e-4);
  truth.set(Component::kRrw, 1e-7);  // crosses arw at tau ~ sqrt(3) N / K ~ 1700 s in D^2
  model::SfPoint pts[64];
  const std::size_t n = exact_points(truth, pts);

  fit::ComponentSet arw_only;
  arw_only.add(Component::kArw);
  fit::FitResult r;
  REQUIRE(fit::fit_sf(pts, n, arw_only, {}, r) == fit::FitStatus::kOk);
  CAPTURE(r.chi2_dof, r.chi2_edof, r.misfit_points);
  CHECK(r.chi2_edof == Approx(static_cast<double>(r.dof)));  // no (m, count): estimates taken as independent
  CHECK(fit::judge(r) == fit::Verdict::kMisfit);
  REQUIRE(r.misfit_points > 0U);
  CHECK(r.misfit_tau_hi_s == Approx(4096.0));
  CHECK(r.worst_z > 0.0);  // the data above the model
  CHECK(r.worst_tau_s >= 1024.0);

  fit::ComponentSet both = arw_only;
  both.add(Component::kRrw);
  fit::FitResult ok;
  REQUIRE(fit::fit_sf(pts, n, both, {}, ok) == fit::FitStatus::kOk);
  CAPTURE(ok.chi2_dof);
  CHECK(fit::judge(ok) == fit::Verdict::kOk);
  CHECK(ok.misfit_points == 0U);
  char text[64];
  fit::status_text(ok, fit::judge(ok), text, sizeof text);
  CHECK(std::string(text) == "ok");
}

TEST_CASE("a component the data do not carry is named in the status") {
  model::Params truth;
  truth.set(Component::kArw, 1e-4);
  model::SfPoint pts[64];
  const std::size_t n = exact_points(truth, pts);
  fit::ComponentSet set;
  set.add(Component::kArw);
  set.add(Component::kGmRate);
  fit::FitResult r;
  const fit::FitStatus st = fit::fit_sf(pts, n, set, {}, r);
  REQUIRE((st == fit::FitStatus::kOk || st == fit::FitStatus::kSingular));
  const fit::Verdict v = fit::judge(r);
  char text[64];
  const std::size_t len = fit::status_text(r, v, text, sizeof text);
  CAPTURE(text, r.chi2_dof);
  CHECK(v == fit::Verdict::kUnresolved);
  CHECK(std::string(text).rfind("unresolved:gm_rate.", 0) == 0);
  CHECK(len == std::string(text).size());
  char small[6];
  CHECK(fit::status_text(r, v, small, sizeof small) == len);  // truncated, the needed length returned
  CHECK(std::string(small) == "unres");
}
