// The model's closed forms against independent computations: naive binomial sums, direct increments of
// deterministic terms, random-phase averages, and the paper's identities (Eq. 6, 9, 14, 17).
#include <catch2/catch.hpp>
#include <cmath>

#include "model/binomial.hpp"
#include "model/components.hpp"
#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"
#include "math_constants.hpp"

using namespace driftwatch::model;

namespace {
using driftwatch::kPi;

// N-th difference coefficients (Eq. 4): c_j = (-1)^(N-j) C(N, j), computed by repeated differencing.
void difference_coefficients(unsigned n, double* c) {
  for (unsigned j = 0; j <= n; ++j) c[j] = 0.0;
  c[0] = 1.0;
  for (unsigned k = 0; k < n; ++k) {
    for (unsigned j = k + 1; j > 0; --j) c[j] = c[j - 1] - c[j];
    c[0] = -c[0];
  }
}

double sf(Component c, double p0, double p1, unsigned n, double tau) {
  const double p[kMaxParams] = {p0, p1};
  const SfValue v = component_sf(c, p, n, tau);
  REQUIRE(v.ok());
  return v.value;
}
}  // namespace

TEST_CASE("difference coefficients and their autocorrelation (Eq. 4, docs/paper.md note 5)") {
  for (unsigned n = 1; n <= 4; ++n) {
    double c[5];
    difference_coefficients(n, c);
    for (unsigned d = 0; d <= n; ++d) {
      double r = 0.0;
      for (unsigned j = 0; j + d <= n; ++j) r += c[j] * c[j + d];
      CAPTURE(n, d);
      CHECK(r == Approx(difference_autocorrelation(n, d)));
    }
  }
}

TEST_CASE("white angle: D^N = C(2N, N) q^2 equals the sum of squared difference coefficients") {
  const double q = 3e-6;
  for (unsigned n = 1; n <= 4; ++n) {
    double c[5];
    difference_coefficients(n, c);
    double s = 0.0;
    for (unsigned j = 0; j <= n; ++j) s += c[j] * c[j];
    CHECK(sf(Component::kWhiteAngle, q, 0, n, 1.0) == Approx(s * q * q).epsilon(1e-14));
    CHECK(sf(Component::kWhiteAngle, q, 0, n, 1000.0) == Approx(s * q * q).epsilon(1e-14));  // independent of tau
  }
}

TEST_CASE("white rate: D^N = C(2N-2, N-1) N^2 tau, the variance of a filtered random walk") {
  // x_k = sum of m iid steps of variance N^2 tau0 per sample; Delta^N at lag m is a filter on the steps whose
  // taps are the N-th difference of a box of length m: variance = N^2 tau0 sum taps^2.
  const double arw = 2e-4;
  const double tau0 = 0.01;
  for (unsigned n = 1; n <= 4; ++n) {
    for (unsigned m : {1U, 3U, 16U}) {
      double c[5];
      difference_coefficients(n, c);
      // taps h_i = sum_j c_j [i < j m]  (angle x_{jm} = sum_{i < jm} steps_i)
      double s = 0.0;
      for (unsigned i = 0; i < n * m; ++i) {
        double h = 0.0;
        for (unsigned j = 0; j <= n; ++j) h += (i < j * m) ? c[j] : 0.0;
        s += h * h;
      }
      CAPTURE(n, m);
      CHECK(sf(Component::kArw, arw, 0, n, m * tau0) == Approx(arw * arw * tau0 * s).epsilon(1e-12));
    }
  }
  // Allan variance D^2 / (2 tau^2) = N^2 / tau (docs/paper.md closed forms).
  CHECK(sf(Component::kArw, arw, 0, 2, 7.0) / (2.0 * 49.0) == Approx(arw * arw / 7.0));
}

TEST_CASE("Eq. 14: D^1 of bias + arw + gm_angle") {
  Params p;
  p.set(Component::kBias, 1e-5);
  p.set(Component::kArw, 3e-4);
  p.set(Component::kGmAngle, 2e-3, 0.05);
  for (double tau : {0.1, 1.0, 20.0, 500.0}) {
    const double expect = tau * tau * 1e-10 + 9e-8 * tau + 2.0 * 4e-6 * (1.0 - std::exp(-0.05 * tau));
    const SfValue v = model_sf(p, 1, tau);
    REQUIRE(v.ok());
    CHECK(v.value == Approx(expect).epsilon(1e-12));
  }
}

