// Chi-square quantile and CDF against values computed independently:
//  - a table generated with mpmath at 45 digits by plain bisection on mpmath's regularised incomplete
//    gamma (script below; a different algorithm and a different implementation from chi2.cpp),
//  - published table values (NIST/SEMATECH e-Handbook §1.3.6.7.4, 3 decimals),
//  - an in-test Simpson integration of the chi-square density.
//
// Generator (python3 + mpmath 1.3):
//   import mpmath as mp; mp.mp.dps = 45
//   for d in dofs: nu = mp.mpf(d); a = nu / 2
//     for p in ps: lo, hi = 0, nu + 40 sqrt(2 nu) + 200
//       220 bisection steps on P(a, x/2) < p  (P = 1 - gammainc(a, x/2, inf) when a > 1000)
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "stats/chi2.hpp"

namespace {

struct Q {
  double p;
  double dof;
  double x;
};

// {p, dof, chi2 quantile}
const Q kMpmath[] = {
    {1e-6, 0.5, 1.349939578622346024e-24},
    {0.001, 0.5, 1.349939578623074959e-12},
    {0.025, 0.5, 5.273202591259992457e-7},
    {0.15865525393145705, 0.5, 0.000855619728185607559},
    {0.5, 0.5, 0.08734760470574682073},
    {0.84134474606854293, 0.5, 0.9642659623670374732},
    {0.975, 0.5, 3.433235299960775717},
    {0.999, 0.5, 8.752888515773374389},
    {0.999999, 0.5, 21.37563515287596884},
    {1e-6, 1, 1.570796326795719086e-12},
    {0.001, 1, 1.570797149262489879e-6},
    {0.025, 1, 0.0009820691171752559123},
    {0.15865525393145705, 1, 0.0400695046336409389},
    {0.5, 1, 0.4549364231195727519},
    {0.84134474606854293, 1, 1.986996713315958692},
    {0.975, 1, 5.023886187314888956},
    {0.999, 1, 10.82756617066273229},
    {0.999999, 1, 23.92812697693482885},
    {1e-6, 2.5, 0.00003502823491430503717},
    {0.001, 2.5, 0.008815875243366963239},
    {0.025, 2.5, 0.1186229421000634626},
    {0.15865525393145705, 2.5, 0.5742581034948286777},
    {0.5, 2.5, 1.873847767780879178},
    {0.84134474606854293, 2.5, 4.449238615943066952},
    {0.975, 2.5, 8.392295266912965992},
    {0.999, 2.5, 15.0821869719819587},
    {0.999999, 2.5, 29.20048572970356964},
    {1e-6, 7.151, 0.086679438016544613},
    {0.001, 7.151, 0.6350329295453393966},
    {0.025, 7.151, 1.761629315883453941},
    {0.15865525393145705, 7.151, 3.550711689505052939},
    {0.5, 7.151, 6.496523194021109123},
    {0.84134474606854293, 7.151, 10.75991461732772945},
    {0.975, 7.151, 16.2449887438387197},
    {0.999, 7.151, 24.59768939430935814},
    {0.999999, 7.151, 40.85584473184533984},
    {1e-6, 10, 0.3381260032429545161},
    {0.001, 10, 1.478743463835665034},
    {0.025, 10, 3.246972780236841076},
    {0.15865525393145705, 10, 5.680617711186440646},
    {0.5, 10, 9.341817765591967441},
    {0.84134474606854293, 10, 14.32550634452188764},
    {0.975, 10, 20.48317735080739655},
    {0.999, 10, 29.58829844507441879},
    {0.999999, 10, 46.8630468467843829},
    {1e-6, 33.3, 7.614415652719755351},
    {0.001, 33.3, 13.61805765081918638},
    {0.025, 33.3, 19.27415860971420543},
    {0.15865525393145705, 33.3, 25.22182873707821515},
    {0.5, 33.3, 32.63575835275684174},
    {0.84134474606854293, 33.3, 41.37997207061213584},
    {0.975, 33.3, 51.09773819103733265},
    {0.999, 33.3, 64.28382718090196357},
    {0.999999, 33.3, 87.2840338628142116},
    {1e-6, 100, 46.50133071589318304},
    {0.001, 100, 61.91793920693662313},
    {0.025, 100, 74.22192747492372605},
    {0.15865525393145705, 100, 85.90532634828781235},
    {0.5, 100, 99.33412923598845575},
    {0.84134474606854293, 100, 114.0952686933238609},
    {0.975, 100, 129.5611971858365927},
    {0.999, 100, 149.4492527790387112},
    {0.999999, 100, 182.1267771195475769},
    {1e-6, 100.5, 46.8353923003731187},
    {0.001, 100.5, 62.30906329807378743},
    {0.025, 100.5, 74.65261276530206158},
    {0.15865525393145705, 100.5, 86.36989601942318347},
    {0.5, 100.5, 99.83412524761706969},
    {0.84134474606854293, 100.5, 114.630696049878078},
    {0.975, 100.5, 130.1305393887163352},
    {0.999, 100.5, 150.0582895451236151},
    {0.999999, 100.5, 182.7935373586991818},
    {1e-6, 782.03, 608.2181752899432735},
    {0.001, 782.03, 665.492326717582352},
    {0.025, 782.03, 706.4282963574327706},
    {0.15865525393145705, 782.03, 742.4986976495566271},
    {0.5, 782.03, 781.3634344626176394},
    {0.84134474606854293, 782.03, 821.5613781673087941},
    {0.975, 782.03, 861.4196181212797077},
    {0.999, 782.03, 909.9629544718146475},
    {0.999999, 782.03, 984.6140757273983142},
    {1e-6, 12345.6, 11613.01742338989185},
    {0.001, 12345.6, 11865.71238275677147},
    {0.025, 12345.6, 12039.52101902097655},
    {0.15865525393145705, 12345.6, 12188.46990764079357},
    {0.5, 12345.6, 12344.93333973375282},
    {0.84134474606854293, 12345.6, 12502.73009715940066},
    {0.975, 12345.6, 12655.46754860860216},
    {0.999, 12345.6, 12836.88673863109761},
    {0.999999, 12345.6, 13106.97462779341337},
    {1e-6, 100000, 97888.58221843735759},
    {0.001, 100000, 98623.70381636960342},
    {0.025, 100000, 99125.3733006473515},
    {0.15865525393145705, 100000, 99552.78789550909755},
    {0.5, 100000, 99999.33333412346256},
    {0.84134474606854293, 100000, 100447.2121050834975},
    {0.975, 100000, 100878.4153056655716},
    {0.999, 100000, 101387.6955325294549},
    {0.999999, 100000, 102140.2110064646187},
    {1e-6, 400000, 395762.7955133889731},
    {0.001, 400000, 397241.7109065834247},
    {0.025, 400000, 398248.8499930823491},
    {0.15865525393145705, 400000, 399105.5735544302474},
    {0.5, 400000, 399999.3333335308646},
    {0.84134474606854293, 400000, 400894.4264457179008},
    {0.975, 400000, 401754.9386173165831},
    {0.999, 400000, 402769.6884663474511},
    {0.999999, 400000, 404265.9978354962368},
};

double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

// Chi-square density after the substitution x = u^2 (dx = 2u du), which removes the x^(k/2-1)
// singularity at 0 for k <= 2: 2 u^(k-1) e^(-u^2/2) / (2^(k/2) Gamma(k/2)).
double chi2_pdf_u(double u, double k) {
  if (u <= 0.0) return (k == 1.0) ? 2.0 / (std::sqrt(2.0) * std::tgamma(0.5)) : 0.0;
  return 2.0 * std::exp((k - 1.0) * std::log(u) - 0.5 * u * u - 0.5 * k * std::log(2.0) - std::lgamma(0.5 * k));
}

double simpson_cdf(double x, double k, int intervals) {
  const double umax = std::sqrt(x);
  const double h = umax / intervals;
  double s = 0.0;
  for (int i = 0; i <= intervals; ++i) {
    const double u = i * h;
    const double f = chi2_pdf_u(u, k);
    const double w = (i == 0 || i == intervals) ? 1.0 : ((i % 2 == 1) ? 4.0 : 2.0);
    s += w * f;
  }
  return s * h / 3.0;
}

}  // namespace

