// The fit's optional controls (FitOptions: a caller's model, per-point log weights, held parameters, bounds,
// the grid start search) against independent references: closed forms evaluated here, chi2 recomputed here
// from the returned parameters, NNLS against enumeration of every active set.
#include <catch2/catch.hpp>
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>

#include "fit/fit.hpp"
#include "fit/nnls.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

namespace {

std::size_t idx(Component c) { return static_cast<std::size_t>(c); }

// Exact model values at N = 1..3 on a half-octave ladder m = 1, 2, 3, 4, 6, 8, 11, 16, ... (tau0 = 0.01 s).
std::size_t ladder_points(const model::Params& truth, model::SfPoint* pts, std::size_t cap, unsigned max_m) {
  std::size_t n = 0;
  std::uint64_t last = 0;
  for (int k = 0; n < cap; ++k) {
    const auto m = static_cast<std::uint64_t>(std::llround(std::pow(2.0, 0.5 * k)));
    if (m > max_m) break;
    if (m == last) continue;
    last = m;
    for (unsigned order = 1; order <= 3U && n < cap; ++order) {
      const model::SfValue v = model::model_sf(truth, order, 0.01 * static_cast<double>(m));
      if (!v.ok()) continue;
      pts[n].order = order;
      pts[n].tau_s = 0.01 * static_cast<double>(m);
      pts[n].sf = v.value;
      pts[n].edf = 1e8;
      ++n;
    }
  }
  return n;
}

// A caller's model: twice the closed forms, plus a toy bias-step term size^2 tau^3 / 100 s.
double twice_closed_forms(const void* /*context*/, const model::Params& p, unsigned order, double tau_s) {
  double s = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!p.present[ci]) continue;
    const auto c = static_cast<Component>(ci);
    if (c == Component::kBiasStep) {
      s += p.value[ci][0] * p.value[ci][0] * tau_s * tau_s * tau_s / 100.0;
      continue;
    }
    const model::SfValue v = model::component_sf(c, p.value[ci], order, tau_s);
    if (!v.ok()) return -1.0;
    s += 2.0 * v.value;
  }
  return s;
}

}  // namespace

TEST_CASE("fit: a held parameter keeps its value and is not counted as free") {
  model::Params truth;
  truth.set(Component::kArw, 1e-3);
  truth.set(Component::kGmAngle, 5e-4, 0.5);
  model::SfPoint pts[128];
  const std::size_t n = ladder_points(truth, pts, 128, 4096);
  fit::ComponentSet set;
  set.add(Component::kArw);
  set.add(Component::kGmAngle);
  fit::FitOptions o;
  o.fixed[idx(Component::kGmAngle)][1] = true;
  o.fixed_value[idx(Component::kGmAngle)][1] = 0.5;
  fit::FitResult r;
  REQUIRE(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kGmAngle, 1) == 0.5);
  CHECK(r.stderr_si[idx(Component::kGmAngle)][1] == 0.0);
  CHECK(r.free_params == 2U);
  CHECK(r.dof == n - 2U);
  CHECK(r.params.get(Component::kArw) == Approx(1e-3).epsilon(1e-6));
  CHECK(r.params.get(Component::kGmAngle) == Approx(5e-4).epsilon(1e-6));
}

TEST_CASE("fit: bounds hold a time constant inside the caller's range") {
  model::Params truth;
  truth.set(Component::kArw, 1e-3);
  truth.set(Component::kGmRate, 2e-2, 80.0);  // beta above the bound below
  model::SfPoint pts[128];
  const std::size_t n = ladder_points(truth, pts, 128, 4096);
  fit::ComponentSet set;
  set.add(Component::kArw);
  set.add(Component::kGmRate);
  fit::FitOptions o;
  o.upper[idx(Component::kGmRate)][1] = 50.0;
  o.lower[idx(Component::kGmRate)][1] = 0.01;
  fit::FitResult r;
  const fit::FitStatus st = fit::fit_sf(pts, n, set, o, r);
  CHECK(st != fit::FitStatus::kBadPoint);
  CHECK(r.params.get(Component::kGmRate, 1) <= 50.0 * (1.0 + 1e-12));
  CHECK(r.params.get(Component::kGmRate, 1) == Approx(50.0).epsilon(1e-6));  // pinned at the bound
  // Without the bound the true beta comes back.
  fit::FitResult free_fit;
  fit::FitOptions og;
  og.grid_starts = 4;
  REQUIRE(fit::fit_sf(pts, n, set, og, free_fit) == fit::FitStatus::kOk);
  CHECK(free_fit.params.get(Component::kGmRate, 1) == Approx(80.0).epsilon(1e-4));
}

