// Bad input to the fit is an error with a reason, never a silent number.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>

#include "fit/fit.hpp"
#include "fit/special.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

TEST_CASE("fit: bad points, empty sets, unfittable components") {
  model::SfPoint pts[8];
  for (int i = 0; i < 8; ++i) {
    pts[i].order = 2;
    pts[i].tau_s = std::pow(2.0, i);
    pts[i].sf = 2e-8 * pts[i].tau_s;
    pts[i].edf = 50;
  }
  fit::ComponentSet arw;
  arw.add(Component::kArw);
  fit::FitResult r;
  CHECK(fit::fit_sf(pts, 8, arw, {}, r) == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kArw) == Approx(1e-4).epsilon(0.05));
  CHECK(fit::fit_sf(pts, 8, fit::ComponentSet{}, {}, r) == fit::FitStatus::kNoComponents);
  fit::ComponentSet step;
  step.add(Component::kBiasStep);
  CHECK(fit::fit_sf(pts, 8, step, {}, r) == fit::FitStatus::kNotFittable);
  model::SfPoint bad[8];
  for (int i = 0; i < 8; ++i) bad[i] = pts[i];
  bad[3].sf_var = -1.0;
  bad[3].edf = 0.0;
  CHECK(fit::fit_sf(bad, 8, arw, {}, r) == fit::FitStatus::kBadPoint);
  CHECK(r.bad_point == 3);
  bad[3] = pts[3];
  bad[5].sf = std::nan("");
  CHECK(fit::fit_sf(bad, 8, arw, {}, r) == fit::FitStatus::kBadPoint);
  bad[5] = pts[5];
  bad[6].edf = 0.0;
  CHECK(fit::fit_sf(bad, 8, arw, {}, r) == fit::FitStatus::kNoWeight);
  CHECK(fit::fit_sf(pts, 1, arw, {}, r) == fit::FitStatus::kTooFewPoints);
  // Flicker at order 1 only: no usable point.
  model::SfPoint d1[4];
  for (int i = 0; i < 4; ++i) {
    d1[i] = pts[i];
    d1[i].order = 1;
  }
  fit::ComponentSet bi;
  bi.add(Component::kBiasInstability);
  CHECK(fit::fit_sf(d1, 4, bi, {}, r) == fit::FitStatus::kTooFewPoints);
  CHECK(r.points_skipped == 4);
}

TEST_CASE("fit: a component the data cannot see is flagged unresolved, not reported as a number") {
  // Pure white rate data, fitted with arw + rrw: rrw's parameter runs to its lower bound.
  model::SfPoint pts[10];
  for (int i = 0; i < 10; ++i) {
    pts[i].order = 2;
    pts[i].tau_s = std::pow(2.0, i);
    pts[i].sf = 2e-8 * pts[i].tau_s;
    pts[i].edf = 1e6;
  }
  fit::ComponentSet s;
  s.add(Component::kArw);
  s.add(Component::kRrw);
  fit::FitResult r;
  fit::fit_sf(pts, 10, s, {}, r);
  CHECK(r.unresolved[static_cast<std::size_t>(Component::kRrw)][0]);
  CHECK_FALSE(r.unresolved[static_cast<std::size_t>(Component::kArw)][0]);
  CHECK(std::isinf(r.stderr_si[static_cast<std::size_t>(Component::kRrw)][0]));
  CHECK(r.params.get(Component::kRrw) == 0.0);  // reported as zero, flagged
}

TEST_CASE("digamma and trigamma against known values") {
  CHECK(fit::digamma(1.0) == Approx(-0.5772156649015329).epsilon(1e-12));
  CHECK(fit::digamma(0.5) == Approx(-1.9635100260214235).epsilon(1e-12));
  CHECK(fit::trigamma(1.0) == Approx(1.6449340668482264).epsilon(1e-12));
  CHECK(fit::trigamma(0.5) == Approx(4.934802200544679).epsilon(1e-12));
  CHECK(fit::log_chi2_variance(1000.0) == Approx(2.0 / 1000.0).epsilon(2e-3));
}

TEST_CASE("fit: a fit stopped by its iteration limit is flagged kNotConverged, on both paths") {
  // Exact white-rate + gm_angle data; one LM iteration from the data-driven start cannot converge.
  model::Params truth;
  truth.set(Component::kArw, 1e-4);
  truth.set(Component::kGmAngle, 3e-3, 0.01);
  model::SfPoint pts[24];
  std::size_t n = 0;
  for (unsigned order = 2; order <= 3; ++order) {
    for (int i = 0; i < 12; ++i) {
      model::SfPoint& p = pts[n++];
      p.order = order;
      p.tau_s = std::pow(2.0, i);
      p.m = static_cast<std::uint64_t>(p.tau_s);
      p.count = 100000;
      p.decimation = 1;
      p.sf = model::model_sf(truth, order, p.tau_s).value;
    }
  }
  fit::ComponentSet noise;
  noise.add(Component::kArw);
  noise.add(Component::kGmAngle);
  fit::FitOptions one;
  one.max_iterations = 1;
  fit::FitResult r;
  CHECK(fit::fit_sf(pts, n, noise, one, r) == fit::FitStatus::kNotConverged);
  CHECK_FALSE(r.converged);
  CHECK(std::string(fit::to_string(r.status)) == "did not converge");
  CHECK(fit::fit_sf(pts, n, noise, {}, r) == fit::FitStatus::kOk);  // the same data converge without the limit
  // The polynomial-from-means path passes the random part's status on (a ramp a2 = 2e-7 added: mean
  // increment a2 tau^2 at order 2, its square in the raw moment).
  for (std::size_t i = 0; i < n; ++i) {
    pts[i].has_mean = true;
    pts[i].mean = pts[i].order == 2U ? 2e-7 * pts[i].tau_s * pts[i].tau_s : 0.0;
    pts[i].sf += pts[i].mean * pts[i].mean;
  }
  fit::ComponentSet with_ramp = noise;
  with_ramp.add(Component::kRamp);
  CHECK(fit::fit_sf(pts, n, with_ramp, one, r) == fit::FitStatus::kNotConverged);
  CHECK(r.poly_from_mean);
  CHECK_FALSE(r.converged);
  CHECK(fit::fit_sf(pts, n, with_ramp, {}, r) == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kRamp) == Approx(2e-7).epsilon(1e-6));
}
