#include "stats/chi2.hpp"
#include "math_constants.hpp"

#include <cmath>
#include <limits>

namespace driftwatch::stats {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = 1e-16;
constexpr int kMaxTerms = 200000;  // enough for a <= 1e5 (about 10 sqrt(a) terms are needed near x ~ a)
constexpr double kCornishFisherDof = 1e5;
constexpr double kTiny = 1e-300;

constexpr double kStirlingFrom = 20.0;

// Stirling remainder lnGamma(a) - [(a - 1/2) ln a - a + ln(2 pi)/2] (A&S 6.1.41), truncation < 2e-15
// for a >= 20.
double stirling_remainder(double a) {
  const double a2 = a * a;
  return (1.0 / 12.0 - (1.0 / 360.0 - (1.0 / 1260.0 - 1.0 / (1680.0 * a2)) / a2) / a2) / a;
}

// ln Gamma(a) for a > 0, without std::lgamma (which writes the global `signgam`; the core keeps no
// global state). Lanczos (g = 7, 9 terms, ~1e-15 relative) below 20, Stirling above.
double log_gamma(double a) {
  if (a >= kStirlingFrom) return (a - 0.5) * std::log(a) - a + 0.5 * std::log(2.0 * kPi) + stirling_remainder(a);
  if (a < 0.5) return log_gamma(a + 1.0) - std::log(a);
  static constexpr double c[9] = {0.99999999999980993,  676.5203681218851,     -1259.1392167224028,
                                  771.32342877765313,   -176.61502916214059,   12.507343278686905,
                                  -0.13857109526572012, 9.9843695780195716e-6, 1.5056327351493116e-7};
  const double z = a - 1.0;
  double sum = c[0];
  for (int i = 1; i < 9; ++i) sum += c[i] / (z + static_cast<double>(i));
  const double t = z + 7.5;
  return 0.5 * std::log(2.0 * kPi) + (z + 0.5) * std::log(t) - t + std::log(sum);
}

// ln(x^a e^-x / Gamma(a)): the common prefactor of the series and the continued fraction.
double log_prefactor(double a, double x) {
  if (a < kStirlingFrom) return a * std::log(x) - x - log_gamma(a);
  // a ln x - x - lgamma(a) = a (ln(1+t) - t) + [a ln a - a - lgamma(a)], t = (x - a) / a;
  // the bracket is -1/2 ln(2 pi / a) - (Stirling remainder) (A&S 6.1.41), so nothing large cancels.
  const double t = (x - a) / a;
  return a * (std::log1p(t) - t) + 0.5 * std::log(a / (2.0 * kPi)) - stirling_remainder(a);
}

// Series for P(a, x), valid and fast for x < a + 1 (A&S 6.5.29).
double p_series(double a, double x) {
  double term = 1.0 / a;
  double sum = term;
  for (int n = 1; n < kMaxTerms; ++n) {
    term *= x / (a + static_cast<double>(n));
    sum += term;
    if (term < sum * kEps) break;
  }
  return sum * std::exp(log_prefactor(a, x));
}

// Continued fraction for Q(a, x), valid for x >= a + 1 (A&S 6.5.31, modified Lentz).
double q_fraction(double a, double x) {
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < kMaxTerms; ++i) {
    const double an = -static_cast<double>(i) * (static_cast<double>(i) - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < kEps) break;
  }
  return std::exp(log_prefactor(a, x)) * h;
}

bool valid_ax(double a, double x) { return std::isfinite(a) && a > 0.0 && !(x < 0.0) && !std::isnan(x); }

// Cornish-Fisher expansion of the chi-square quantile, A&S 26.4.18.
double chi2_cornish_fisher(double p, double dof) {
  const double x = normal_quantile(p);
  const double s = std::sqrt(2.0 * dof);
  const double x2 = x * x;
  return dof + s * x + 2.0 / 3.0 * (x2 - 1.0) + x * (x2 - 7.0) / (9.0 * s) -
         (6.0 * x2 * x2 + 14.0 * x2 - 32.0) / (405.0 * dof) +
         x * (9.0 * x2 * x2 + 256.0 * x2 - 433.0) / (4860.0 * dof * s);
}

}  // namespace

double normal_quantile(double p) {
  if (!(p > 0.0 && p < 1.0)) return kNaN;
  // Acklam's rational approximation (relative error 1.15e-9) ...
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x = 0.0;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // ... refined by Halley steps on the exact CDF 0.5 erfc(-x / sqrt 2), in the tail where it is small.
  for (int i = 0; i < 2; ++i) {
    const double e = (x < 0.0) ? 0.5 * std::erfc(-x / std::sqrt(2.0)) - p      // CDF(x) - p
                               : (1.0 - p) - 0.5 * std::erfc(x / std::sqrt(2.0));
    const double u = e * std::sqrt(2.0 * kPi) * std::exp(0.5 * x * x);
    x = x - u / (1.0 + 0.5 * x * u);
  }
  return x;
}

