// driftsim synthesis: exact, streaming, seeded generators of gyro drift-rate samples for every model
// component of core/model/components.hpp, plus a temperature channel and sensor effects.
//
// What a Synth produces. Sample k = 1, 2, ... covers the interval (t_{k-1}, t_k], t_k = k * tau0. Before
// sensor effects, y_k (rad/s) is the exact average of the continuous drift rate Omega(t) over that interval,
//     y_k = (Phi(t_k) - Phi(t_{k-1})) / tau0,
// so the integrated angle x_k = tau0 * sum_{i<=k} y_i (x_0 = 0) equals Phi(t_k) - Phi(0) exactly (up to
// double rounding): the structure functions of the generated data are the model's D^N(m tau0) with no
// discretisation error (Eq. 3-5). Angle processes (white_angle, gm_angle) enter as their first difference
// divided by tau0. Components (SI parameters, names from model::kComponents; docs/driftsim.md has the
// exact discrete-time definitions and the accuracy of each):
//   bias a1, ramp a2, poly a3 a4      Eq. 1 polynomial rate, exact interval averages (t from the sample index)
//   white_angle q                     angle w_k iid N(0, q^2); D^N = C(2N, N) q^2
//   arw N                             white rate, two-sided PSD N^2: y_k = N / sqrt(tau0) * g_k (Eq. 12)
//   gm_angle sigma alpha              stationary OU ANGLE (Eq. 13, docs/paper.md note 3): exact AR(1) of the angle
//   gm_rate sigma beta                stationary OU RATE: exact joint (rate, interval integral) update
//   bias_instability B                flicker rate, two-sided S(f) = B^2 / (2 pi f): a sum of OU rates, one per
//                                     `flicker_poles_per_decade`-th of a decade between flicker_low_hz and
//                                     flicker_high_hz (see SynthOptions; accuracy in docs/driftsim.md)
//   rrw K                             rate random walk Omega = K W(t), Omega(0) = 0: exact joint update
//   sinusoid A f                      A sin(2 pi f t), phase 0 at t = 0: exact interval average
//   bias_step size at                 size * [t >= at]: exact interval average
//
// Random numbers: xoshiro256** (Blackman & Vigna 2018), seeded with splitmix64; normal deviates by the
// Marsaglia polar method with this library's own log (det_math.hpp), so the same seed gives the same bits on
// every IEEE-754 machine (all its floating point is in .cpp files compiled with -ffp-contract=off; checked
// on x86-64 and aarch64). std::normal_distribution is not
// used (its output is implementation-defined). Each (seed, axis, component) has its own stream
// (stream_seed()), so adding a component or an axis never changes the others' noise.
//
// Sensor effects, in this order: (1) the components are generated at the internal rate rate_hz * decimation;
// (2) the temperature term; (3) an optional low-pass (lowpass_order identical first-order IIR sections,
// corner lowpass_hz, unity DC gain) at the internal rate, then every decimation-th sample is kept; (4)
// saturation at +-full_scale_rad_s; (5) quantisation: counts = round-to-nearest-even(rate / lsb), output
// rate = counts * lsb. Without low-pass, decimation > 1 is an exact boxcar average (the rate stays the exact
// interval average at tau0). Effects (3)-(5) change the structure functions (by design); without them the
// output carries the model exactly.
//
// Cost: per output sample and axis, `decimation` internal steps; each step costs O(1) per component, with
// 1 normal deviate for white_angle, arw, gm_angle, 2 for gm_rate and rrw, 2 per flicker pole for
// bias_instability (about 2 * poles_per_decade * decades). Memory: constant (filter state only; flicker
// keeps 1 double per pole), independent of the duration. Time is computed from the 64-bit sample index,
// never accumulated, so polynomial, sinusoid and step terms do not drift over unbounded durations.
//
// Host library (may allocate at construction; never in next()). Invalid parameters: validate() says what
// and where; the constructors throw std::invalid_argument with that message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/components.hpp"
#include "sim/rng.hpp"

