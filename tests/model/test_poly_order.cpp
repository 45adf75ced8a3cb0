// Polynomial-order identification (Eq. 16-17): the lowest order with a time-independent estimate.
#include <catch2/catch.hpp>
#include <cmath>

#include "model/poly_order.hpp"

using namespace driftwatch::model;

namespace {
double nth_increment(unsigned n, double t, double tau, const double* a) {
  // Phi(t) = a1 t + a2 t^2/2 + a3 t^3/3 (Eq. 2), c_j = (-1)^(n-j) C(n, j)
  auto phi = [&](double x) { return a[0] * x + a[1] * x * x / 2 + a[2] * x * x * x / 3; };
  double c[5] = {1, 0, 0, 0, 0};
  for (unsigned k = 0; k < n; ++k) {
    for (unsigned j = k + 1; j > 0; --j) c[j] = c[j - 1] - c[j];
    c[0] = -c[0];
  }
  double s = 0.0;
  for (unsigned j = 0; j <= n; ++j) s += c[j] * phi(t + j * tau);
  return s;
}
}  // namespace

TEST_CASE("mean increments over windows identify the polynomial degree") {
  // Windows of 1000 s; the window mean of the N-th increment (tau = 10 s) at the window centre, with a
  // noise variance of 1e-6 rad^2 on each.
  const double tau = 10.0;
  for (int degree = 0; degree <= 2; ++degree) {
    double a[3] = {1e-3, 0, 0};
    if (degree >= 1) a[1] = 1e-5;
    if (degree >= 2) a[2] = 1e-8;
    double values[4 * 6];
    double vars[4 * 6];
    for (unsigned n = 1; n <= 4; ++n) {
      for (unsigned w = 0; w < 6; ++w) {
        values[(n - 1) * 6 + w] = nth_increment(n, 500.0 + 1000.0 * w, tau, a);
        vars[(n - 1) * 6 + w] = 1e-6;
      }
    }
    const PolyOrderResult r = identify_poly_order(values, vars, 6, 4);
    CAPTURE(degree, r.chi2[0], r.chi2[1], r.chi2[2]);
    REQUIRE(r.valid);
    CHECK(r.lowest_constant_order == static_cast<unsigned>(degree + 1));
    CHECK(r.max_rate_degree == static_cast<unsigned>(degree));
  }
}

TEST_CASE("poly order: bad input is flagged") {
  double v[2] = {1, 2};
  double s[2] = {1, -1};
  CHECK_FALSE(identify_poly_order(v, s, 2, 1).valid);
  CHECK_FALSE(identify_poly_order(v, s, 1, 1).valid);
}

TEST_CASE("chi2 upper quantile against tabulated values") {
  // NIST/SEMATECH e-Handbook, Table 1.3.6.7.4 (upper critical values of chi-square).
  CHECK(chi2_upper_quantile(5, 0.05) == Approx(11.0705).epsilon(2e-5));
  CHECK(chi2_upper_quantile(10, 0.001) == Approx(29.5883).epsilon(2e-5));
}
