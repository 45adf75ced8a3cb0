// Deterministic elementary functions (det_math.hpp). Compiled with -ffp-contract=off (CMakeLists.txt).
#include "sim/det_math.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace driftwatch::sim::det {

// Natural logarithm; x <= 0 gives -inf (x == 0) or NaN; +inf gives +inf.
double log(double x) {
  if (!(x > 0.0)) return x == 0.0 ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
  if (x == std::numeric_limits<double>::infinity()) return x;
  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    --e;
  }
  // log m = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...), s = (m - 1)/(m + 1), |s| <= 0.1716.
  const double s = (m - 1.0) / (m + 1.0);
  const double s2 = s * s;
  // 1 / (2 j + 1) as constants: the same correctly rounded doubles the division gave at run time (IEEE
  // division is correctly rounded either way), so the result is bit-identical, without 12 divisions.
  static constexpr double kInvOdd[12] = {1.0 / 1.0,  1.0 / 3.0,  1.0 / 5.0,  1.0 / 7.0,  1.0 / 9.0,  1.0 / 11.0,
                                         1.0 / 13.0, 1.0 / 15.0, 1.0 / 17.0, 1.0 / 19.0, 1.0 / 21.0, 1.0 / 23.0};
  double p = 1.0 / 25.0;
  for (int j = 11; j >= 0; --j) p = kInvOdd[j] + s2 * p;
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (2.0 * s * p + de * kLn2Lo);
}

// e^x.
double exp(double x) {
  if (x != x) return x;
  if (x > 709.78) return std::numeric_limits<double>::infinity();
  if (x < -745.2) return 0.0;
  const double k = std::floor(x * kInvLn2 + 0.5);
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;  // |r| <= 0.347
  double p = 1.0;
  for (int n = 17; n >= 1; --n) p = 1.0 + r * p / static_cast<double>(n);
  return std::ldexp(p, static_cast<int>(k));
}

// e^x - 1 without cancellation for small |x|.
double expm1(double x) {
  if (x > -0.5 && x < 0.5) {
    double p = 1.0;
    for (int n = 21; n >= 2; --n) p = 1.0 + x * p / static_cast<double>(n);
    return x * p;
  }
  return exp(x) - 1.0;
}

namespace detail {
// sin and cos of |r| <= pi/4 (Taylor, truncation < 1e-20).
double sin_small(double r) {
  const double r2 = r * r;
  double p = 1.0;
  for (int n = 21; n >= 3; n -= 2) p = 1.0 - r2 * p / static_cast<double>(n * (n - 1));
  return r * p;
}
double cos_small(double r) {
  const double r2 = r * r;
  double p = 1.0;
  for (int n = 22; n >= 2; n -= 2) p = 1.0 - r2 * p / static_cast<double>(n * (n - 1));
  return p;
}
// Reduces a phase in cycles to r in [-pi/4, pi/4] and a quadrant 0..3.
double reduce(double cycles, int& quadrant) {
  double c = cycles - std::floor(cycles);  // [0, 1]
  const double c4 = 4.0 * c;               // exact
  const double q = std::floor(c4 + 0.5);   // 0..4
  const double r = (c4 - q) * (kPi / 2.0); // c4 - q exact
  quadrant = static_cast<int>(q) & 3;
  return r;
}
}  // namespace detail

// sin(2 pi cycles), cos(2 pi cycles) for a phase given in cycles (any magnitude; only its fraction counts).
double sin_2pi(double cycles) {
  int q = 0;
  const double r = detail::reduce(cycles, q);
  switch (q) {
    case 0: return detail::sin_small(r);
    case 1: return detail::cos_small(r);
    case 2: return -detail::sin_small(r);
    default: return -detail::cos_small(r);
  }
}
double cos_2pi(double cycles) {
  int q = 0;
  const double r = detail::reduce(cycles, q);
  switch (q) {
    case 0: return detail::cos_small(r);
    case 1: return -detail::sin_small(r);
    case 2: return -detail::cos_small(r);
    default: return detail::sin_small(r);
  }
}

// The fractional part of a * b, in [0, 1), from the exact product (Dekker's two-product, no FMA): phase
// in cycles = f * t stays accurate to ~1e-16 cycles however large t grows.
double frac_of_product(double a, double b) {
  const double p = a * b;
  constexpr double kSplit = 134217729.0;  // 2^27 + 1
  const double ta = kSplit * a;
  const double ah = ta - (ta - a);
  const double al = a - ah;
  const double tb = kSplit * b;
  const double bh = tb - (tb - b);
  const double bl = b - bh;
  const double err = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
  double f = (p - std::floor(p)) + err;
  f -= std::floor(f);
  return f;
}

}  // namespace driftwatch::sim::det