TEST_CASE("Eq. 6: D^N from the first-increment autocorrelation of an exponentially correlated angle") {
  // OU angle: rho(j) = exp(-alpha |j| tau); R_dPhi(k tau) = sigma^2 (2 rho(k) - rho(k+1) - rho(|k-1|)).
  const double sigma = 1.5e-3;
  const double alpha = 0.3;
  for (double tau : {0.2, 3.0, 40.0}) {
    auto rho = [&](int j) { return std::exp(-alpha * std::abs(j) * tau); };
    double r[4];
    for (int k = 0; k < 4; ++k) r[k] = sigma * sigma * (2.0 * rho(k) - rho(k + 1) - rho(k - 1));
    for (unsigned n = 1; n <= 4; ++n) {
      CAPTURE(tau, n);
      CHECK(sf_from_increment_autocorrelation(n, r) == Approx(sf(Component::kGmAngle, sigma, alpha, n, tau)).epsilon(1e-10));
    }
  }
  // And for white rate: R(0) = N^2 tau, R(k != 0) = 0 -> C(2N-2, N-1) N^2 tau.
  const double r_white[4] = {5.0, 0.0, 0.0, 0.0};
  CHECK(sf_from_increment_autocorrelation(3, r_white) == Approx(6.0 * 5.0));
}

TEST_CASE("Eq. 8 deterministic term needs ((N-1)!)^2 (docs/paper.md note 1); Eq. 9: it vanishes for M > N") {
  // Phi(t) = a_N t^N / N (Eq. 2). The N-th increment, computed directly, at several t.
  for (unsigned n = 1; n <= 4; ++n) {
    const double a = 0.7;
    const double tau = 1.3;
    double c[5];
    difference_coefficients(n, c);
    for (double t : {0.0, 2.5, 10.0}) {
      double inc = 0.0;
      for (unsigned j = 0; j <= n; ++j) inc += c[j] * a * std::pow(t + j * tau, n) / n;
      CAPTURE(n, t);
      CHECK(inc * inc == Approx(deterministic_sf(n, a, tau)).epsilon(1e-9));
      // Eq. 9: the M-th increment of this term is zero for M > N.
      for (unsigned mo = n + 1; mo <= 4; ++mo) {
        double cm[5];
        difference_coefficients(mo, cm);
        double incm = 0.0;
        for (unsigned j = 0; j <= mo; ++j) incm += cm[j] * a * std::pow(t + j * tau, n) / n;
        CHECK(std::fabs(incm) < 1e-9);
      }
    }
  }
  CHECK(deterministic_sf(3, 1.0, 1.0) == 4.0);   // the printed Eq. 8 would give 1
  CHECK(deterministic_sf(4, 1.0, 1.0) == 36.0);
  // The model: ramp at N = 2 and N = 3; poly a4 at N = 4.
  CHECK(sf(Component::kRamp, 2e-6, 0, 2, 10.0) == Approx(4e-12 * 1e4));
  CHECK(sf(Component::kRamp, 2e-6, 0, 3, 10.0) == 0.0);
  CHECK(sf(Component::kPoly, 0.0, 1e-9, 4, 3.0) == Approx(36.0 * 1e-18 * std::pow(3.0, 8)));
  // Eq. 9 in the model: D^3 of ramp + arw is D^3 of arw alone.
  Params p;
  p.set(Component::kRamp, 1e-3);
  p.set(Component::kArw, 1e-4);
  Params q;
  q.set(Component::kArw, 1e-4);
  CHECK(model_sf(p, 3, 50.0).value == model_sf(q, 3, 50.0).value);
}

