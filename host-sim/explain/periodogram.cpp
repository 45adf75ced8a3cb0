#include "explain/periodogram.hpp"

#include "explain/golden_section.hpp"
#include "math_constants.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <map>
#include <mutex>
#include <utility>

namespace driftwatch::explain {
namespace {


// In-place iterative radix-2 FFT (size a power of two), forward sign.
void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1U;
    for (; (j & bit) != 0U; bit >>= 1U) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1U) {
    const double ang = -2.0 * kPi / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0, 0.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k];
        const std::complex<double> v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

// |X(f)|^2 by direct summation (f in cycles per sample).
double power_at(const std::vector<double>& x, double f_cyc) {
  const double w = 2.0 * kPi * f_cyc;
  // Recurrence for exp(-i w n), renormalised every 1024 steps against drift.
  std::complex<double> z(1.0, 0.0);
  const std::complex<double> step(std::cos(w), -std::sin(w));
  std::complex<double> s(0.0, 0.0);
  for (std::size_t n = 0; n < x.size(); ++n) {
    s += x[n] * z;
    z *= step;
    if ((n & 1023U) == 1023U) {
      const double nn = static_cast<double>(n + 1);
      z = std::complex<double>(std::cos(w * nn), -std::sin(w * nn));
    }
  }
  return std::norm(s);
}

}  // namespace

SpectralBand band_peak(const std::vector<double>& rate, double tau0_s, double f_lo_hz, double f_hi_hz) {
  SpectralBand out;
  const std::size_t n = rate.size();
  std::size_t len = 4096;
  while (len > 64U && len * 8U > n) len >>= 1U;
  if (n < 8U * len || !(tau0_s > 0.0) || !(f_hi_hz > f_lo_hz)) return out;
  const std::size_t half = len / 2;
  std::vector<double> win(len);
  double w2 = 0.0;
  for (std::size_t i = 0; i < len; ++i) {
    win[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(len));
    w2 += win[i] * win[i];
  }
  std::vector<double> p(half + 1, 0.0);
  std::vector<std::complex<double>> a(len);
  std::size_t segments = 0;
  for (std::size_t s0 = 0; s0 + len <= n; s0 += half) {
    double mean = 0.0;
    for (std::size_t i = 0; i < len; ++i) mean += rate[s0 + i];
    mean /= static_cast<double>(len);
    for (std::size_t i = 0; i < len; ++i) a[i] = std::complex<double>(win[i] * (rate[s0 + i] - mean), 0.0);
    fft(a);
    for (std::size_t k = 0; k <= half; ++k) p[k] += std::norm(a[k]);
    ++segments;
  }
  const double df = 1.0 / (static_cast<double>(len) * tau0_s);
  for (double& v : p) v *= 2.0 * tau0_s / (w2 * static_cast<double>(segments));  // one-sided, unit^2/Hz
  const std::size_t hw = std::max<std::size_t>(8, len / 20);
  std::vector<double> base(half + 1, 0.0);
  std::vector<double> nb;
  for (std::size_t k = 1; k <= half; ++k) {
    const std::size_t a0 = k > hw ? k - hw : 1;
    const std::size_t a1 = std::min(half, k + hw);
    nb.assign(p.begin() + static_cast<std::ptrdiff_t>(a0), p.begin() + static_cast<std::ptrdiff_t>(a1) + 1);
    std::nth_element(nb.begin(), nb.begin() + static_cast<std::ptrdiff_t>(nb.size() / 2), nb.end());
    base[k] = nb[nb.size() / 2];
  }
  const auto k_lo = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(f_lo_hz / df)));
  const auto k_hi = std::min(half - 1, static_cast<std::size_t>(std::floor(f_hi_hz / df)));
  std::size_t j = 0;
  double best = 0.0;
  for (std::size_t k = k_lo; k <= k_hi; ++k) {
    if (base[k] > 0.0 && p[k] / base[k] > best) {
      best = p[k] / base[k];
      j = k;
    }
  }
  if (j == 0U) return out;
  auto excess = [&](std::size_t k) { return std::max(0.0, p[k] - base[k]); };
  const double top = excess(j);
  std::size_t lo = j;
  std::size_t hi = j;
  while (lo > 1U && excess(lo - 1) > top / 2.0) --lo;
  while (hi < half && excess(hi + 1) > top / 2.0) ++hi;
  double m0 = 0.0;
  double m1 = 0.0;
  for (std::size_t k = lo; k <= hi; ++k) {
    m0 += excess(k);
    m1 += excess(k) * static_cast<double>(k);
  }
  std::size_t lo10 = j;
  std::size_t hi10 = j;
  while (lo10 > 1U && excess(lo10 - 1) > top / 10.0) --lo10;
  while (hi10 < half && excess(hi10 + 1) > top / 10.0) ++hi10;
  double power = 0.0;
  for (std::size_t k = lo10; k <= hi10; ++k) power += excess(k) * df;
  out.found = true;
  out.f_hz = m0 > 0.0 ? m1 / m0 * df : static_cast<double>(j) * df;
  out.peak_to_baseline = best;
  out.fwhm_hz = static_cast<double>(hi - lo + 1) * df;
  // Lorentzian h / (1 + ((k - c) / g)^2) on the baseline fitted to the PSD over +-max(5 FWHM, 10) bins of the
  // peak, c the centroid, by the Whittle likelihood of Welch bins (minimise sum p / S + ln S, S = baseline +
  // Lorentzian; a bin's sd is proportional to its mean): h by golden section for each half width g on a log
  // grid of 200 from 0.1 bin to c / 2.
  {
    const double c = m0 > 0.0 ? m1 / m0 : static_cast<double>(j);
    const auto reach = static_cast<std::size_t>(std::max(10.0, 5.0 * static_cast<double>(hi - lo + 1)));
    const std::size_t k0 = j > reach ? std::max<std::size_t>(1, j - reach) : 1;
    const std::size_t k1 = std::min(half, j + reach);
    const double g_lo = 0.1, g_hi = std::max(0.2, c / 2.0);
    auto loglik = [&](double h, double g) {
      double l = 0.0;
      for (std::size_t k = k0; k <= k1; ++k) {
        const double u = (static_cast<double>(k) - c) / g;
        const double sk = base[k] + h / (1.0 + u * u);
        if (!(sk > 0.0)) return -HUGE_VAL;
        l -= p[k] / sk + std::log(sk);
      }
      return l;
    };
    double best_l = -HUGE_VAL, best_g = 0.0;
    for (int gi = 0; gi < 200; ++gi) {
      const double g = g_lo * std::pow(g_hi / g_lo, gi / 199.0);
      const double h = golden_argmax([&](double hh) { return loglik(hh, g); }, 0.0, 4.0 * top, 40);
      const double l = loglik(h, g);
      if (l > best_l) {
        best_l = l;
        best_g = g;
      }
    }
    out.fwhm_lorentz_hz = 2.0 * best_g * df;
  }
  out.resolution_hz = df;
  out.excess_rms = std::sqrt(power);
  return out;
}

