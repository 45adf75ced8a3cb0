#include "sim/synth.hpp"

#include <algorithm>
#include <cmath>
#include <charconv>
#include <stdexcept>

#include "sim/component.hpp"
#include "sim/det_math.hpp"
#include "sim/rng.hpp"

namespace driftwatch::sim {
namespace {

using model::Component;

std::uint64_t mix64(std::uint64_t z) {
  std::uint64_t s = z;
  return splitmix64_next(s);
}

bool finite(double v) { return std::isfinite(v); }

// Which parameters must be >= 0 (scale parameters), which > 0 (rate constants), which are signed.
enum class Sign { kAny, kNonNegative, kPositive };
Sign sign_rule(Component c, std::size_t k) {
  switch (c) {
    case Component::kBias:
    case Component::kRamp:
    case Component::kPoly: return Sign::kAny;
    case Component::kBiasStep: return k == 0 ? Sign::kAny : Sign::kNonNegative;
    case Component::kGmAngle:
    case Component::kGmRate:
    case Component::kSinusoid:
    case Component::kFilteredArw:
    case Component::kResonance: return k == 0 ? Sign::kNonNegative : Sign::kPositive;  // alpha, beta, f, inv_T, f0 > 0
    default: return Sign::kNonNegative;
  }
}

std::string fmt(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

}  // namespace

std::uint64_t stream_seed(std::uint64_t seed, std::size_t axis, std::size_t stream) {
  std::uint64_t h = mix64(seed);
  h = mix64(h ^ (0xD1B54A32D192ED03ULL * (static_cast<std::uint64_t>(axis) + 1U)));
  h = mix64(h ^ (0xABC98388FB8FAC03ULL * (static_cast<std::uint64_t>(stream) + 1U)));
  return h;
}

std::string validate(const model::Params& params, double rate_hz, const SensorEffects& e, const SynthOptions& o) {
  if (!(finite(rate_hz) && rate_hz > 0.0)) return "rate = " + fmt(rate_hz) + " Hz: must be > 0 and finite";
  for (const model::ComponentInfo& ci : model::kComponents) {
    if (!params.has(ci.id)) continue;
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      const double v = params.get(ci.id, k);
      const std::string where = std::string(ci.name) + "." + ci.params[k].name + " = " + fmt(v) + " " + ci.params[k].unit;
      if (!finite(v)) return where + ": must be finite";
      const Sign s = sign_rule(ci.id, k);
      if (s == Sign::kNonNegative && v < 0.0) return where + ": must be >= 0";
      if (s == Sign::kPositive && !(v > 0.0)) return where + ": must be > 0";
    }
  }
  const double internal_hz = rate_hz * static_cast<double>(e.decimation);
  if (e.decimation < 1U) return "decimation = 0: must be >= 1";
  if (!(finite(e.lsb_rad_s) && e.lsb_rad_s >= 0.0)) return "lsb = " + fmt(e.lsb_rad_s) + " rad/s: must be >= 0";
  if (!(finite(e.full_scale_rad_s) && e.full_scale_rad_s >= 0.0))
    return "full scale = " + fmt(e.full_scale_rad_s) + " rad/s: must be >= 0";
  if (!(finite(e.lowpass_hz) && e.lowpass_hz >= 0.0)) return "lowpass = " + fmt(e.lowpass_hz) + " Hz: must be >= 0";
  if (e.lowpass_order < 1U || e.lowpass_order > 8U) return "lowpass order = " + std::to_string(e.lowpass_order) + ": must be 1..8";
  const Temperature& t = e.temperature;
  if (t.enabled) {
    for (double v : {t.ambient_c, t.start_c, t.swing_c, t.reference_c, t.bias_coeff_rad_s_per_c})
      if (!finite(v)) return "temperature: every value must be finite";
    if (!(t.warmup_tau_s > 0.0 && finite(t.warmup_tau_s))) return "temperature warm-up time constant: must be > 0 s";
    if (!(t.swing_period_s > 0.0 && finite(t.swing_period_s))) return "temperature swing period: must be > 0 s";
  }
  if (params.has(Component::kBiasInstability)) {
    const double hi = o.flicker_high_hz > 0.0 ? o.flicker_high_hz : 100.0 * internal_hz;
    if (!(o.flicker_low_hz > 0.0 && finite(o.flicker_low_hz))) return "flicker low corner: must be > 0 Hz";
    if (!(hi > o.flicker_low_hz && finite(hi))) return "flicker band: high corner must exceed the low corner";
    if (o.flicker_poles_per_decade < 1U || o.flicker_poles_per_decade > 8U) return "flicker poles per decade: must be 1..8";
    if (flicker_pole_rates(o.flicker_low_hz, hi, o.flicker_poles_per_decade).size() > 512U)
      return "flicker band: more than 512 poles";
  }
  return {};
}

Synth::Synth(const model::Params& params, double rate_hz, std::uint64_t seed, const SensorEffects& effects,
             const SynthOptions& options, std::size_t axis)
    : rate_hz_(rate_hz), effects_(effects) {
  const std::string err = validate(params, rate_hz, effects, options);
  if (!err.empty()) throw std::invalid_argument(err);
  h_s_ = 1.0 / (rate_hz * static_cast<double>(effects.decimation));
  const double hi = options.flicker_high_hz > 0.0 ? options.flicker_high_hz : 100.0 / h_s_;
  for (const model::ComponentInfo& ci : model::kComponents) {
    if (!params.has(ci.id)) continue;
    const auto idx = static_cast<std::size_t>(ci.id);
    parts_.push_back(make_generator(ci.id, params.value[idx], h_s_,
                                    stream_seed(seed, axis, idx), options.flicker_low_hz, hi,
                                    options.flicker_poles_per_decade, options.draws));
  }
  if (effects.lowpass_hz > 0.0) {
    lp_b_ = -det::expm1(-2.0 * det::kPi * effects.lowpass_hz * h_s_);
    lp_state_.assign(effects.lowpass_order, 0.0);
  }
  temp_now_c_ = effects.temperature.enabled ? effects.temperature.start_c : effects.temperature.ambient_c;
}

Synth::~Synth() = default;
Synth::Synth(Synth&&) noexcept = default;
Synth& Synth::operator=(Synth&&) noexcept = default;

namespace {
double temperature_at(const Temperature& t, double time_s) {
  return t.ambient_c + (t.start_c - t.ambient_c) * det::exp(-time_s / t.warmup_tau_s) +
         t.swing_c * det::sin_2pi(time_s / t.swing_period_s);
}
}  // namespace

double Synth::step_internal() {
  ++int_index_;
  double y = 0.0;
  for (auto& p : parts_) y += p->step(int_index_);
  const Temperature& t = effects_.temperature;
  if (t.enabled) {
    const double mid_s = (static_cast<double>(int_index_) - 0.5) * h_s_;
    y += t.bias_coeff_rad_s_per_c * (temperature_at(t, mid_s) - t.reference_c);
  }
  return y;
}

Sample Synth::next() {
  const unsigned d = effects_.decimation;
  double y = 0.0;
  if (lp_state_.empty()) {
    // Boxcar over the decimation block: still the exact average over the output interval.
    for (unsigned i = 0; i < d; ++i) y += step_internal();
    y /= static_cast<double>(d);
  } else {
    for (unsigned i = 0; i < d; ++i) {
      double u = step_internal();
      if (!lp_primed_) {
        for (double& s : lp_state_) s = u;  // start in steady state: no turn-on transient
        lp_primed_ = true;
      }
      for (double& s : lp_state_) {
        s += lp_b_ * (u - s);
        u = s;
      }
      y = u;
    }
  }
  return finish(y);
}

Sample Synth::finish(double y) {
  ++out_index_;
  ++counters_.samples;
  Sample out;
  if (effects_.full_scale_rad_s > 0.0 && std::fabs(y) > effects_.full_scale_rad_s) {
    y = std::copysign(effects_.full_scale_rad_s, y);
    out.saturated = true;
  }
  if (effects_.lsb_rad_s > 0.0) {
    double c = std::nearbyint(y / effects_.lsb_rad_s);  // round half to even (default rounding mode)
    constexpr double kMaxCounts = 9007199254740992.0;   // 2^53: every count exact in a double
    if (std::fabs(c) > kMaxCounts) {
      c = std::copysign(kMaxCounts, c);
      out.saturated = true;
    }
    out.counts = static_cast<std::int64_t>(c);
    y = c * effects_.lsb_rad_s;
  }
  if (out.saturated) ++counters_.saturated;
  out.rate_rad_s = y;
  const Temperature& t = effects_.temperature;
  out.temperature_c = t.enabled ? temperature_at(t, static_cast<double>(out_index_) / rate_hz_) : t.ambient_c;
  return out;
}

void Synth::next_counts(std::int64_t* counts, std::size_t n) {
  // The block path needs one internal step per output sample and nothing that depends on the time itself.
  if (effects_.decimation != 1U || !lp_state_.empty() || effects_.temperature.enabled) {
    for (std::size_t k = 0; k < n; ++k) counts[k] = next().counts;
    return;
  }
  double y[kBlock];
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t m = std::min(kBlock, n - first);
    std::fill(y, y + m, 0.0);
    // The components in the order step_internal() adds them, each into the block: the same sums.
    for (auto& p : parts_) p->add_block(int_index_ + 1U, y, m);
    int_index_ += m;
    for (std::size_t i = 0; i < m; ++i) counts[first + i] = finish(y[i]).counts;
  }
}

MultiSynth::MultiSynth(const model::Params& params, std::size_t axes, double rate_hz, std::uint64_t seed,
                       const SensorEffects& effects, const SynthOptions& options) {
  axes_.reserve(axes);
  for (std::size_t i = 0; i < axes; ++i) axes_.emplace_back(params, rate_hz, seed, effects, options, i);
}

MultiSynth::MultiSynth(const std::vector<model::Params>& per_axis, double rate_hz, std::uint64_t seed,
                       const SensorEffects& effects, const SynthOptions& options) {
  axes_.reserve(per_axis.size());
  for (std::size_t i = 0; i < per_axis.size(); ++i) axes_.emplace_back(per_axis[i], rate_hz, seed, effects, options, i);
}

void MultiSynth::next(Sample* out) {
  for (std::size_t i = 0; i < axes_.size(); ++i) out[i] = axes_[i].next();
}

std::vector<double> generate_rates(const model::Params& params, double rate_hz, std::size_t n, std::uint64_t seed,
                                   const SensorEffects& effects, const SynthOptions& options) {
  Synth s(params, rate_hz, seed, effects, options);
  std::vector<double> out(n);
  for (double& v : out) v = s.next_rate_rad_s();
  return out;
}

}  // namespace driftwatch::sim