TEST_CASE("fit: a caller's model and log weights are what the fit minimises") {
  model::Params truth;
  truth.set(Component::kArw, 1e-3);
  truth.set(Component::kGmAngle, 5e-4, 0.5);
  model::SfPoint pts[128];
  const std::size_t n = ladder_points(truth, pts, 128, 4096);
  // Data from the caller's model (2x the closed forms) with a deterministic +-3 % ripple; weights and biases
  // differ per point.
  double sd[128];
  double bias[128];
  for (std::size_t i = 0; i < n; ++i) {
    pts[i].sf *= 2.0 * (1.0 + 0.03 * std::sin(1.7 * static_cast<double>(i)));
    pts[i].edf = 0.0;  // no EDF information: the log weights alone
    sd[i] = 0.02 + 0.01 * static_cast<double>(i % 5);
    bias[i] = -0.01 * static_cast<double>(i % 3);
  }
  fit::ComponentSet set;
  set.add(Component::kArw);
  set.add(Component::kGmAngle);
  fit::FitOptions o;
  o.model = {&twice_closed_forms, nullptr};
  o.ln_sd = sd;
  o.ln_bias = bias;
  o.grid_starts = 4;
  fit::FitResult r;
  REQUIRE(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kArw) == Approx(1e-3).epsilon(0.03));
  CHECK(r.params.get(Component::kGmAngle, 1) == Approx(0.5).epsilon(0.1));
  // chi2 recomputed here from the returned parameters with the documented residual.
  double chi2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = twice_closed_forms(nullptr, r.params, pts[i].order, pts[i].tau_s);
    const double res = (std::log(pts[i].sf) - std::log(e) - bias[i]) / sd[i];
    chi2 += res * res;
  }
  CHECK(r.chi2 == Approx(chi2).epsilon(1e-9));
  CHECK(!r.correlated_covariance);
  // Without the caller's model there is no weight at all: refused.
  fit::FitOptions bare;
  CHECK(fit::fit_sf(pts, n, set, bare, r) == fit::FitStatus::kNoWeight);
  // A non-positive log sd is a bad point.
  sd[4] = 0.0;
  CHECK(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kBadPoint);
  CHECK(r.bad_point == 4U);
}

TEST_CASE("fit: bias_step is fittable with its time held and a caller's model") {
  model::Params truth;
  truth.set(Component::kArw, 1e-3);
  truth.set(Component::kBiasStep, 3e-3, 40.0);
  model::SfPoint pts[128];
  model::Params arw_only;
  arw_only.set(Component::kArw, 1e-3);
  const std::size_t n = ladder_points(arw_only, pts, 128, 4096);
  for (std::size_t i = 0; i < n; ++i) pts[i].sf = twice_closed_forms(nullptr, truth, pts[i].order, pts[i].tau_s);
  fit::ComponentSet set;
  set.add(Component::kArw);
  set.add(Component::kBiasStep);
  fit::FitResult r;
  CHECK(fit::fit_sf(pts, n, set, {}, r) == fit::FitStatus::kNotFittable);
  fit::FitOptions o;
  o.model = {&twice_closed_forms, nullptr};
  CHECK(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kNotFittable);  // `at` not held
  o.fixed[idx(Component::kBiasStep)][1] = true;
  o.fixed_value[idx(Component::kBiasStep)][1] = 40.0;
  o.grid_starts = 4;
  REQUIRE(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kOk);
  CHECK(r.params.get(Component::kBiasStep, 0) == Approx(3e-3).epsilon(1e-5));
  CHECK(r.params.get(Component::kBiasStep, 1) == 40.0);
  CHECK(r.params.get(Component::kArw) == Approx(1e-3).epsilon(1e-5));
  CHECK(r.free_params == 2U);
}