ResonanceStart resonance_start(const SpectralBand& b) {
  ResonanceStart r;
  if (!b.found || b.peak_to_baseline < kBandPeakRatio || b.fwhm_hz < kBandMinBins * b.resolution_hz ||
      b.f_hz < kBandMinCentreBins * b.resolution_hz)
    return r;
  r.usable = true;
  r.f0_hz = b.f_hz;
  r.beta0 = kPi * b.fwhm_hz;
  r.sigma0 = b.excess_rms;
  r.beta_lo = r.beta0 / 8.0;
  r.beta_hi = std::fmin(r.beta0 * 8.0, kPi * b.f_hz);
  r.sigma_lo = 1e-6 * b.excess_rms;
  r.sigma_hi = 1e3 * b.excess_rms;
  r.f0_lo_hz = b.f_hz - b.fwhm_hz;
  r.f0_hi_hz = b.f_hz + b.fwhm_hz;
  // 0.0692 f_L^2 - 1.0692 f_V f_L + (f_V^2 - f_G^2) = 0, the smaller root (f_L = f_V when f_G = 0).
  const double fv = b.fwhm_lorentz_hz, fg = kHannFwhmBins * b.resolution_hz;
  const double qa = 0.5346 * 0.5346 - 0.2166, qb = -2.0 * 0.5346 * fv, qc = fv * fv - fg * fg;
  const double disc = qb * qb - 4.0 * qa * qc;
  r.width_hz = qc > 0.0 && disc >= 0.0 ? (-qb - std::sqrt(disc)) / (2.0 * qa) : 0.0;
  r.beta_band = kPi * r.width_hz;
  return r;
}

// What the searches share: the mean-removed record, the Hann periodogram, each local maximum's background
// (NaN: not yet computed) and each refined bin's (f, power).
struct RatePeriodogram::Memo {
  std::mutex mutex;
  bool ready = false;
  std::vector<double> x;       // mean-removed rate
  std::vector<double> p;       // Hann |A_k|^2, k = 0 .. size / 2
  std::size_t size = 0;        // padded FFT length
  double w2 = 0.0;             // sum of the window's squares
  std::vector<double> bg;      // background of bin k; NaN: not computed; 0: none (too few neighbours)
  std::map<std::size_t, std::pair<double, double>> refined;  // best bin -> (f in cycles, power there)
};

RatePeriodogram::RatePeriodogram(const std::vector<double>& rate, double tau0_s)
    : rate_(rate), tau0_s_(tau0_s), memo_(std::make_unique<Memo>()) {}

RatePeriodogram::~RatePeriodogram() = default;

