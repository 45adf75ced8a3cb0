// Eq. 8 by numerical integration (core/psd/eq8) against the closed forms of every component with a PSD,
// including 1/f^nu PSDs with nu >= 1 (flicker nu = 1, rate random walk nu = 2) at the orders where they
// converge (the paper's point (i)), Eq. 11/14 and Eq. 17.
#include <catch2/catch.hpp>
#include <cmath>

#include "model/binomial.hpp"
#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"
#include "psd/eq8.hpp"
#include "math_constants.hpp"

using namespace driftwatch;
using model::Component;

namespace {
using driftwatch::kPi;

struct Ctx {
  Component c;
  double p[model::kMaxParams];
};
double psd_of(const void* ctx, double w) {
  const auto* x = static_cast<const Ctx*>(ctx);
  return model::rate_psd(x->c, x->p, w, 0.0);
}
}  // namespace

TEST_CASE("Eq. 8 numerically equals every closed form") {
  const Ctx cases[] = {
      {Component::kArw, {3e-4, 0}},
      {Component::kGmAngle, {2e-3, 0.05}},
      {Component::kGmRate, {1e-4, 0.2}},
      {Component::kBiasInstability, {1e-5, 0}},
      {Component::kRrw, {2e-6, 0}},
  };
  for (const Ctx& c : cases) {
    for (unsigned n = 1; n <= 4; ++n) {
      const unsigned lowest = model::min_order(c.c, c.p);
      for (double tau : {0.01, 0.7, 13.0, 400.0, 2e4}) {
        CAPTURE(model::info(c.c).name, n, tau);
        const double num = psd::sf_from_rate_psd(psd_of, &c, n, tau);
        if (n < lowest) {
          CHECK(std::isinf(num));  // the divergent D^1 of 1/f^nu, nu >= 1, is reported, not computed
          continue;
        }
        const model::SfValue v = model::component_sf(c.c, c.p, n, tau);
        REQUIRE(v.ok());
        CHECK(num == Approx(v.value).epsilon(2e-6));
      }
    }
  }
}

