// The building blocks of the polynomial-from-means path (fit/poly_means.hpp) against independent brute-force
// computations: the design X_Nk by evaluating the N-th increments of t^k / k at every increment in long
// double; the covariance of the mean increments by the explicit weight vector over the angle points (one
// weight per point, from the definition of the overlapping mean, no telescoping) and the angle covariance of
// each process written from its own definition (random walk, OU angle, white angle, random-phase
// sinusoid), not from the variograms the code uses. Then the whole path on exact means: it returns the
// signed coefficients.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fit/fit.hpp"
#include "fit/poly_means.hpp"
#include "model/binomial.hpp"
#include "model/structure_function.hpp"
#include "math_constants.hpp"

using namespace driftwatch;
using model::Component;

namespace {

using driftwatch::kPi;

long double difference_coefficient(unsigned n, unsigned l) {
  return (((n - l) % 2U) == 0U ? 1.0L : -1.0L) * static_cast<long double>(model::binomial(static_cast<int>(n), static_cast<int>(l)));
}

// mean over j < count of sum_l c_l (t_j + l tau)^k / k, t_j = j d tau0.
double brute_design(unsigned order, std::uint64_t m, double tau0, std::uint64_t count, std::uint32_t d, unsigned k) {
  long double sum = 0.0L;
  for (std::uint64_t j = 0; j < count; ++j) {
    const long double t = static_cast<long double>(j) * d * tau0;
    for (unsigned l = 0; l <= order; ++l) {
      sum += difference_coefficient(order, l) * std::pow(t + static_cast<long double>(l) * static_cast<long double>(m) * tau0, static_cast<long double>(k)) / k;
    }
  }
  return static_cast<double>(sum / static_cast<long double>(count));
}

// Weights of the mean N-th increment over the angle points x_0, x_1, ...
std::vector<double> weights(const model::SfPoint& p) {
  // size_t indices (32 bits on armhf); the test records are short.
  std::vector<double> w(static_cast<std::size_t>(p.count * p.decimation + p.order * p.m + 1), 0.0);
  for (std::uint64_t j = 0; j < p.count; ++j) {
    for (unsigned l = 0; l <= p.order; ++l) {
      w[static_cast<std::size_t>(j * p.decimation + l * p.m)] += static_cast<double>(difference_coefficient(p.order, l)) / static_cast<double>(p.count);
    }
  }
  return w;
}

// Cov(x_i, x_k) of the angle points (x_0 = 0: the angle relative to the first point) under `p`, each
// process from its definition.
double angle_cov(const model::Params& p, std::size_t i, std::size_t k, double tau0) {
  const double ti = static_cast<double>(i) * tau0;
  const double tk = static_cast<double>(k) * tau0;
  double c = 0.0;
  if (p.has(Component::kArw)) c += p.get(Component::kArw) * p.get(Component::kArw) * std::fmin(ti, tk);  // random walk
  if (p.has(Component::kGmAngle)) {
    // x = theta(t) - theta(0), theta a stationary OU angle with variance s^2 and rate a.
    const double s2 = p.get(Component::kGmAngle, 0) * p.get(Component::kGmAngle, 0);
    const double a = p.get(Component::kGmAngle, 1);
    c += s2 * (std::exp(-a * std::fabs(ti - tk)) - std::exp(-a * ti) - std::exp(-a * tk) + 1.0);
  }
  if (p.has(Component::kWhiteAngle) && i > 0 && k > 0) {
    const double q2 = p.get(Component::kWhiteAngle) * p.get(Component::kWhiteAngle);
    c += q2 * (i == k ? 2.0 : 1.0);  // w_i - w_0 with w iid
  }
  if (p.has(Component::kSinusoid)) {
    // angle -(A/w) cos(w t + phi), phi uniform: R(L) = (A/w)^2 / 2 cos(w L).
    const double w = 2.0 * kPi * p.get(Component::kSinusoid, 1);
    const double r0 = 0.5 * std::pow(p.get(Component::kSinusoid, 0) / w, 2);
    auto r = [&](double lag) { return r0 * std::cos(w * lag); };
    c += r(ti - tk) - r(ti) - r(tk) + r(0.0);
  }
  return c;
}

double brute_covariance(const model::Params& p, const model::SfPoint& a, const model::SfPoint& b) {
  const double tau0 = a.tau_s / static_cast<double>(a.m);
  const std::vector<double> wa = weights(a);
  const std::vector<double> wb = weights(b);
  long double s = 0.0L;
  for (std::size_t i = 0; i < wa.size(); ++i) {
    if (wa[i] == 0.0) continue;
    for (std::size_t k = 0; k < wb.size(); ++k) {
      if (wb[k] != 0.0) s += static_cast<long double>(wa[i]) * wb[k] * angle_cov(p, i, k, tau0);
    }
  }
  return static_cast<double>(s);
}

model::SfPoint point(unsigned order, std::uint64_t m, double tau0, std::uint64_t n_samples, std::uint32_t d = 1) {
  model::SfPoint p;
  p.order = order;
  p.m = m;
  p.tau_s = static_cast<double>(m) * tau0;
  p.decimation = d;
  p.count = (n_samples + 1U - order * m + d - 1U) / d;  // increments from x_0 at stride d over n + 1 points
  p.sf = 1.0;
  p.has_mean = true;
  return p;
}

}  // namespace