TEST_CASE("non-stationary orders are reported, never a number") {
  const double b[kMaxParams] = {1e-5, 0};
  CHECK(component_sf(Component::kBiasInstability, b, 1, 1.0).status == SfStatus::kNotStationary);
  CHECK(component_sf(Component::kRrw, b, 1, 1.0).status == SfStatus::kNotStationary);
  CHECK(component_sf(Component::kRamp, b, 1, 1.0).status == SfStatus::kNotStationary);
  const double poly[kMaxParams] = {1e-9, 1e-12};
  CHECK(component_sf(Component::kPoly, poly, 3, 1.0).status == SfStatus::kNotStationary);
  CHECK(component_sf(Component::kPoly, poly, 4, 1.0).ok());
  const double neg[kMaxParams] = {-1.0, 0};
  CHECK(component_sf(Component::kArw, neg, 1, 1.0).status == SfStatus::kBadParam);
  const double gm_bad[kMaxParams] = {1.0, 0.0};
  CHECK(component_sf(Component::kGmRate, gm_bad, 1, 1.0).status == SfStatus::kBadParam);
  const double ok[kMaxParams] = {1.0, 1.0};
  CHECK(component_sf(Component::kArw, ok, 5, 1.0).status == SfStatus::kBadOrder);
  CHECK(component_sf(Component::kArw, ok, 1, 0.0).status == SfStatus::kBadTau);
  CHECK(component_sf(Component::kArw, ok, 1, std::nan("")).status == SfStatus::kBadTau);
}

TEST_CASE("bias instability: IEEE Std 952 Allan plateau 2 ln2 / pi B^2 and the two-sided B^2/(2 pi f) PSD") {
  const double b = 1e-5;
  for (double tau : {0.5, 10.0, 1e4}) {
    CHECK(sf(Component::kBiasInstability, b, 0, 2, tau) / (2.0 * tau * tau) == Approx(2.0 * std::log(2.0) / kPi * b * b));
  }
  // PSD convention: S(omega) at omega = 2 pi f equals B^2 / (2 pi f).
  const double p[kMaxParams] = {b, 0};
  for (double f : {1e-3, 0.1, 10.0}) CHECK(rate_psd(Component::kBiasInstability, p, 2 * kPi * f, 0.0) == Approx(b * b / (2 * kPi * f)));
  // rrw: IEEE 952 S = (K / 2 pi)^2 / f^2 and Allan variance K^2 tau / 3.
  const double k[kMaxParams] = {3e-6, 0};
  CHECK(rate_psd(Component::kRrw, k, 2 * kPi * 0.2, 0.0) == Approx(std::pow(3e-6 / (2 * kPi), 2) / 0.04));
  CHECK(sf(Component::kRrw, 3e-6, 0, 2, 8.0) / (2 * 64.0) == Approx(9e-12 * 8.0 / 3.0));
}

TEST_CASE("sinusoid: closed form equals the random-phase average of the increments") {
  const double a = 2e-4;
  const double f = 0.013;
  const double w0 = 2 * kPi * f;
  for (unsigned n = 1; n <= 4; ++n) {
    for (double tau : {1.0, 17.0, 38.0}) {
      double c[5];
      difference_coefficients(n, c);
      double s = 0.0;
      const int kPhases = 720;
      for (int i = 0; i < kPhases; ++i) {
        const double ph = 2 * kPi * i / kPhases;
        double inc = 0.0;
        for (unsigned j = 0; j <= n; ++j) inc += c[j] * (-a / w0) * std::cos(w0 * j * tau + ph);
        s += inc * inc;
      }
      CAPTURE(n, tau);
      CHECK(sf(Component::kSinusoid, a, f, n, tau) == Approx(s / kPhases).epsilon(1e-9));
    }
  }
}

TEST_CASE("gm_rate stays accurate at beta tau << 1 (no cancellation)") {
  // For beta tau -> 0 the rate is constant over tau: D^2 -> like rate random walk with K^2 = 2 sigma^2 beta.
  const double sigma = 1e-4;
  const double beta = 1e-7;
  const double tau = 1e-2;
  const double k2 = 2 * sigma * sigma * beta;
  CHECK(sf(Component::kGmRate, sigma, beta, 2, tau) == Approx(2.0 / 3.0 * k2 * tau * tau * tau).epsilon(1e-5));
  // D^1 -> sigma^2 tau^2 (constant rate over tau).
  CHECK(sf(Component::kGmRate, sigma, beta, 1, tau) == Approx(sigma * sigma * tau * tau).epsilon(1e-6));
}
