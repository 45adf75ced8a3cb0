// The fit on exact model values (no noise): it must return the true parameters from data-driven start
// values, for single components and mixtures, with chi2 ~ 0 (apart from the EDF bias term, removed here by
// a large EDF).
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/fit.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

namespace {
std::size_t make_points(const model::Params& truth, unsigned max_order, model::SfPoint* pts) {
  std::size_t n = 0;
  for (unsigned order = 1; order <= max_order; ++order) {
    for (double tau = 1.0; tau <= 4096.0; tau *= 2.0) {
      const model::SfValue v = model::model_sf(truth, order, tau);
      if (!v.ok()) continue;
      pts[n].order = order;
      pts[n].tau_s = tau;
      pts[n].sf = v.value;
      pts[n].edf = 1e9;
      ++n;
    }
  }
  return n;
}

void check_recovers(const model::Params& truth, const fit::ComponentSet& set, unsigned max_order, double tol) {
  model::SfPoint pts[64];
  const std::size_t n = make_points(truth, max_order, pts);
  fit::FitResult r;
  const fit::FitStatus st = fit::fit_sf(pts, n, set, {}, r);
  CAPTURE(fit::to_string(st), r.iterations, r.chi2);
  REQUIRE(st == fit::FitStatus::kOk);
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!set.on[ci]) continue;
    for (std::size_t k = 0; k < model::kComponents[ci].param_count; ++k) {
      CAPTURE(model::kComponents[ci].name, k);
      CHECK(r.params.value[ci][k] == Approx(std::fabs(truth.value[ci][k])).epsilon(tol));
    }
  }
}
}  // namespace

TEST_CASE("fit recovers exact single components") {
  struct C {
    Component c;
    double p0, p1;
  } cases[] = {{Component::kArw, 1e-4, 0},          {Component::kWhiteAngle, 1e-5, 0},
               {Component::kBiasInstability, 1e-6, 0}, {Component::kRrw, 1e-8, 0},
               {Component::kGmAngle, 1e-3, 0.02},   {Component::kGmRate, 1e-5, 0.01}};
  for (const C& c : cases) {
    model::Params truth;
    truth.set(c.c, c.p0, c.p1);
    fit::ComponentSet set;
    set.add(c.c);
    CAPTURE(model::info(c.c).name);
    check_recovers(truth, set, 3, 1e-5);
  }
}

TEST_CASE("fit recovers exact mixtures: the paper model and the IEEE 952 set") {
  model::Params paper;
  paper.set(Component::kBias, 1e-6);
  paper.set(Component::kArw, 1e-4);
  paper.set(Component::kGmAngle, 3e-3, 0.01);
  check_recovers(paper, fit::paper_set(), 1, 1e-4);
  model::Params ieee;
  ieee.set(Component::kWhiteAngle, 3e-5);
  ieee.set(Component::kArw, 1e-4);
  ieee.set(Component::kBiasInstability, 2e-6);
  ieee.set(Component::kRrw, 1e-8);
  fit::ComponentSet s;
  s.add(Component::kWhiteAngle);
  s.add(Component::kArw);
  s.add(Component::kBiasInstability);
  s.add(Component::kRrw);
  check_recovers(ieee, s, 3, 1e-4);
}

TEST_CASE("with mean increments the bias is signed and comes from the means (docs/paper.md note 7)") {
  model::Params truth;
  truth.set(Component::kBias, -2e-6);
  truth.set(Component::kArw, 1e-4);
  model::SfPoint pts[16];
  std::size_t n = 0;
  for (double tau = 1.0; tau <= 4096.0; tau *= 2.0) {
    pts[n].order = 1;
    pts[n].tau_s = tau;
    pts[n].sf = model::model_sf(truth, 1, tau).value;
    pts[n].m = static_cast<std::uint64_t>(tau);
    pts[n].count = 1000000000000ULL;
    pts[n].mean = -2e-6 * tau;
    pts[n].has_mean = true;
    ++n;
  }
  fit::ComponentSet set;
  set.add(Component::kBias);
  set.add(Component::kArw);
  fit::FitResult r;
  REQUIRE(fit::fit_sf(pts, n, set, {}, r) == fit::FitStatus::kOk);
  CHECK(r.bias_from_mean);
  CHECK(r.params.get(Component::kBias) == Approx(-2e-6).epsilon(1e-12));
  CHECK(r.params.get(Component::kArw) == Approx(1e-4).epsilon(1e-3));
  const double se = r.stderr_si[static_cast<std::size_t>(Component::kBias)][0];
  // sd of the mean first increment of a random walk over T = count tau0: about N / sqrt(T) per unit tau.
  CHECK(se == Approx(1e-4 / std::sqrt(1e12)).epsilon(0.05));
}