TEST_CASE("fit: the grid start search finds a sinusoid's frequency on a half-octave ladder") {
  // f = 2.3 Hz: the bump at 0.37/f = 0.16 s and the nulls at multiples of 1/f = 0.43 s fall between octaves.
  for (double f : {0.07, 2.3, 17.0}) {
    CAPTURE(f);
    model::Params truth;
    truth.set(Component::kArw, 1e-3);
    truth.set(Component::kSinusoid, 2e-2, f);
    model::SfPoint pts[128];
    const std::size_t n = ladder_points(truth, pts, 128, 8192);
    fit::ComponentSet set;
    set.add(Component::kArw);
    set.add(Component::kSinusoid);
    fit::FitOptions o;
    o.grid_starts = 4;
    o.upper[idx(Component::kSinusoid)][1] = 50.0;  // Nyquist of tau0 = 0.01 s
    fit::FitResult r;
    REQUIRE(fit::fit_sf(pts, n, set, o, r) == fit::FitStatus::kOk);
    CHECK(r.params.get(Component::kSinusoid, 1) == Approx(f).epsilon(1e-6));
    CHECK(r.params.get(Component::kSinusoid, 0) == Approx(2e-2).epsilon(1e-6));
    CHECK(r.params.get(Component::kArw) == Approx(1e-3).epsilon(1e-6));
  }
}

TEST_CASE("nnls_normal equals the best of every active set (enumeration)") {
  // Random 12 x 4 problems; the reference tries every subset S of columns: unconstrained least squares on S,
  // kept if all its coefficients are >= 0, the lowest residual wins (the NNLS solution is unique for full rank).
  std::uint64_t s = 12345;
  auto uniform = [&]() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11U) * (1.0 / 9007199254740992.0) - 0.5;
  };
  for (int trial = 0; trial < 200; ++trial) {
    constexpr std::size_t kRows = 12;
    constexpr std::size_t kCols = 4;
    double a[kRows][kCols];
    double b[kRows];
    for (std::size_t i = 0; i < kRows; ++i) {
      for (std::size_t j = 0; j < kCols; ++j) a[i][j] = uniform();
      b[i] = uniform();
    }
    double g[kCols * kCols] = {};
    double c[kCols] = {};
    for (std::size_t i = 0; i < kRows; ++i) {
      for (std::size_t j = 0; j < kCols; ++j) {
        c[j] += a[i][j] * b[i];
        for (std::size_t k = 0; k < kCols; ++k) g[j * kCols + k] += a[i][j] * a[i][k];
      }
    }
    double x[kCols];
    REQUIRE(fit::nnls_normal<8>(g, c, kCols, x));
    auto residual = [&](const double* xx) {
      double r2 = 0.0;
      for (std::size_t i = 0; i < kRows; ++i) {
        double r = b[i];
        for (std::size_t j = 0; j < kCols; ++j) r -= a[i][j] * xx[j];
        r2 += r * r;
      }
      return r2;
    };
    double best = 1e300;
    for (unsigned mask = 0; mask < (1U << kCols); ++mask) {
      // Unconstrained least squares on the subset's columns (Eigen's QR, independent of nnls.hpp).
      Eigen::MatrixXd as(kRows, 0);
      std::size_t id[kCols];
      std::size_t k = 0;
      for (std::size_t j = 0; j < kCols; ++j) {
        if ((mask >> j) & 1U) id[k++] = j;
      }
      as.resize(kRows, static_cast<Eigen::Index>(k));
      Eigen::VectorXd bv(kRows);
      for (std::size_t i = 0; i < kRows; ++i) {
        bv(static_cast<Eigen::Index>(i)) = b[i];
        for (std::size_t u = 0; u < k; ++u) as(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(u)) = a[i][id[u]];
      }
      double z[kCols] = {};
      bool nonneg = true;
      if (k > 0U) {
        const Eigen::VectorXd sol = as.colPivHouseholderQr().solve(bv);
        for (std::size_t u = 0; u < k; ++u) {
          if (sol(static_cast<Eigen::Index>(u)) < 0.0) nonneg = false;
          z[id[u]] = sol(static_cast<Eigen::Index>(u));
        }
      }
      if (nonneg) best = std::fmin(best, residual(z));
    }
    CAPTURE(trial);
    CHECK(residual(x) == Approx(best).epsilon(1e-9));
    for (double v : x) CHECK(v >= 0.0);
  }
}