using namespace driftwatch::stats;

TEST_CASE("chi2_quantile matches a 45-digit mpmath table to 1e-10 relative", "[stats][chi2]") {
  double worst = 0.0;
  for (const Q& q : kMpmath) {
    const double x = chi2_quantile(q.p, q.dof);
    CAPTURE(q.p, q.dof, q.x, x);
    REQUIRE(std::isfinite(x));
    const double e = rel(x, q.x);
    worst = std::max(worst, e);
    CHECK(e <= 1e-10);
  }
  // The worst points are p = 0.999999: that decimal is not a double, and 1 - p carries a 3e-11 relative
  // representation error into the upper tail; the algorithm itself is good to ~1e-13 (p <= 0.999).
  WARN("chi2_quantile worst relative error vs mpmath over " << (sizeof(kMpmath) / sizeof(kMpmath[0]))
                                                              << " points: " << worst);
}

TEST_CASE("chi2_cdf inverts chi2_quantile", "[stats][chi2]") {
  for (const Q& q : kMpmath) {
    if (q.dof > 1e5) continue;  // the quantile uses Cornish-Fisher there, not the CDF
    const double p = chi2_cdf(q.x, q.dof);
    CAPTURE(q.p, q.dof, p);
    CHECK(rel(p, q.p) <= 1e-11);
  }
}

