// driftlab characterise, the analysis of one axis: the overlapping Allan deviation with Greenhall-Riley
// intervals (io/sf_batch.hpp, core/stats), the IEEE Std 952 parameters from the fit of a model set (default
// `sensor`: filtered_arw + bias_instability + rrw + bias, so the sensor's output filter takes the first
// octaves instead of biasing the white noise), the classic slope read-offs of the same Allan deviation, the
// filter found and the verdict (fit/verdict.hpp). Gyro axes (rate, rad/s) and accelerometer axes
// (acceleration, m/s^2) go through the same steps: the structure functions of the integrated quantity (angle,
// velocity) and the same fit; only names and display units differ (docs/characterise.md).
//
// The classic read-offs (IEEE Std 952 Annex C slope lines on sigma(tau)):
//   white noise    N = sigma(1 s)                         (the -1/2 line read at tau = 1 s)
//   flicker floor  B = sigma_min / sqrt(2 ln 2 / pi) = sigma_min / 0.664, sigma_min on the table from 1 s to T/9
//   random walk    K = min over tau >= tau_min of sigma(tau) sqrt(3 / tau)   (the +1/2 line sigma = K sqrt(tau/3)
//                  read at tau = 3 s, tangent from below: every point lies on or above it; an upper bound
//                  when sigma never rises after tau_min, flagged `bound_only`)
//
// A tone (a spectral line of the rate: vibration, a mechanical resonance's drive) is looked for where the fit
// of the set is a misfit (ToneSearch::kAuto; kAlways: on every axis), in the rate's periodogram (explain/periodogram.hpp): a peak at least kTonePeakRatio times its local background median, far
// above the largest of the n/2 noise bins (|X|^2 / median is exponential / ln 2: ~20 for 10^6 samples). It
// then joins the fitted set as a `sinusoid` with f held at the periodogram's (which resolves f to a fraction of
// 1/record, the structure functions only to a half-octave) and is kept when it lowers chi2 by more than
// kToneChi2Gain * the fit's chi2 scale (one parameter more; the fit's chi2 is ~scale * chi2(edof)).
// Amplitudes of a tone, SI (docs/characterise.md "Tone"):
//   A_fit      the model's sinusoid A (model/structure_function.hpp): the continuous rate whose interval averages
//              over tau0 are the samples, after the output filter
//   A          = A_fit / |H(f)|, H(f) = sinc(pi f T) the output filter of filtered_arw (Eq. 8: the filter
//              multiplies the line's power A^2/2 by |H|^2): the tone the sensor senses, where N is stated too
//   A_samples  = A_fit sinc(pi f tau0): the tone's amplitude in the rate samples (what a periodogram reads)
// A resonance (a damped mode: a narrow band, wider than a line) is looked for with the tone, in the rate's Welch PSD
// (explain/periodogram.hpp band_peak): a band at least kBandPeakRatio above its broad baseline and wider than
// kBandMinBins Welch bins at half power. It joins the fitted set as a `resonance` with f0 held at the band's centroid
// (or fitted within +-FWHM of it where that lowers chi2 by more than kToneChi2Gain * scale) and beta within 8x
// of pi * FWHM (the half-power width of its Lorentzian is beta / pi Hz), and is kept when
// it lowers chi2 by more than kToneChi2Gain * scale (against the tone's fit where a tone was kept: the lower
// chi2 wins). Reported, SI: sigma_fit (the model's, after the output filter), sigma = sigma_fit / |H(f0)| (the
// narrow band's power is multiplied by |H(f0)|^2, as a tone's), f0, beta, Q = pi f0 / beta.
// Host code (std::vector, exceptions); pure apart from its arguments, so axes run on several threads.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "driftlab/fit_run.hpp"
#include "explain/periodogram.hpp"
#include "fit/fit.hpp"
#include "io/input_options.hpp"
#include "io/recording.hpp"
#include "io/time_axis.hpp"
#include "io/units.hpp"
#include "model/components.hpp"