TEST_CASE("poly means: the design X_Nk equals the averaged N-th increments of t^k / k") {
  const double tau0 = 0.25;
  for (unsigned order = 1; order <= 4; ++order) {
    for (unsigned k = 1; k <= 4; ++k) {
      for (std::uint64_t m : {1U, 3U, 8U}) {
        for (std::uint32_t d : {1U, 2U}) {
          if (m % d != 0U) continue;
          const std::uint64_t count = 37;
          const double x = fit::mean_increment_design(order, m, tau0, count, d, k);
          const double ref = brute_design(order, m, tau0, count, d, k);
          CAPTURE(order, k, m, d, x, ref);
          if (k < order) {
            CHECK(x == 0.0);
            CHECK(std::fabs(ref) < 1e-9);
          } else {
            CHECK(x == Approx(ref).epsilon(1e-10));
          }
        }
      }
    }
  }
  // X_NN is the corrected Eq. 8 deterministic increment (N-1)! tau^N (docs/paper.md note 1), whatever the count.
  CHECK(fit::mean_increment_design(3, 10, 0.1, 5, 1, 3) == Approx(2.0 * 1.0).epsilon(1e-12));
  CHECK(fit::mean_increment_design(4, 10, 0.1, 999, 1, 4) == Approx(6.0 * 1.0).epsilon(1e-12));
}

TEST_CASE("poly means: covariance of the mean increments equals the brute-force quadratic form") {
  const double tau0 = 0.5;
  const std::uint64_t n = 300;
  struct Case {
    const char* name;
    model::Params p;
  };
  std::vector<Case> cases;
  {
    model::Params p;
    p.set(Component::kArw, 1e-3);
    cases.push_back({"arw", p});
  }
  {
    model::Params p;
    p.set(Component::kGmAngle, 2e-3, 0.07);
    cases.push_back({"gm_angle", p});
  }
  {
    model::Params p;
    p.set(Component::kWhiteAngle, 1e-4);
    cases.push_back({"white_angle", p});
  }
  {
    model::Params p;
    p.set(Component::kSinusoid, 1e-3, 0.05);
    cases.push_back({"sinusoid", p});
  }
  {
    model::Params p;  // a mixture, with a deterministic component that must be ignored
    p.set(Component::kArw, 1e-3);
    p.set(Component::kWhiteAngle, 3e-4);
    p.set(Component::kGmAngle, 1e-3, 0.2);
    p.set(Component::kRamp, 5.0);
    cases.push_back({"mixture", p});
  }
  // Full overlap: pairs across orders and taus (including a tau where the end blocks meet the start blocks).
  const model::SfPoint pts[] = {point(1, 1, tau0, n), point(1, 16, tau0, n), point(2, 4, tau0, n),
                                point(2, 64, tau0, n), point(3, 8, tau0, n), point(4, 40, tau0, n)};
  // Lag groups at their centroids: an error below 1e-3 of the pair's variances (and 1e-9 of the largest
  // variance of the case, for pairs a sinusoid's null makes ~0).
  auto check_all = [&](const model::SfPoint* set, std::size_t n_set) {
    for (const Case& c : cases) {
      double case_scale = 0.0;
      for (std::size_t i = 0; i < n_set; ++i) case_scale = std::fmax(case_scale, brute_covariance(c.p, set[i], set[i]));
      for (std::size_t i = 0; i < n_set; ++i) {
        for (std::size_t k = 0; k < n_set; ++k) {
          const model::SfPoint& a = set[i];
          const model::SfPoint& b = set[k];
          const double v = fit::mean_increment_covariance(c.p, a, b);
          const double ref = brute_covariance(c.p, a, b);
          const double scale = std::sqrt(std::fabs(brute_covariance(c.p, a, a) * brute_covariance(c.p, b, b)));
          CAPTURE(c.name, a.order, a.m, a.decimation, b.order, b.m, b.decimation, v, ref, scale);
          CHECK(std::fabs(v - ref) <= 1e-3 * scale + 1e-9 * case_scale);
        }
      }
    }
  };
  check_all(pts, sizeof(pts) / sizeof(pts[0]));
  // Bounded memory: decimated estimates (increments every d samples), the same and different strides.
  const model::SfPoint dec[] = {point(2, 8, tau0, n, 4), point(2, 16, tau0, n, 8), point(3, 8, tau0, n, 2)};
  check_all(dec, sizeof(dec) / sizeof(dec[0]));
}

