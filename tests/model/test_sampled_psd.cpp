// model::sampled_angle_psd (the aliasing sum of the angle PSD, model/rate_psd.hpp) against the time domain:
// sum_L r(L) e^{-i theta L} of the sampled angle's autocovariance, computed from each process's definition
// (OU angle: sigma^2 rho^|L|; white rate: a random walk; white angle) or, for the components known by their
// variograms, from the second differences of the variogram (r2(L) = -1/2 sum_ij c_i c_j G(i - j + L),
// c = 1, -2, 1) divided by |1 - e^{i theta}|^4. Two independent routes: frequency domain vs lag sums.
#include <catch2/catch.hpp>
#include <cmath>

#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"

using namespace driftwatch;
using model::Component;

namespace {

// sum over |L| <= lmax of r2(L) cos(theta L) / |1 - e^{i theta}|^4, r2 the second-difference autocovariance.
double from_variogram(Component c, const double* p, double theta, double tau0, int lmax) {
  const double cc[3] = {1.0, -2.0, 1.0};
  double s = 0.0;
  for (int l = -lmax; l <= lmax; ++l) {
    double r2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r2 += cc[i] * cc[j] * model::component_variogram(c, p, (i - j + l) * tau0);
    }
    s += -0.5 * r2 * std::cos(theta * l);
  }
  const double d = 2.0 * std::sin(0.5 * theta);
  return s / (d * d * d * d);
}

// Flicker: G = -(B^2/pi) t^2 ln|t| is too large at large lags for its fourth difference to survive in double,
// so r2(L) = (B^2 tau0^2 / (2 pi)) Delta^4[u^2 ln|u|](L) (u in samples; the tau0^2 ln tau0 part is a
// quadratic, annihilated) is summed in long double to |L| = 2000 and by its asymptote -B^2 tau0^2 / (pi L^2)
// (Delta^4 [u^2 ln u] = -2 / u^2 + O(u^-4)) beyond, whose cosine sum has a closed form.
double flicker_from_lags(double b, double theta, double tau0) {
  const long double k[5] = {1.0L, -4.0L, 6.0L, -4.0L, 1.0L};
  auto g = [](long double u) { return u == 0.0L ? 0.0L : u * u * std::log(std::fabs(u)); };
  const long double scale = static_cast<long double>(b) * b * tau0 * tau0 / (2.0L * 3.14159265358979323846L);
  long double s = 0.0L;
  for (int l = -2000; l <= 2000; ++l) {
    long double d4 = 0.0L;
    for (int i = 0; i < 5; ++i) d4 += k[i] * g(static_cast<long double>(l + i - 2));
    s += scale * d4 * std::cos(static_cast<long double>(theta) * l);
  }
  // sum_{l > 2000} cos(theta l) / l^2 = (pi^2/6 - pi theta/2 + theta^2/4) - sum_{l <= 2000} (0 <= theta <= 2 pi).
  const long double pi = 3.14159265358979323846L;
  const long double th = theta;
  long double tail = pi * pi / 6.0L - pi * th / 2.0L + th * th / 4.0L;
  for (int l = 1; l <= 2000; ++l) tail -= std::cos(th * l) / (static_cast<long double>(l) * l);
  s += 2.0L * (-2.0L * scale) * tail;
  const double d = 2.0 * std::sin(0.5 * theta);
  return static_cast<double>(s) / (d * d * d * d);
}

}  // namespace

TEST_CASE("sampled angle PSD equals the lag sums of the sampled angle's autocovariance") {
  const double tau0 = 0.01;
  for (double theta : {0.003, 0.1, 1.0, 2.5, 3.1}) {
    CAPTURE(theta);
    const double d2 = 4.0 * std::sin(0.5 * theta) * std::sin(0.5 * theta);
    {  // white rate: x a random walk of steps with variance N^2 tau0.
      model::Params p;
      p.set(Component::kArw, 2e-3);
      CHECK(model::sampled_angle_psd(p, theta, tau0) == Approx(4e-6 * tau0 / d2).epsilon(1e-9));
    }
    {  // stationary OU angle sampled: r(L) = sigma^2 rho^|L|.
      model::Params p;
      p.set(Component::kGmAngle, 3e-3, 5.0);
      const double rho = std::exp(-5.0 * tau0);
      const double ref = 9e-6 * (1.0 - rho * rho) / (1.0 - 2.0 * rho * std::cos(theta) + rho * rho);
      CHECK(model::sampled_angle_psd(p, theta, tau0) == Approx(ref).epsilon(1e-5));
    }
    {  // white angle: q^2 per sample.
      model::Params p;
      p.set(Component::kWhiteAngle, 1e-4);
      CHECK(model::sampled_angle_psd(p, theta, tau0) == Approx(1e-8).epsilon(1e-12));
    }
    {  // Gauss-Markov rate, rate random walk, flicker: second differences of their variograms.
      struct C {
        Component c;
        double p0, p1;
        int lmax;
        double tol;
      } cs[] = {{Component::kGmRate, 1e-3, 3.0, 4000, 1e-5},
                {Component::kRrw, 1e-4, 0.0, 4, 1e-5}};
      for (const C& c : cs) {
        model::Params p;
        p.set(c.c, c.p0, c.p1);
        const double ref = from_variogram(c.c, p.value[static_cast<std::size_t>(c.c)], theta, tau0, c.lmax);
        CAPTURE(model::info(c.c).name, ref);
        CHECK(model::sampled_angle_psd(p, theta, tau0) == Approx(ref).epsilon(c.tol));
      }
      model::Params p;
      p.set(Component::kBiasInstability, 1e-4);
      const double ref = flicker_from_lags(1e-4, theta, tau0);
      CAPTURE(ref);
      CHECK(model::sampled_angle_psd(p, theta, tau0) == Approx(ref).epsilon(1e-4));
    }
  }
}