namespace driftwatch::sim {

// Temperature channel: T(t) = ambient_c + (start_c - ambient_c) exp(-t / warmup_tau_s)
//                            + swing_c sin(2 pi t / swing_period_s)
// and its bias term bias_coeff_rad_s_per_c * (T(t) - reference_c), evaluated at the interval midpoint.
struct Temperature {
  bool enabled = false;
  double ambient_c = 25.0;
  double start_c = 25.0;
  double warmup_tau_s = 600.0;          // > 0
  double swing_c = 0.0;
  double swing_period_s = 3600.0;       // > 0
  double reference_c = 25.0;            // temperature at which the model's bias holds
  double bias_coeff_rad_s_per_c = 0.0;  // temperature-to-bias coefficient
};

struct SensorEffects {
  double lsb_rad_s = 0.0;         // quantisation step of the output rate; 0: no quantisation
  double full_scale_rad_s = 0.0;  // saturation at +-full scale; 0: none
  double lowpass_hz = 0.0;        // corner of the output low-pass at the internal rate; 0: none
  unsigned lowpass_order = 1;     // identical first-order sections, 1..8
  unsigned decimation = 1;        // internal samples per output sample, >= 1
  Temperature temperature;
};

// Two exact ways to draw the same processes. kReference: polar-method normals (rng.hpp) and two per OU pole
// and step, the bits every golden pin and driftsim's output are held to. kFast: ziggurat normals; the
// flicker's integral noise of all its poles drawn as one normal (the poles' innovations of the interval
// integral, l22 g2 per pole, independent of everything else, enter the output only through their sum, a
// single Gaussian of variance sum l22^2); and filtered_arw from two cells per step with T exact (4 normals
// per step instead of the reference's 64 on a 1/32-step grid, docs/driftsim.md). The same law, other bits
// (filtered_arw: the exact T rather than T rounded to 1/32 step); explain's Monte Carlo bands use it by
// default (docs/benchmarks.md has the speed).
enum class DrawMode : unsigned char { kReference, kFast };

struct SynthOptions {
  // Flicker (bias_instability) band: poles from flicker_low_hz up to flicker_high_hz. With 2 poles per
  // decade and the default high corner, D^2 and D^3 are within 0.5% of the ideal 1/f law for
  // tau0 <= tau <= 2e-3 / flicker_low_hz (within 1.5% to 1e-2 / flicker_low_hz); beyond, the rate
  // flattens to white below the lowest pole. D^1 of flicker rate has no ideal value (it diverges);
  // the realised process has a finite one that depends on flicker_low_hz (docs/driftsim.md).
  double flicker_low_hz = 1e-7;         // > 0; the default keeps 0.5% up to tau = 2e4 s
  double flicker_high_hz = 0.0;         // 0: 100 x the internal sample rate
  unsigned flicker_poles_per_decade = 2;  // 1..8
  // How the random parts are drawn (DrawMode). kReference is what driftsim and every golden pin use.
  DrawMode draws = DrawMode::kReference;
};

// One output sample of one axis.
struct Sample {
  double rate_rad_s = 0.0;       // after all sensor effects (a multiple of lsb when quantised)
  std::int64_t counts = 0;       // round(rate / lsb) when lsb > 0, else 0
  bool saturated = false;        // clipped at full scale this sample
  double temperature_c = 0.0;    // the temperature channel (T at the sample time; ambient when disabled)
};

struct Counters {
  std::uint64_t samples = 0;     // output samples
  std::uint64_t saturated = 0;   // output samples clipped at full scale
};

// The derived per-stream seed: splitmix64 applied to seed, axis and component (docs/driftsim.md).
std::uint64_t stream_seed(std::uint64_t seed, std::size_t axis, std::size_t stream);

// Empty string when everything is valid, otherwise one message naming the component and parameter
// (e.g. "arw.N = -1: must be >= 0 and finite").
std::string validate(const model::Params& params, double rate_hz, const SensorEffects& effects = {},
                     const SynthOptions& options = {});

class Generator;  // one per model component (component.hpp)

// One axis.
class Synth {
 public:
  // `axis` selects the random streams (axis 0 of a MultiSynth equals Synth(..., axis = 0)).
  Synth(const model::Params& params, double rate_hz, std::uint64_t seed, const SensorEffects& effects = {},
        const SynthOptions& options = {}, std::size_t axis = 0);
  ~Synth();
  Synth(Synth&&) noexcept;
  Synth& operator=(Synth&&) noexcept;
  Synth(const Synth&) = delete;
  Synth& operator=(const Synth&) = delete;

  Sample next();                         // the next output sample
  // The counts of the next n output samples: the same values as n calls of next().counts, and the Synth
  // goes on from the same state. Without decimation, low-pass and temperature (the Monte Carlo bands' case)
  // each component generates kBlock samples at a time (component.hpp, Generator::add_block): about half the
  // instructions of next() per sample; otherwise a loop of next().
  void next_counts(std::int64_t* counts, std::size_t n);
  double next_rate_rad_s() { return next().rate_rad_s; }

  double rate_hz() const { return rate_hz_; }
  double tau0_s() const { return 1.0 / rate_hz_; }
  std::uint64_t index() const { return out_index_; }  // samples produced so far
  Counters counters() const { return counters_; }
  const SensorEffects& effects() const { return effects_; }

 private:
  double step_internal();  // one internal-rate sample of the model + temperature term (rad/s)
  Sample finish(double y);  // effects (4)-(5) on an output-rate sample, counters, temperature channel

  double rate_hz_ = 1.0;
  double h_s_ = 1.0;  // internal sample period
  SensorEffects effects_;
  std::vector<std::unique_ptr<Generator>> parts_;
  std::vector<double> lp_state_;
  double lp_b_ = 1.0;
  bool lp_primed_ = false;
  std::uint64_t int_index_ = 0;
  std::uint64_t out_index_ = 0;
  Counters counters_;
  double temp_now_c_ = 0.0;
};

// N axes, independent noise, the same model on every axis (or one model per axis).
class MultiSynth {
 public:
  MultiSynth(const model::Params& params, std::size_t axes, double rate_hz, std::uint64_t seed,
             const SensorEffects& effects = {}, const SynthOptions& options = {});
  MultiSynth(const std::vector<model::Params>& per_axis, double rate_hz, std::uint64_t seed,
             const SensorEffects& effects = {}, const SynthOptions& options = {});

  std::size_t axes() const { return axes_.size(); }
  // Writes axes() samples.
  void next(Sample* out);
  Synth& axis(std::size_t i) { return axes_[i]; }

 private:
  std::vector<Synth> axes_;
};

// Convenience for Monte Carlo tests: n output rate samples of axis 0 (rad/s).
std::vector<double> generate_rates(const model::Params& params, double rate_hz, std::size_t n, std::uint64_t seed,
                                   const SensorEffects& effects = {}, const SynthOptions& options = {});

}  // namespace driftwatch::sim