double gamma_p(double a, double x) {
  if (!valid_ax(a, x)) return kNaN;
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  return (x < a + 1.0) ? p_series(a, x) : 1.0 - q_fraction(a, x);
}

double gamma_q(double a, double x) {
  if (!valid_ax(a, x)) return kNaN;
  if (x == 0.0) return 1.0;
  if (std::isinf(x)) return 0.0;
  return (x < a + 1.0) ? 1.0 - p_series(a, x) : q_fraction(a, x);
}

double chi2_cdf(double x, double dof) {
  if (!(dof > 0.0) || std::isnan(x)) return kNaN;
  if (x <= 0.0) return 0.0;
  return gamma_p(0.5 * dof, 0.5 * x);
}

double chi2_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof)) return kNaN;
  if (dof > kCornishFisherDof) return chi2_cornish_fisher(p, dof);
  const double a = 0.5 * dof;
  const bool upper = p > 0.5;  // solve on Q where it is the smaller tail
  const double target = upper ? 1.0 - p : p;

  // Start: Wilson-Hilferty (A&S 26.4.17); for small dof and p the small-x limit P ~ x^a / Gamma(a + 1).
  const double h = 2.0 / (9.0 * dof);
  const double wh = 1.0 - h + normal_quantile(p) * std::sqrt(h);
  double x = dof * wh * wh * wh;  // chi-square value
  const double small_x = 2.0 * std::exp((std::log(p) + log_gamma(a + 1.0)) / a);
  if (!(x > 0.0) || (dof < 2.0 && small_x < x)) x = small_x;
  if (!(x > 0.0) || !std::isfinite(x)) x = dof;

  double lo = 0.0;
  double hi = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 200; ++it) {
    const double xh = 0.5 * x;
    // f = CDF(x) - p, computed from the smaller tail.
    const double f = upper ? target - gamma_q(a, xh) : gamma_p(a, xh) - target;
    if (f == 0.0) return x;
    if (f < 0.0) lo = x; else hi = x;
    const double pdf = std::exp(log_prefactor(a, xh)) / x;  // d CDF / dx
    double xn = x;
    if (pdf > 0.0 && std::isfinite(pdf)) {
      double step = f / pdf;
      const double curv = 0.5 * ((a - 1.0) / xh - 1.0);  // pdf' / pdf
      const double denom = 1.0 - 0.5 * step * curv;
      if (denom > 0.5 && denom < 2.0) step /= denom;  // Halley, when well conditioned
      xn = x - step;
    }
    if (!(xn > lo && xn < hi)) xn = std::isinf(hi) ? 2.0 * x + 1.0 : 0.5 * (lo + hi);
    if (std::fabs(xn - x) <= 4e-16 * x) return xn;
    x = xn;
    if (hi - lo <= 4e-16 * x) return x;
  }
  return x;
}

double chi2_quantile_fast(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof)) return kNaN;
  if (dof < kChi2FastHalleyDof) return chi2_quantile(p, dof);
  const double x = chi2_cornish_fisher(p, dof);
  if (dof >= kChi2FastCfDof || !(x > 0.0)) return x > 0.0 ? x : chi2_quantile(p, dof);
  // One Halley step on CDF(x) - p (from the smaller tail), as in chi2_quantile().
  const double a = 0.5 * dof;
  const double xh = 0.5 * x;
  const double f = p > 0.5 ? (1.0 - p) - gamma_q(a, xh) : gamma_p(a, xh) - p;
  const double pdf = std::exp(log_prefactor(a, xh)) / x;
  if (!(pdf > 0.0) || !std::isfinite(pdf)) return chi2_quantile(p, dof);
  const double step = f / pdf;
  const double denom = 1.0 - 0.5 * step * 0.5 * ((a - 1.0) / xh - 1.0);
  return denom > 0.5 && denom < 2.0 ? x - step / denom : chi2_quantile(p, dof);
}

double chi2_quantile_stable32(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof)) return kNaN;
  if (dof <= 100.0) return chi2_quantile(p, dof);
  // A&S 26.2.22: upper-tail normal quantile for 0 < q <= 0.5, with Stable32's a1 = 0.27601.
  const auto xp = [](double q) {
    const double t = std::sqrt(std::log(1.0 / (q * q)));
    return t - (2.30753 + 0.27601 * t) / (1.0 + 0.99229 * t + 0.04481 * t * t);
  };
  const double q = 1.0 - p;
  const double z = (q <= 0.5) ? xp(q) : -xp(p);
  const double h = 2.0 / (9.0 * dof);
  const double w = 1.0 - h + z * std::sqrt(h);
  return dof * w * w * w;  // A&S 26.4.17
}

}  // namespace driftwatch::stats
