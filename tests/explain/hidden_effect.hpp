// Hidden-effect records for the explain suite: the paper's model (Eq. 14: bias + arw + gm_angle) plus one
// hidden component chosen by seed, at an effect size z (effect_ratio below).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "explain/effect_size.hpp"
#include "explain/expected_sf.hpp"
#include "explain/record_sf.hpp"
#include "math_constants.hpp"
#include "model/components.hpp"
#include "sim/synth.hpp"

namespace driftwatch::test {

using model::Component;

inline constexpr double kRateHz = 100.0;
inline constexpr std::size_t kSamples = 32768;  // 327.68 s
inline constexpr double kLsbRadS = 1e-5;

inline model::Params paper_truth() {
  model::Params p;
  p.set(Component::kBias, 2e-4);
  p.set(Component::kArw, 1e-3);
  p.set(Component::kGmAngle, 5e-4, 0.5);
  return p;
}

inline const std::vector<Component>& hidden_kinds() {
  static const std::vector<Component> k{Component::kRamp,  Component::kWhiteAngle, Component::kGmRate,
                                        Component::kBiasInstability, Component::kRrw, Component::kSinusoid,
                                        Component::kBiasStep, Component::kResonance};
  return k;
}

struct HiddenCase {
  bool control = false;
  Component hidden{};
  double effect_size = 0.0;
  double p[model::kMaxParams] = {};  // true parameters of the hidden component
  std::uint64_t seed = 0;
  model::Params truth;
};

// Effect size (explain/effect_size.hpp): the largest z over the record's points of
// z = ln(1 + E_c / E_base) / s, s = sqrt(2 / edf), edf ~ count / (N m), the base being the paper model's
// expected D^N on this record: by how many standard deviations of its estimate the hidden component lifts
// D^N at its most visible point. z = 3: barely detectable; z = 100: dominant.
inline double effect_ratio(Component c, const double* p, const model::Params& base) {
  return explain::effect_size(c, p, explain::expected_record_sf(base, kSamples, 1.0 / kRateHz));
}

// Amplitude whose effect size is z (z scales like ln(1 + k amp^2): bisection in ln amp).
inline double amplitude_for(Component c, double shape_param, double z, const model::Params& base,
                            double shape_param2 = 0.0) {
  return explain::amplitude_for_effect(c, shape_param, z, explain::expected_record_sf(base, kSamples, 1.0 / kRateHz),
                                       shape_param2);
}

// splitmix64 (Steele, Lea & Flood 2014): every call advances a Weyl sequence and mixes it. (The suite first
// used one LCG step of seed * golden: u was then frac(alpha seed + c), so the 10 seeds of a cell, 10 apart,
// drew shape parameters from a stretch of about 0.28 of their range; e.g. every gm_rate case at seed offset
// 1000000 had beta T between 9 and 21.)
inline double uniform01(std::uint64_t& s) {
  s += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = s;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  z ^= z >> 31U;
  return static_cast<double>(z >> 11U) * (1.0 / 9007199254740992.0);
}

// A case: the shape parameter (beta, f, at, sign) from the seed, the amplitude from the effect size.
inline HiddenCase make_case(Component hidden, double effect_size, std::uint64_t seed) {
  HiddenCase hc;
  hc.hidden = hidden;
  hc.effect_size = effect_size;
  hc.seed = seed;
  hc.truth = paper_truth();
  std::uint64_t s = seed;
  const double u = uniform01(s);
  const double duration = static_cast<double>(kSamples) / kRateHz;
  double shape = 0.0;
  double shape2 = 0.0;
  switch (hidden) {
    // beta T 20..200 (beta 0.061..0.61 1/s): from a record of length T, beta is known to a relative sd of
    // about sqrt(2 / (beta T)) at best (Cramer-Rao, continuously observed Gauss-Markov process), 0.32 at
    // beta T = 20, so "within a factor 2" needs beta T >~ 20; with fewer correlation times a Gauss-Markov
    // rate is also hard to tell from a random walk (docs/explain.md, "gm_rate vs rrw").
    case Component::kGmRate: shape = 20.0 / duration * std::pow(10.0, u); break;
    case Component::kSinusoid: shape = 0.05 * std::pow(100.0, u); break;        // f 0.05..5 Hz
    case Component::kBiasStep: shape = duration * (0.25 + 0.5 * u); break;      // at 25..75 % of T
    // f0 2..20 Hz, Q = pi f0 / beta 5..20: the half-power width f0 / Q >= 0.1 Hz spans >= 4 Welch bins of
    // 100 / 4096 Hz (a band, not a line, explain/periodogram.hpp) and f0 >= 40 of them.
    case Component::kResonance: {
      shape2 = 2.0 * std::pow(10.0, u);
      const double q = 5.0 * std::pow(4.0, uniform01(s));
      shape = kPi * shape2 / q;
      break;
    }
    default: break;
  }
  double amp = amplitude_for(hidden, shape, effect_size, hc.truth, shape2);
  if (hidden == Component::kBiasStep && uniform01(s) < 0.5) amp = -amp;
  hc.p[0] = amp;
  hc.p[1] = shape;
  hc.p[2] = shape2;
  hc.truth.set(hidden, amp, shape, shape2);
  return hc;
}

// The generating parameters in explain's convention (expected_sf.hpp): bias a1 is the record's mean
// deterministic rate, a1 + a2 T / 2 with a ramp, a1 + size (T - at) / T with a step.
inline model::Params fit_convention(model::Params p) {
  const double duration = static_cast<double>(kSamples) / kRateHz;
  double a1 = p.get(Component::kBias);
  if (p.has(Component::kRamp)) a1 += p.get(Component::kRamp) * duration / 2.0;
  if (p.has(Component::kBiasStep))
    a1 += p.get(Component::kBiasStep) * (duration - p.get(Component::kBiasStep, 1)) / duration;
  p.set(Component::kBias, std::fabs(a1));
  return p;
}

inline HiddenCase make_control(std::uint64_t seed) {
  HiddenCase hc;
  hc.control = true;
  hc.seed = seed;
  hc.truth = paper_truth();
  return hc;
}

// The record as rate counts at kLsbRadS (driftsim's generators; default flicker band).
inline std::vector<std::int64_t> make_record(const HiddenCase& hc) {
  sim::SensorEffects fx;
  fx.lsb_rad_s = kLsbRadS;
  sim::Synth syn(hc.truth, kRateHz, hc.seed + 777U, fx);
  std::vector<std::int64_t> c(kSamples);
  for (std::int64_t& v : c) v = syn.next().counts;
  return c;
}

}  // namespace driftwatch::test