TEST_CASE("poly means: exact means and moments give the signed polynomial and the noise back") {
  // Exact data of bias + ramp + poly + arw at full overlap (n = 4096 samples, tau0 = 1): means from the design,
  // centred moments from the closed forms, EDF huge (exact values).
  const double a[5] = {0.0, -2e-4, 3e-6, -4e-9, 5e-13};
  const double arw = 1e-3;
  std::vector<model::SfPoint> pts;
  for (unsigned order = 1; order <= 4; ++order) {
    for (std::uint64_t m = 1; m <= 512; m *= 2) {
      model::SfPoint p = point(order, m, 1.0, 4096);
      p.mean = 0.0;
      for (unsigned k = 1; k <= 4; ++k) p.mean += a[k] * fit::mean_increment_design(order, m, 1.0, p.count, 1, k);
      model::Params noise;
      noise.set(Component::kArw, arw);
      p.sf = model::model_sf(noise, order, p.tau_s).value + p.mean * p.mean;
      p.edf = 1e9;
      pts.push_back(p);
    }
  }
  fit::ComponentSet set;
  set.add(Component::kBias);
  set.add(Component::kRamp);
  set.add(Component::kPoly);
  set.add(Component::kArw);
  fit::FitResult r;
  REQUIRE(fit::poly_means_applies(pts.data(), pts.size(), set, {}));
  const fit::FitStatus st = fit::fit_sf(pts.data(), pts.size(), set, {}, r);
  CAPTURE(fit::to_string(st), r.mean_chi2, r.mean_rows);
  REQUIRE(st == fit::FitStatus::kOk);
  CHECK(r.poly_from_mean);
  CHECK(r.bias_from_mean);
  CHECK(r.params.get(Component::kBias) == Approx(a[1]).epsilon(1e-8));
  CHECK(r.params.get(Component::kRamp) == Approx(a[2]).epsilon(1e-8));
  CHECK(r.params.get(Component::kPoly, 0) == Approx(a[3]).epsilon(1e-7));
  CHECK(r.params.get(Component::kPoly, 1) == Approx(a[4]).epsilon(1e-7));
  CHECK(r.params.get(Component::kArw) == Approx(arw).epsilon(1e-6));
  CHECK(r.mean_rows == 40U);
  CHECK(r.mean_chi2 < 1e-6);  // exact means: no residual
  CHECK(std::isfinite(r.stderr_si[static_cast<std::size_t>(Component::kRamp)][0]));
  // Without the means the path does not apply (magnitudes from D^N instead).
  for (model::SfPoint& p : pts) p.has_mean = false;
  CHECK_FALSE(fit::poly_means_applies(pts.data(), pts.size(), set, {}));
  // Nor without a random component to say how precise the means are.
  for (model::SfPoint& p : pts) p.has_mean = true;
  fit::ComponentSet det;
  det.add(Component::kRamp);
  CHECK_FALSE(fit::poly_means_applies(pts.data(), pts.size(), det, {}));
}
