// The fit is allocation-free: compiled here with EIGEN_RUNTIME_NO_MALLOC, any Eigen heap allocation inside
// fit_sf() with malloc disallowed would assert.
#include <catch2/catch.hpp>
#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "fit/fit.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

TEST_CASE("fit_sf does not allocate (EIGEN_RUNTIME_NO_MALLOC)") {
  model::Params truth;
  truth.set(Component::kBias, 1e-6);
  truth.set(Component::kArw, 1e-4);
  truth.set(Component::kGmAngle, 3e-3, 0.01);
  model::SfPoint pts[32];
  std::size_t n = 0;
  for (double tau = 1.0; tau <= 4096.0; tau *= 2.0) {
    pts[n].order = 1;
    pts[n].tau_s = tau;
    pts[n].sf = model::model_sf(truth, 1, tau).value;
    pts[n].m = static_cast<std::uint64_t>(tau);
    pts[n].count = 1000000000000ULL;  // huge EDF: the log-chi2 bias term is negligible for exact data
    pts[n].decimation = 1;  // EDF from (m, count): exercises the EDF path too
    ++n;
  }
  fit::FitResult r;
#ifndef EIGEN_RUNTIME_NO_MALLOC
  FAIL("this test must be compiled with EIGEN_RUNTIME_NO_MALLOC");
#endif
  // With malloc disallowed, any Eigen heap allocation asserts (aborts the test).
  Eigen::internal::set_is_malloc_allowed(false);
  const fit::FitStatus st = fit::fit_sf(pts, n, fit::paper_set(), {}, r);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(st == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kArw) == Approx(1e-4).epsilon(1e-3));
}

TEST_CASE("fit_sf does not allocate on the polynomial-from-means and sinusoid paths (EIGEN_RUNTIME_NO_MALLOC)") {
  // ramp + arw with mean increments (poly_means.cpp: GLS on 64 x 64 fixed-size matrices, nested fit) and
  // sinusoid + arw (the grid start search and the sinusoid's covariance shares).
  model::Params noise;
  noise.set(Component::kArw, 1e-4);
  model::SfPoint pts[36];
  std::size_t n = 0;
  for (unsigned order = 1; order <= 3; ++order) {
    for (double tau = 1.0; tau <= 2048.0; tau *= 2.0) {
      model::SfPoint& p = pts[n++];
      p.order = order;
      p.tau_s = tau;
      p.m = static_cast<std::uint64_t>(tau);
      p.count = 100000 - order * p.m;
      p.decimation = 1;
      p.has_mean = true;
      p.mean = order == 2U ? 3e-6 * tau * tau : 0.0;
      p.sf = model::model_sf(noise, order, tau).value + p.mean * p.mean;
    }
  }
  fit::ComponentSet ramp;
  ramp.add(Component::kRamp);
  ramp.add(Component::kArw);
  model::Params sin = noise;
  sin.set(Component::kSinusoid, 1e-3, 0.01);
  model::SfPoint spts[36];
  for (std::size_t i = 0; i < n; ++i) {
    spts[i] = pts[i];
    spts[i].has_mean = false;
    spts[i].sf = model::model_sf(sin, spts[i].order, spts[i].tau_s).value;
  }
  fit::ComponentSet sinus;
  sinus.add(Component::kSinusoid);
  sinus.add(Component::kArw);
  fit::FitResult r;
  fit::FitResult rs;
  Eigen::internal::set_is_malloc_allowed(false);
  const fit::FitStatus st = fit::fit_sf(pts, n, ramp, {}, r);
  const fit::FitStatus ss = fit::fit_sf(spts, n, sinus, {}, rs);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(st == fit::FitStatus::kOk);
  CHECK(r.poly_from_mean);
  CHECK(r.params.get(Component::kRamp) == Approx(3e-6).epsilon(1e-6));
  CHECK(ss == fit::FitStatus::kOk);
  CHECK(rs.params.get(Component::kSinusoid, 1) == Approx(0.01).epsilon(1e-4));
}