namespace driftwatch::host {

enum class SensorKind { kGyro, kAccelerometer };

// One row of the Allan table, SI (rad/s or m/s^2); lo/hi the 68.3 % Greenhall-Riley interval.
struct AllanPoint {
  double tau_s = 0.0;
  double adev = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  double edf = 0.0;
  std::uint64_t count = 0;
};

// A fitted IEEE Std 952 parameter, SI, with the tau range it rests on: the taus of the Allan table where its
// component holds at least a third of the model's sigma^2 (else the tau of its largest share, `peak_share`).
struct Parameter {
  bool present = false;      // its component is in the model set
  bool unresolved = false;   // the data cannot tell it from 0 (value 0, stderr inf)
  double value = 0.0;
  double stderr_si = 0.0;
  double tau_lo_s = 0.0;
  double tau_hi_s = 0.0;
  double peak_share = 0.0;
};

struct Classic {
  bool have_sigma_1s = false;
  double sigma_1s = 0.0;        // N read-off, SI unit * sqrt(s) (= sigma(1 s) in SI units)
  double tau_min_s = 0.0;
  double sigma_min = 0.0;
  double bias_instability = 0.0;  // sigma_min / 0.664
  bool have_rw = false;
  bool rw_bound_only = false;
  double rw = 0.0;              // K read-off, SI / sqrt(s)
  double rw_tau_s = 0.0;        // where the +1/2 line touches
};

// The tone search and, when a tone is kept, its fitted amplitudes (see above).
struct Tone {
  bool searched = false;
  double peak_f_hz = 0.0;           // the periodogram's strongest peak (ratio to its background)
  double peak_f_stderr_hz = 0.0;    // Cramer-Rao bound (explain/periodogram.hpp)
  double peak_ratio = 0.0;
  double peak_amplitude = 0.0;      // SI, 2 |X(f)| / n of the samples
  bool tried = false;               // peak_ratio >= kTonePeakRatio: fitted with the sinusoid
  double chi2_dof_without = 0.0;    // the fit without it
  double chi2_dof_with = 0.0;
  bool present = false;             // kept (lowered chi2 by more than kToneChi2Gain * scale)
  double f_hz = 0.0;
  double amplitude = 0.0;           // A (filter input), SI
  double amplitude_stderr = 0.0;
  double amplitude_fit = 0.0;       // A_fit
  double amplitude_samples = 0.0;   // A_samples
  double filter_gain = 1.0;         // |H(f)|
};

// The resonance search and, when one is kept, its fitted parameters (see above).
struct Resonance {
  bool searched = false;
  double band_f_hz = 0.0;         // the Welch band's centroid
  double band_ratio = 0.0;        // its peak PSD / baseline
  double band_fwhm_hz = 0.0;
  double band_resolution_hz = 0.0;
  double band_rms = 0.0;          // SI, the excess above the baseline
  bool tried = false;             // ratio >= kBandPeakRatio and wider than a line: fitted
  double chi2_dof_without = 0.0;  // the fit it competed with (the set's, or the set's with the tone)
  double chi2_dof_with = 0.0;
  bool present = false;
  double f0_hz = 0.0;
  double f0_stderr_hz = 0.0;     // 0 where f0 is held at the band's centroid
  bool f0_fitted = false;
  double beta = 0.0;              // 1/s
  double beta_stderr = 0.0;
  double q = 0.0;                 // pi f0 / beta
  double sigma = 0.0;             // SI, before the output filter
  double sigma_stderr = 0.0;
  double sigma_fit = 0.0;         // the model's (after the filter)
  double filter_gain = 1.0;       // |H(f0)|
};

inline constexpr double kTonePeakRatio = 30.0;
using explain::kBandMinBins;
using explain::kBandPeakRatio;
inline constexpr double kToneChi2Gain = 9.0;

struct AxisResult {
  std::string source;
  std::string column;
  SensorKind kind = SensorKind::kGyro;
  const io::Unit* unit = nullptr;
  std::string unit_from;
  std::size_t samples = 0;
  std::size_t missing = 0;
  double tau0_s = 0.0;
  bool timed = false;       // the rate came from a time column (--time-column): time_axis holds it, gaps, jitter
  io::TimeAxis time_axis;
  std::vector<AllanPoint> allan;
  fit::FitResult fit;
  fit::FitStatus fit_status = fit::FitStatus::kOk;
  FitVerdict verdict;
  // The parameters by role, SI: white noise N (filtered_arw or arw), flicker B, random walk K, ramp a2,
  // quantisation q, bias a1; the filter's window T = 1 / inv_T.
  Parameter white, flicker, walk, ramp, quant, bias;
  Parameter filter_window;  // T_s, from filtered_arw's inv_T (its stderr by the delta method)
  // The IEEE Std 952 read-off applied to the fitted curve: the minimum of the model's sigma(tau) over the
  // classic range (1 s to T/9) divided by 0.664, at tau_lo_s = tau_hi_s. Its stderr from the components' shares
  // of sigma^2 there and their relative stderrs (d ln sigma / d ln p = share_p), correlations ignored.
  Parameter floor;
  Tone tone;
  Resonance resonance;
  Classic classic;
};

// What characterise needs for one axis (the shared input options give tau0, orders, taus, overlap).
struct AxisJob {
  const io::Recording* recording = nullptr;
  std::size_t column = 0;      // index into recording->columns
  SensorKind kind = SensorKind::kGyro;
  std::string unit_option;     // --unit or --accel-unit ("" = from the column name)
  std::size_t input = 0;       // index of its INPUT on the command line
  const io::TimeAxis* time_axis = nullptr;  // the recording's, with --time-column (options.tau0_s is its tau0)
};

enum class ToneSearch { kAuto, kAlways, kOff };

// Throws InputError / UsageError naming the source and column.
AxisResult characterise_axis(const AxisJob& job, const io::InputOptions& options, const fit::ComponentSet& set,
                             ToneSearch tone = ToneSearch::kAuto);

// The model's Allan deviation at tau (SI): sqrt(D^2 / (2 tau^2)) of the fitted parameters; NaN where the model
// has no stationary D^2.
double model_adev(const model::Params& params, double tau_s);

// The Allan table's taus, as multiples m of tau0: 10 per decade from 1 sample, the samples nearest 1 s and 3 s
// (the classic read-offs), up to a quarter of the record.
std::vector<std::uint32_t> allan_m_grid(std::size_t samples, double tau0_s);

}  // namespace driftwatch::host