TEST_CASE("chi2_quantile reproduces published table values", "[stats][chi2]") {
  // NIST/SEMATECH e-Handbook of Statistical Methods, Table 1.3.6.7.4 (upper-tail critical values).
  const Q published[] = {{0.95, 1, 3.841}, {0.99, 1, 6.635}, {0.95, 10, 18.307}, {0.05, 10, 3.940},
                         {0.975, 10, 20.483}, {0.025, 10, 3.247}, {0.95, 100, 124.342}, {0.05, 100, 77.929},
                         {0.999, 5, 20.515}, {0.01, 30, 14.954}};
  for (const Q& q : published) {
    CAPTURE(q.p, q.dof, q.x);
    CHECK(std::fabs(chi2_quantile(q.p, q.dof) - q.x) <= 0.0006);
  }
}

TEST_CASE("chi2_cdf agrees with Simpson integration of the density", "[stats][chi2]") {
  for (const double k : {1.0, 2.5, 7.151, 40.0, 333.3}) {
    for (const double p : {0.01, 0.1586552539314570, 0.5, 0.8413447460685429, 0.99}) {
      const double x = chi2_quantile(p, k);
      const double ref = simpson_cdf(x, k, 20000);
      CAPTURE(k, p, x, ref);
      CHECK(std::fabs(ref - p) <= 1e-9);
    }
  }
}

TEST_CASE("normal_quantile known values", "[stats][chi2]") {
  CHECK(std::fabs(normal_quantile(0.975) - 1.959963984540054) <= 1e-14);
  CHECK(std::fabs(normal_quantile(0.8413447460685429) - 1.0) <= 1e-14);
  CHECK(std::fabs(normal_quantile(0.5)) <= 1e-15);
  CHECK(std::fabs(normal_quantile(1e-10) + 6.361340902404056) <= 1e-12);
  CHECK(std::fabs(normal_quantile(1.0 - 1e-10) - 6.361340902404056) <= 1e-5);  // 1 - 1e-10 is inexact
}

TEST_CASE("chi2 functions reject invalid arguments with NaN", "[stats][chi2]") {
  CHECK(std::isnan(chi2_quantile(0.0, 3.0)));
  CHECK(std::isnan(chi2_quantile(1.0, 3.0)));
  CHECK(std::isnan(chi2_quantile(0.5, 0.0)));
  CHECK(std::isnan(chi2_quantile(0.5, -1.0)));
  CHECK(std::isnan(chi2_quantile(std::nan(""), 3.0)));
  CHECK(std::isnan(chi2_quantile(0.5, std::numeric_limits<double>::infinity())));
  CHECK(std::isnan(normal_quantile(1.5)));
  CHECK(std::isnan(gamma_p(-1.0, 1.0)));
  CHECK(chi2_cdf(-1.0, 3.0) == 0.0);
}

TEST_CASE("Stable32 chi-square emulation stays within the documented 1e-3 of the exact quantile",
          "[stats][chi2]") {
  for (const double k : {101.0, 150.0, 782.0, 5000.0, 1e5}) {
    for (const double p : {0.1586552539314570, 0.8413447460685429, 0.025, 0.975}) {
      const double exact = chi2_quantile(p, k);
      const double s32 = chi2_quantile_stable32(p, k);
      CAPTURE(k, p, exact, s32);
      CHECK(rel(s32, exact) <= 1e-3);
      CHECK(rel(s32, exact) > 0.0);  // it is an approximation: must not silently be the exact value
    }
  }
  CHECK(chi2_quantile_stable32(0.8413447460685429, 100.0) == chi2_quantile(0.8413447460685429, 100.0));
}

TEST_CASE("chi2_quantile_fast stays within its stated 1e-9 of chi2_quantile over dof 0.5 .. 1e6", "[stats][chi2]") {
  // The reference is chi2_quantile (itself checked against the mpmath table above to 1e-10): dof from 0.5 to
  // 1e6 in steps of 10^(1/100), both sides of each method's threshold, and the p of two-sided intervals at
  // confidences 0.99 .. 0.5 plus the centre.
  const double ps[] = {0.005, 0.025, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.975, 0.995};
  double worst = 0.0;
  auto check = [&](double dof) {
    for (const double p : ps) {
      const double exact = chi2_quantile(p, dof);
      const double fast = chi2_quantile_fast(p, dof);
      const double err = std::fabs(fast / exact - 1.0);
      worst = std::max(worst, err);
      CAPTURE(p, dof, exact, fast);
      CHECK(err <= 1e-9);
    }
  };
  for (int k = 0; k <= 630; ++k) check(0.5 * std::pow(10.0, k / 100.0));
  for (const double dof : {kChi2FastHalleyDof * (1.0 - 1e-12), kChi2FastHalleyDof, kChi2FastCfDof * (1.0 - 1e-12), kChi2FastCfDof})
    check(dof);
  WARN("chi2_quantile_fast: worst relative error " << worst);
  CHECK(std::isnan(chi2_quantile_fast(0.0, 10.0)));
  CHECK(std::isnan(chi2_quantile_fast(0.5, 0.0)));
  CHECK(std::isnan(chi2_quantile_fast(0.5, std::numeric_limits<double>::infinity())));
}