SpectralPeak RatePeriodogram::peak(double f_lo_hz, double f_hi_hz) const {
  SpectralPeak out;
  const std::vector<double>& rate = rate_;
  const double tau0_s = tau0_s_;
  const std::size_t n = rate.size();
  if (n < 16U || !(tau0_s > 0.0) || !(f_hi_hz > f_lo_hz)) return out;
  Memo& m = *memo_;
  const std::lock_guard<std::mutex> lock(m.mutex);
  if (!m.ready) {
    double mean = 0.0;
    for (double v : rate) mean += v;
    mean /= static_cast<double>(n);
    m.x.resize(n);
    for (std::size_t i = 0; i < n; ++i) m.x[i] = rate[i] - mean;
    std::size_t size = 1;
    while (size < 2U * n) size <<= 1U;
    // Hann-windowed periodogram for choosing the peak and measuring the background: its sidelobes fall as k^-6
    // in power, so a strong line does not lift the background median around it (a rectangular window's k^-2
    // leakage did, by ~1.8x at 450x background). The refinement below uses the rectangular window (the
    // maximum-likelihood estimate of f in white noise).
    std::vector<std::complex<double>> a(size, std::complex<double>(0.0, 0.0));
    double w2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double w = 0.5 - 0.5 * std::cos(2.0 * kPi * (static_cast<double>(i) + 0.5) / static_cast<double>(n));
      a[i] = w * m.x[i];
      w2 += w * w;
    }
    fft(a);
    const std::size_t half = size / 2;
    m.p.resize(half + 1);
    for (std::size_t k = 0; k <= half; ++k) m.p[k] = std::norm(a[k]);
    m.size = size;
    m.w2 = w2;
    m.bg.assign(half + 1, NAN);
    m.ready = true;
  }
  const std::vector<double>& x = m.x;
  const std::vector<double>& p = m.p;
  const std::size_t half = m.size / 2;
  const double df_cyc = 1.0 / static_cast<double>(m.size);  // cycles per sample per bin
  const double lo_cyc = std::max(f_lo_hz * tau0_s, 0.0);
  const double hi_cyc = std::min(f_hi_hz * tau0_s, 0.5);
  const auto k_lo = static_cast<std::size_t>(std::ceil(lo_cyc / df_cyc));
  const auto k_hi = static_cast<std::size_t>(std::floor(hi_cyc / df_cyc));
  if (k_lo > k_hi || k_hi > half) return out;
  constexpr std::size_t kHalfWidth = 96;  // padded bins (48 natural bins of 1/T)
  constexpr std::size_t kGuard = 8;       // the Hann main lobe is +-4 padded bins
  // Local background per bin: median over the neighbourhood (a sliding window re-sorted per bin would be
  // O(W log W) each; the range is searched at every bin, fine for the record sizes explain takes).
  double best_ratio = 0.0;
  std::size_t best_k = k_lo;
  double best_bg = 0.0;
  std::vector<double> nb;
  nb.reserve(2 * kHalfWidth);
  // Only local maxima can be the peak: skip the median for the rest.
  for (std::size_t k = std::max<std::size_t>(k_lo, 1); k <= std::min(k_hi, half - 1); ++k) {
    if (!(p[k] >= p[k - 1] && p[k] >= p[k + 1])) continue;
    if (std::isnan(m.bg[k])) {
      nb.clear();
      const std::size_t a0 = k > kHalfWidth ? k - kHalfWidth : 1;
      const std::size_t a1 = std::min(half, k + kHalfWidth);
      for (std::size_t j = a0; j <= a1; ++j)
        if (j + kGuard < k || j > k + kGuard) nb.push_back(p[j]);
      if (nb.size() < 8U) {
        m.bg[k] = 0.0;
      } else {
        std::nth_element(nb.begin(), nb.begin() + static_cast<std::ptrdiff_t>(nb.size() / 2), nb.end());
        // Median of an exponential variable is ln 2 times its mean.
        m.bg[k] = nb[nb.size() / 2] / std::log(2.0);
      }
    }
    const double bg = m.bg[k];
    if (!(bg > 0.0)) continue;
    const double ratio = p[k] / bg;
    if (ratio > best_ratio) {
      best_ratio = ratio;
      best_k = k;
      best_bg = bg;
    }
  }
  if (!(best_ratio > 0.0)) return out;
  // Golden-section refinement within +-1 padded bin.
  auto it = m.refined.find(best_k);
  if (it == m.refined.end()) {
    const double f_best = golden_argmax([&x](double f) { return power_at(x, f); }, (static_cast<double>(best_k) - 1.0) * df_cyc,
                                   (static_cast<double>(best_k) + 1.0) * df_cyc, 40);
    it = m.refined.emplace(best_k, std::make_pair(f_best, power_at(x, f_best))).first;
  }
  const double f_cyc = it->second.first;
  const double pk = it->second.second;
  const double nd = static_cast<double>(n);
  out.found = true;
  out.f_hz = f_cyc / tau0_s;
  out.amplitude = 2.0 * std::sqrt(pk) / nd;
  out.peak_to_background = best_ratio;
  // Hann periodogram of white noise of variance s2: mean s2 sum w^2.
  const double s2 = best_bg / m.w2;
  const double a2 = out.amplitude * out.amplitude;
  out.f_stderr_hz = a2 > 0.0 ? std::sqrt(24.0 * s2 / (a2 * nd * nd * nd)) / (2.0 * kPi * tau0_s) : 0.0;
  return out;
}

SpectralPeak spectral_peak(const std::vector<double>& rate, double tau0_s, double f_lo_hz, double f_hi_hz) {
  return RatePeriodogram(rate, tau0_s).peak(f_lo_hz, f_hi_hz);
}

}  // namespace driftwatch::explain
