#include "explain/window_means.hpp"

#include "explain/golden_section.hpp"
#include "math_constants.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

namespace driftwatch::explain {
namespace {


// Maximum over ln amplitude of lnl(amplitude): grid at 0.25 decades over [lo, hi] decades of `ref`, then
// golden-section around the best grid point.
double max_over_amplitude(double ref, int lo_dec, int hi_dec, const std::function<double(double)>& lnl,
                          double* best_amp) {
  double best = -HUGE_VAL;
  double best_l = 0.0;
  const double step = 0.25 * std::log(10.0);
  for (double l = lo_dec * std::log(10.0); l <= hi_dec * std::log(10.0) + 1e-9; l += step) {
    const double v = lnl(ref * std::exp(l));
    if (v > best) {
      best = v;
      best_l = l;
    }
  }
  if (!std::isfinite(best)) return best;
  const double lm = golden_argmax([&](double l) { return lnl(ref * std::exp(l)); }, best_l - step, best_l + step, 24);
  const double vm = lnl(ref * std::exp(lm));
  if (vm > best) {
    best = vm;
    best_l = lm;
  }
  if (best_amp != nullptr) *best_amp = ref * std::exp(best_l);
  return best;
}

// Covariance of window means of a unit Brownian motion from 0 (K = 1).
std::vector<double> brownian_cov(std::size_t w, double tw) {
  std::vector<double> c(w * w);
  for (std::size_t i = 0; i < w; ++i)
    for (std::size_t j = 0; j < w; ++j) {
      const double a = static_cast<double>(std::min(i, j)) * tw;
      c[i * w + j] = (i == j) ? a + tw / 3.0 : a + tw / 2.0;
    }
  return c;
}

// Covariance of window means of a unit-variance Gauss-Markov process with rate beta.
std::vector<double> gm_cov(std::size_t w, double tw, double beta) {
  const double b = beta * tw;
  const double em = std::exp(-b);
  const double diag = 2.0 * (b - 1.0 + em) / (b * b);
  const double off = (1.0 - em) * (1.0 - em) / (b * b);
  std::vector<double> c(w * w);
  for (std::size_t i = 0; i < w; ++i)
    for (std::size_t j = 0; j < w; ++j) {
      const std::size_t k = i > j ? i - j : j - i;
      c[i * w + j] = k == 0U ? diag : off * std::exp(-b * static_cast<double>(k - 1U));
    }
  return c;
}

std::vector<double> scaled_plus_noise(const std::vector<double>& unit, double amp, double noise, std::size_t w) {
  std::vector<double> c(unit.size());
  for (std::size_t q = 0; q < c.size(); ++q) c[q] = amp * unit[q];
  for (std::size_t i = 0; i < w; ++i) c[i * w + i] += noise;
  return c;
}

}  // namespace

std::vector<double> window_means(const std::vector<double>& rate, std::size_t windows) {
  std::vector<double> mu(windows, 0.0);
  if (windows == 0U) return mu;
  const std::size_t len = rate.size() / windows;
  if (len == 0U) return mu;
  for (std::size_t w = 0; w < windows; ++w) {
    double s = 0.0;
    for (std::size_t k = w * len; k < (w + 1) * len; ++k) s += rate[k];
    mu[w] = s / static_cast<double>(len);
  }
  return mu;
}

double profiled_lnl(const std::vector<double>& mu, std::vector<double> a) {
  const std::size_t w = mu.size();
  for (std::size_t j = 0; j < w; ++j) {
    double d = a[j * w + j];
    for (std::size_t k = 0; k < j; ++k) d -= a[j * w + k] * a[j * w + k];
    if (!(d > 0.0)) return -HUGE_VAL;
    d = std::sqrt(d);
    a[j * w + j] = d;
    for (std::size_t i = j + 1; i < w; ++i) {
      double s = a[i * w + j];
      for (std::size_t k = 0; k < j; ++k) s -= a[i * w + k] * a[j * w + k];
      a[i * w + j] = s / d;
    }
  }
  std::vector<double> ym(w), y1(w);
  for (std::size_t i = 0; i < w; ++i) {
    double sm = mu[i], s1 = 1.0;
    for (std::size_t k = 0; k < i; ++k) {
      sm -= a[i * w + k] * ym[k];
      s1 -= a[i * w + k] * y1[k];
    }
    ym[i] = sm / a[i * w + i];
    y1[i] = s1 / a[i * w + i];
  }
  double s11 = 0.0, s1m = 0.0, smm = 0.0, logdet = 0.0;
  for (std::size_t i = 0; i < w; ++i) {
    s11 += y1[i] * y1[i];
    s1m += y1[i] * ym[i];
    smm += ym[i] * ym[i];
    logdet += 2.0 * std::log(a[i * w + i]);
  }
  const double q = smm - s1m * s1m / s11;
  return -0.5 * q - 0.5 * logdet - 0.5 * static_cast<double>(w) * std::log(2.0 * kPi);
}

StepVsRrw step_vs_rrw(const std::vector<double>& rate, double tau0, double noise, double step_at_s) {
  StepVsRrw t;
  const std::size_t w_count = 32;
  const std::size_t len = rate.size() / w_count;
  if (len < 4U || !(noise > 0.0)) return t;
  const double tw = static_cast<double>(len) * tau0;
  const std::vector<double> mu = window_means(rate, w_count);
  // Step: mu = c + s h_w; white noise of variance `noise`.
  {
    double sh = 0.0, shh = 0.0, sm = 0.0, smh = 0.0;
    std::vector<double> h(w_count);
    for (std::size_t w = 0; w < w_count; ++w) {
      const double a = static_cast<double>(w) * tw;
      h[w] = std::min(1.0, std::max(0.0, (a + tw - step_at_s) / tw));
      sh += h[w];
      shh += h[w] * h[w];
      sm += mu[w];
      smh += mu[w] * h[w];
    }
    const double n = static_cast<double>(w_count);
    const double det = n * shh - sh * sh;
    double c = sm / n;
    double s = 0.0;
    if (std::fabs(det) > 1e-12) {
      s = (n * smh - sh * sm) / det;
      c = (sm - s * sh) / n;
    }
    double rss = 0.0;
    for (std::size_t w = 0; w < w_count; ++w) rss += (mu[w] - c - s * h[w]) * (mu[w] - c - s * h[w]);
    t.lnl_step = -0.5 * rss / noise - 0.5 * n * std::log(2.0 * kPi * noise);
  }
  // Rate random walk: K^2 on a grid of 0.1 decades over 10^-4..10^8 of the scale at which the walk matches
  // the noise in one window.
  {
    const std::vector<double> unit = brownian_cov(w_count, tw);
    double best = -HUGE_VAL;
    const double k2_ref = noise / tw;
    for (int g = -40; g <= 80; ++g) {
      const double k2 = k2_ref * std::pow(10.0, g / 10.0);
      best = std::max(best, profiled_lnl(mu, scaled_plus_noise(unit, k2, noise, w_count)));
    }
    t.lnl_rrw = best;
  }
  t.valid = std::isfinite(t.lnl_step) && std::isfinite(t.lnl_rrw);
  return t;
}

GmVsRrw gm_vs_rrw(const std::vector<double>& rate, double tau0, double noise_gm, double noise_rrw) {
  GmVsRrw t;
  const std::size_t w_count = 64;
  const std::size_t len = rate.size() / w_count;
  if (len < 4U || !(noise_gm > 0.0) || !(noise_rrw > 0.0)) return t;
  const double tw = static_cast<double>(len) * tau0;
  const double duration = tw * static_cast<double>(w_count);
  const std::vector<double> mu = window_means(rate, w_count);
  {
    const std::vector<double> unit = brownian_cov(w_count, tw);
    t.lnl_rrw = max_over_amplitude(noise_rrw / tw, -4, 8,
                                   [&](double k2) { return profiled_lnl(mu, scaled_plus_noise(unit, k2, noise_rrw, w_count)); },
                                   nullptr);
  }
  // beta over 0.1 / T .. 10 / Tw, 0.1 decades (beyond 10 / Tw the window means of a Gauss-Markov rate are
  // white: the noise term).
  t.lnl_gm = -HUGE_VAL;
  const double b_lo = 0.1 / duration, b_hi = 10.0 / tw;
  for (double l = std::log10(b_lo); l <= std::log10(b_hi) + 1e-9; l += 0.1) {
    const double beta = std::pow(10.0, l);
    const std::vector<double> unit = gm_cov(w_count, tw, beta);
    double s2 = 0.0;
    const double v = max_over_amplitude(noise_gm, -4, 8,
                                        [&](double a) { return profiled_lnl(mu, scaled_plus_noise(unit, a, noise_gm, w_count)); },
                                        &s2);
    if (v > t.lnl_gm) {
      t.lnl_gm = v;
      t.beta = beta;
      t.sigma = std::sqrt(s2);
    }
  }
  t.valid = std::isfinite(t.lnl_gm) && std::isfinite(t.lnl_rrw);
  return t;
}

}  // namespace driftwatch::explain
