// A sinusoid's frequency from the rate's periodogram (explain.hpp, step 4). The structure functions place a
// sinusoid only within about a half-octave of tau (its bump at tau ~ 0.37/f); the periodogram of the rate
// resolves f to a fraction of 1/T. Used to hold the sinusoid's f in explain's fits.
//
// Peak: |X(f)|^2 of the mean-removed rate, X(f) = sum_n x_n exp(-2 pi i f n tau0), on a 2x zero-padded FFT
// grid, the bin with the largest ratio to its local background (median of |X|^2 over +-64 padded bins, the
// central +-4 left out: the rate's PSD is coloured, so a raw maximum would favour the noisiest band), then
// refined by golden-section search of |X(f)|^2 (direct sums) within +-1 padded bin.
// Amplitude: A = 2 |X(f)| / n. Frequency standard error: the Cramer-Rao bound for a sinusoid in white noise,
// var(f) = 24 sigma^2 / (A^2 n^3 (2 pi tau0)^2) (Kay 1993, Eq. 3.41, omega -> f), with sigma^2 = background / sum w^2
// the local noise variance per sample.
#pragma once

#include <memory>
#include <vector>

namespace driftwatch::explain {

struct SpectralPeak {
  bool found = false;
  double f_hz = 0.0;
  double amplitude = 0.0;      // same unit as the input rate
  double f_stderr_hz = 0.0;
  double peak_to_background = 0.0;
};

// The strongest peak (by ratio to its local background) with f in [f_lo_hz, f_hi_hz]; found = false when the
// record is shorter than 16 samples or the range holds no bin. Cost: an FFT of 2x the record (padded to a
// power of two), a median per local maximum in the range and 41 direct sums for the refinement.
SpectralPeak spectral_peak(const std::vector<double>& rate, double tau0_s, double f_lo_hz, double f_hi_hz);

// The same searches over one record, several ranges: its FFT, each bin's background and each refinement
// are computed once, at the first search that needs them, and kept (memory: ~56 bytes per sample). peak()
// returns what spectral_peak() does for the same record and range, bit for bit, and may be called from
// several threads (one search at a time). The record is referred to, not copied: it must outlive this.
class RatePeriodogram {
 public:
  RatePeriodogram(const std::vector<double>& rate, double tau0_s);
  ~RatePeriodogram();
  RatePeriodogram(const RatePeriodogram&) = delete;
  RatePeriodogram& operator=(const RatePeriodogram&) = delete;
  SpectralPeak peak(double f_lo_hz, double f_hi_hz) const;

 private:
  struct Memo;
  const std::vector<double>& rate_;
  double tau0_s_;
  std::unique_ptr<Memo> memo_;
};

// A narrow-band excess (a resonance) in the rate's Welch PSD: Hann segments of L = 2^k <= min(4096, n/8) samples,
// half overlap, one-sided (unit^2/Hz); its broad baseline the median over +-L/20 bins (+-5 % of the sample rate);
// the bin of largest PSD / baseline in [f_lo_hz, f_hi_hz]; the band around it where the excess PSD - baseline
// stays above half its peak (FWHM, whole bins; a line is the Hann main lobe, ~1.5 bins) and the excess power
// summed where it is above a tenth of the peak. Cost: n/L FFTs of L, plus 2L/20 per bin for the medians.
struct SpectralBand {
  bool found = false;
  double f_hz = 0.0;           // centroid of the excess over the half-power band
  double peak_to_baseline = 0.0;
  double fwhm_hz = 0.0;
  double fwhm_lorentz_hz = 0.0; // 2 g of a Lorentzian fitted to the excess around the peak (periodogram.cpp)
  double resolution_hz = 0.0;  // 1 / (L tau0)
  double excess_rms = 0.0;     // same unit as the rate
};
SpectralBand band_peak(const std::vector<double>& rate, double tau0_s, double f_lo_hz, double f_hi_hz);

// A resonance's start values and fit bounds from a band (shared by characterise's resonance search and explain's
// resonance candidate). The band is a resonance only when it stands kBandPeakRatio above its baseline, is wider
// than kBandMinBins Welch bins at half power (a line is the Hann main lobe, at most 2 whole bins) and lies
// above kBandMinCentreBins bins (below, the baseline's median window reaches 0 Hz). The rate's PSD of the
// resonance (core/model/rate_psd.hpp) is a Lorentzian of half-power width beta / pi Hz around f0 of total
// power sigma^2, so: f0 at the band's centroid, beta0 = pi FWHM, sigma0 = the excess rms. Bounds: beta within
// 8x of beta0 and at most pi f0 (Q = pi f0 / beta >= 1: a band, not a broad hump), sigma within 1e-6..1e3 of
// sigma0, f0 (when fitted) within +-FWHM of the centroid: the structure functions sample the oscillation on an
// octave ladder, coarsely, so f0 stays held at the centroid unless freeing it within that range fits better.
// width_hz: the Lorentzian's own half-power width, the fitted Lorentzian's FWHM with the Hann window's main lobe
// (kHannFwhmBins) taken out by the Voigt approximation f_V = 0.5346 f_L + sqrt(0.2166 f_L^2 + f_G^2)
// (Olivero & Longbothum 1977, 0.02 % accurate; the main lobe taken as a Gaussian of FWHM f_G) solved for f_L;
// beta_band = pi width_hz. The structure functions of the angle cannot measure beta where 1/beta is long: the
// mode's D^N is (sigma / w0)^2-sized and oscillating for tau < 1/beta, and at tau ~ 1/beta the white rate
// dominates (explain holds beta at beta_band, as it holds a sinusoid's f at the periodogram's).
inline constexpr double kHannFwhmBins = 1.44;
inline constexpr double kBandPeakRatio = 3.0;
inline constexpr double kBandMinBins = 3.0;
inline constexpr double kBandMinCentreBins = 40.0;
struct ResonanceStart {
  bool usable = false;  // the band passes the three tests above
  double f0_hz = 0.0, beta0 = 0.0, sigma0 = 0.0;
  double beta_lo = 0.0, beta_hi = 0.0;
  double sigma_lo = 0.0, sigma_hi = 0.0;
  double f0_lo_hz = 0.0, f0_hi_hz = 0.0;
  double width_hz = 0.0, beta_band = 0.0;
};
ResonanceStart resonance_start(const SpectralBand& band);

}  // namespace driftwatch::explain
