// The sandwich covariance (fit.hpp): Sigma is that of the reported model, so a component the data cannot see
// (reported unresolved, as 0) must leave the other parameters' standard errors and chi2's distribution as
// they are without it. The reference is the same fit without that component, not a stored number.
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/fit.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

namespace {
// Exact D^2 and D^3 of `truth` at octave taus m = 1 .. 4096 samples of a 2^20-sample record at tau0 = 0.01 s,
// each with (m, count, decimation) so that the fit's weights and correlations come from the model.
std::size_t make_points(const model::Params& truth, model::SfPoint* pts) {
  constexpr double kTau0 = 0.01;
  constexpr std::uint64_t kSamples = 1U << 20U;
  std::size_t n = 0;
  for (unsigned order = 2; order <= 3U; ++order) {
    for (std::uint64_t m = 1; m <= 4096U; m *= 2U) {
      const double tau = kTau0 * static_cast<double>(m);
      const model::SfValue v = model::model_sf(truth, order, tau);
      REQUIRE(v.ok());
      pts[n].order = order;
      pts[n].tau_s = tau;
      pts[n].sf = v.value;
      pts[n].m = m;
      pts[n].count = kSamples - order * m;
      pts[n].decimation = 1;
      ++n;
    }
  }
  return n;
}
}  // namespace

TEST_CASE("an unresolved bias changes neither the stderrs nor chi2's scale: Sigma is the reported model's") {
  // The sensor set on orders 2 and 3: the bias has no D^2, D^3 and is reported unresolved (0). Were it kept in
  // Sigma it would count as a deterministic term and bring in the far-apart pairs (m ratio > 8).
  model::Params truth;
  truth.set(Component::kFilteredArw, 7e-4, 130.0);
  truth.set(Component::kBiasInstability, 1.3e-4);
  truth.set(Component::kRrw, 7e-6);
  model::SfPoint pts[32];
  const std::size_t n = make_points(truth, pts);
  fit::ComponentSet without_bias;
  without_bias.add(Component::kFilteredArw);
  without_bias.add(Component::kBiasInstability);
  without_bias.add(Component::kRrw);
  fit::ComponentSet with_bias = without_bias;
  with_bias.add(Component::kBias);
  fit::FitResult a;
  fit::FitResult b;
  REQUIRE(fit::fit_sf(pts, n, without_bias, {}, a) == fit::FitStatus::kOk);
  REQUIRE(fit::fit_sf(pts, n, with_bias, {}, b) == fit::FitStatus::kOk);
  REQUIRE(a.correlated_covariance);
  REQUIRE(b.correlated_covariance);
  const auto bias = static_cast<std::size_t>(Component::kBias);
  CHECK(b.unresolved[bias][0]);
  CHECK(b.params.value[bias][0] == 0.0);
  for (Component c : {Component::kFilteredArw, Component::kBiasInstability, Component::kRrw}) {
    const auto ci = static_cast<std::size_t>(c);
    for (std::size_t k = 0; k < model::info(c).param_count; ++k) {
      CAPTURE(model::info(c).name, k);
      CHECK(b.params.value[ci][k] == Approx(a.params.value[ci][k]).epsilon(1e-9));
      REQUIRE(std::isfinite(a.stderr_si[ci][k]));
      CHECK(b.stderr_si[ci][k] == Approx(a.stderr_si[ci][k]).epsilon(1e-9));
    }
  }
  CHECK(b.chi2_scale == Approx(a.chi2_scale).epsilon(1e-9));
  CHECK(b.chi2_edof == Approx(a.chi2_edof).epsilon(1e-9));
}