namespace {

// Eq. 8 for the resonance's PSD by composite Simpson on a grid that resolves both the peak (width beta) and
// sin^(2N)(omega tau / 2) (period 2 pi / tau) up to W = w0 + 400 beta + 400 / tau, and the tail beyond W with
// sin^(2N) at its mean C(2N, N) / 4^N, by Simpson in t = W / omega. Independent of core/psd's integrator,
// whose fixed panels do not resolve a Q ~ 20 peak at tau << 1 / f0.
double resonance_eq8(const double* p, unsigned n, double tau) {
  const double w0 = 2.0 * kPi * p[2];
  const double w_max = w0 + 400.0 * p[1] + 400.0 / tau;
  const double h_target = std::fmin(p[1] / 8.0, 2.0 * kPi / tau / 32.0);
  const auto steps = static_cast<long>(std::ceil(w_max / h_target / 2.0)) * 2;
  const double h = w_max / static_cast<double>(steps);
  const double four_n = std::pow(4.0, static_cast<double>(n));
  auto f = [&](double w) {
    if (w == 0.0) return n == 1U ? tau * tau * model::rate_psd(Component::kResonance, p, 0.0, 0.0) : 0.0;  // the limit
    const double s = std::sin(0.5 * w * tau);
    return four_n * std::pow(s * s, static_cast<double>(n)) / (w * w) * model::rate_psd(Component::kResonance, p, w, 0.0);
  };
  double sum = f(0.0) + f(w_max);
  for (long i = 1; i < steps; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * f(static_cast<double>(i) * h);
  double body = sum * h / 3.0;
  // Tail: omega = W / t, d omega = W / t^2 dt, t in (0, 1].
  const double mean = model::binomial(2 * static_cast<int>(n), static_cast<int>(n));
  auto g = [&](double t) {
    if (t == 0.0) return 0.0;
    const double w = w_max / t;
    return mean * model::rate_psd(Component::kResonance, p, w, 0.0) / (w * w) * w_max / (t * t);
  };
  double tail = g(0.0) + g(1.0);
  for (int i = 1; i < 2000; ++i) tail += (i % 2 == 1 ? 4.0 : 2.0) * g(i / 2000.0);
  tail *= (1.0 / 2000.0) / 3.0;
  return (body + tail) / kPi;  // both signs of omega, d omega / (2 pi)
}

}  // namespace

TEST_CASE("Eq. 8 of the resonance's two shifted Lorentzians equals its closed form Re[D^N_gm(beta -> beta - i w0)]") {
  // sigma^2 beta [1/(beta^2 + (w - w0)^2) + 1/(beta^2 + (w + w0)^2)]: narrow (Q ~ 20, the ADIS16405 z mode),
  // broad (Q ~ 0.5) and a slow one; taus from below the period to far beyond 1/beta.
  const Ctx cases[] = {
      {Component::kResonance, {4e-3, 2.8, 19.5}},
      {Component::kResonance, {1e-3, 30.0, 5.0}},
      {Component::kResonance, {2e-4, 0.05, 0.3}},
  };
  for (const Ctx& c : cases) {
    for (unsigned n = 1; n <= 4; ++n) {
      for (double tau : {0.003, 0.01, 0.037, 0.2, 1.0, 13.0, 100.0}) {
        CAPTURE(c.p[0], c.p[1], c.p[2], n, tau);
        const model::SfValue v = model::component_sf(c.c, c.p, n, tau);
        REQUIRE(v.ok());
        CHECK(resonance_eq8(c.p, n, tau) == Approx(v.value).epsilon(1e-5));
      }
    }
  }
  // The broad one also through core/psd's integrator (its panels resolve a peak as wide as 1/tau).
  const Ctx broad{Component::kResonance, {1e-3, 30.0, 5.0}};
  for (unsigned n = 1; n <= 4; ++n) {
    for (double tau : {0.2, 1.0, 13.0}) {
      CAPTURE(n, tau);
      CHECK(psd::sf_from_rate_psd(psd_of, &broad, n, tau, 4096) ==
            Approx(model::component_sf(broad.c, broad.p, n, tau).value).epsilon(1e-4));
    }
  }
  // w0 -> 0 is gm_rate.
  const double pr[model::kMaxParams] = {1e-4, 0.2, 1e-12};
  const double pg[model::kMaxParams] = {1e-4, 0.2, 0.0};
  for (unsigned n = 1; n <= 4; ++n) {
    CHECK(model::component_sf(Component::kResonance, pr, n, 3.0).value ==
          Approx(model::component_sf(Component::kGmRate, pg, n, 3.0).value).epsilon(1e-9));
  }
}

TEST_CASE("Eq. 8 with |H|^2 of a moving average on white rate equals filtered_arw's closed form") {
  // The sensor's output filter as a PSD factor: S = N^2 sinc^2(omega T / 2), integrated by Eq. 8.
  for (const double t_w : {0.0075, 0.025, 0.09}) {
    const Ctx c{Component::kFilteredArw, {3e-4, 1.0 / t_w}};
    for (unsigned n = 1; n <= 3; ++n) {
      for (double tau : {0.005, 0.01, 0.02, 0.04, 0.16, 1.28, 40.0}) {
        // tau << T: D^N ~ tau^3 / T^2 comes from the oscillating sinc^2 tail, which the integrator's tail
        // (sin^(2N) replaced by its mean) does not resolve; the closed form's small-tau branch is checked
        // against the brute-force kernel integral in tests/sim/test_sf_match.cpp.
        if (tau < t_w / 4.0) continue;
        CAPTURE(t_w, n, tau);
        const model::SfValue v = model::component_sf(c.c, c.p, n, tau);
        REQUIRE(v.ok());
        CHECK(psd::sf_from_rate_psd(psd_of, &c, n, tau, 4096) == Approx(v.value).epsilon(1e-4));
      }
    }
  }
}

TEST_CASE("Eq. 11 / Eq. 14: numerical MSDA of psi_1 + psi_2 plus tau^2 a1^2") {
  model::Params p;
  p.set(Component::kBias, 2e-5);
  p.set(Component::kArw, 1e-4);
  p.set(Component::kGmAngle, 5e-4, 0.1);
  for (double tau : {0.3, 5.0, 80.0}) {
    const double eq14 = tau * tau * 4e-10 + 1e-8 * tau + 2 * 25e-8 * (1 - std::exp(-0.1 * tau));
    CHECK(psd::model_sf_eq8(p, 1, tau, 0.0) == Approx(eq14).epsilon(2e-6));
  }
}

TEST_CASE("Eq. 17: D^2 = tau^4 a2^2 + 16 int sin^4 S_psi d omega / 2 pi (the printed 8 is a factor 2 short)") {
  model::Params p;
  p.set(Component::kRamp, 3e-7);
  p.set(Component::kArw, 1e-4);
  const double tau = 12.0;
  const double d2 = psd::model_sf_eq8(p, 2, tau, 0.0);
  // White rate alone: 2 N^2 tau (Allan variance N^2 / tau); with 2^(2N) = 16 in front of the integral.
  CHECK(d2 == Approx(std::pow(tau, 4) * 9e-14 + 2 * 1e-8 * tau).epsilon(2e-6));
  CHECK(model::model_sf(p, 2, tau).value == Approx(d2).epsilon(2e-6));
  // Eq. 8 at N = 1 is not defined with a ramp (time-dependent D^1): NaN, not a number.
  CHECK(std::isnan(psd::model_sf_eq8(p, 1, tau, 0.0)));
}

TEST_CASE("lines: sinusoid and bias by Eq. 8 equal their closed forms") {
  const double a = 1e-4;
  const double f = 0.02;
  model::RateLine l{2 * kPi * f, 0.5 * a * a};
  const double p[model::kMaxParams] = {a, f};
  for (unsigned n = 1; n <= 4; ++n) {
    CHECK(psd::sf_from_line(l, n, 7.0) == Approx(model::component_sf(Component::kSinusoid, p, n, 7.0).value));
  }
  CHECK(psd::sf_from_line({0.0, 4e-10}, 1, 3.0) == Approx(9 * 4e-10));
}

TEST_CASE("a generic 1/f^nu PSD, nu = 1.5, converges for N >= 2 and scales as tau^(1 + nu)") {
  auto s = [](const void*, double w) { return std::pow(std::fabs(w), -1.5); };
  const double d1 = psd::sf_from_rate_psd(s, nullptr, 2, 1.0);
  const double d2 = psd::sf_from_rate_psd(s, nullptr, 2, 10.0);
  REQUIRE(std::isfinite(d1));
  CHECK(d2 / d1 == Approx(std::pow(10.0, 2.5)).epsilon(1e-6));
  CHECK(std::isinf(psd::sf_from_rate_psd(s, nullptr, 1, 1.0)));
}
