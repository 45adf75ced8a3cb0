// The drift model's components and their SI parameters: one table, used by the model, the fit, the
// simulator, the daemon's reference model and every report (config keys, JSON keys, CLI names).
//
// Paper: Eq. 1 (polynomial rate a1 + a2 t + a3 t^2 + a4 t^3), Eq. 12 (white rate, psi_1), Eq. 13 (the
// exponentially correlated ANGLE psi_2; docs/paper.md note 3), the extensions of Eq. 15.
// PSD convention: two-sided, in angular frequency omega, as Eqs. 7-8 (docs/paper.md note 4).
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::model {

enum class Component : std::uint8_t {
  kBias = 0,         // a1 [rad/s]                constant drift rate (Eq. 1)
  kRamp,             // a2 [rad/s^2]              rate ramp (Eq. 1)
  kPoly,             // a3 [rad/s^3], a4 [rad/s^4] higher polynomial terms (Eq. 1)
  kWhiteAngle,       // q [rad]                   white angle noise per sample (quantisation)
  kArw,              // N [rad/sqrt(s)]           white rate, two-sided PSD N^2 (Eq. 12, psi_1)
  kGmAngle,          // sigma [rad], alpha [1/s]  exponentially correlated angle (Eq. 13, psi_2)
  kGmRate,           // sigma [rad/s], beta [1/s] exponentially correlated rate (Gauss-Markov bias)
  kBiasInstability,  // B [rad/s]                 flicker rate, two-sided S = B^2 / (2 pi f) (IEEE 952)
  kRrw,              // K [rad/s/sqrt(s)]         rate random walk
  kSinusoid,         // A [rad/s], f [Hz]         sinusoidal rate A sin(2 pi f t)
  kBiasStep,         // size [rad/s], at [s]      a step in the bias (simulator and explain only)
  kFilteredArw,      // N [rad/sqrt(s)], inv_T [1/s]  white rate through the sensor's output filter, a moving
                     //                           average of width T = 1 / inv_T (model/structure_function.hpp)
  kResonance,        // sigma [rad/s], beta [1/s], f0 [Hz]  narrow-band rate: autocovariance
                     //                           sigma^2 e^(-beta |t|) cos(2 pi f0 t) (a damped mechanical mode)
  kCount
};

inline constexpr std::size_t kComponentCount = static_cast<std::size_t>(Component::kCount);
// The most parameters of any component (resonance: sigma, beta, f0).
inline constexpr std::size_t kMaxParams = 3;

struct ParamInfo {
  const char* name;  // JSON / config key
  const char* unit;  // SI unit, printed in reports
};

struct ComponentInfo {
  Component id;
  const char* name;  // JSON / config / CLI key
  std::size_t param_count;
  ParamInfo params[kMaxParams];
  const char* meaning;
};

inline constexpr ComponentInfo kComponents[kComponentCount] = {
    {Component::kBias, "bias", 1, {{"a1", "rad/s"}, {"", ""}, {"", ""}}, "constant drift rate (Eq. 1)"},
    {Component::kRamp, "ramp", 1, {{"a2", "rad/s^2"}, {"", ""}, {"", ""}}, "rate ramp (Eq. 1)"},
    {Component::kPoly, "poly", 2, {{"a3", "rad/s^3"}, {"a4", "rad/s^4"}, {"", ""}}, "higher polynomial rate terms (Eq. 1)"},
    {Component::kWhiteAngle, "white_angle", 1, {{"q", "rad"}, {"", ""}, {"", ""}}, "white angle noise / quantisation"},
    {Component::kArw, "arw", 1, {{"N", "rad/s^0.5"}, {"", ""}, {"", ""}}, "white rate (angle random walk), Eq. 12"},
    {Component::kGmAngle, "gm_angle", 2, {{"sigma", "rad"}, {"alpha", "1/s"}, {"", ""}}, "exponentially correlated angle, Eq. 13"},
    {Component::kGmRate, "gm_rate", 2, {{"sigma", "rad/s"}, {"beta", "1/s"}, {"", ""}}, "exponentially correlated rate (Gauss-Markov bias)"},
    {Component::kBiasInstability, "bias_instability", 1, {{"B", "rad/s"}, {"", ""}, {"", ""}}, "flicker rate noise (IEEE Std 952)"},
    {Component::kRrw, "rrw", 1, {{"K", "rad/s^1.5"}, {"", ""}, {"", ""}}, "rate random walk"},
    {Component::kSinusoid, "sinusoid", 2, {{"A", "rad/s"}, {"f", "Hz"}, {"", ""}}, "sinusoidal rate"},
    {Component::kBiasStep, "bias_step", 2, {{"size", "rad/s"}, {"at", "s"}, {"", ""}}, "step in the bias at time `at`"},
    {Component::kFilteredArw, "filtered_arw", 2, {{"N", "rad/s^0.5"}, {"inv_T", "1/s"}, {"", ""}},
     "white rate through the sensor's output filter (moving average of width T = 1/inv_T)"},
    {Component::kResonance, "resonance", 3, {{"sigma", "rad/s"}, {"beta", "1/s"}, {"f0", "Hz"}},
     "narrow-band rate, autocovariance sigma^2 exp(-beta |t|) cos(2 pi f0 t): half-power width beta/pi Hz"},
};

constexpr const ComponentInfo& info(Component c) { return kComponents[static_cast<std::size_t>(c)]; }

// A model: which components are present and their parameter values (SI, as in kComponents).
struct Params {
  bool present[kComponentCount] = {};
  double value[kComponentCount][kMaxParams] = {};

  void set(Component c, double p0, double p1 = 0.0, double p2 = 0.0) {
    const auto i = static_cast<std::size_t>(c);
    present[i] = true;
    value[i][0] = p0;
    value[i][1] = p1;
    value[i][2] = p2;
  }
  bool has(Component c) const { return present[static_cast<std::size_t>(c)]; }
  double get(Component c, std::size_t k = 0) const { return value[static_cast<std::size_t>(c)][k]; }
};

// Component by name ("arw", ...); returns false if unknown.
inline bool component_from_name(const char* name, Component& out) {
  for (const ComponentInfo& ci : kComponents) {
    const char* a = ci.name;
    const char* b = name;
    while (*a != '\0' && *a == *b) {
      ++a;
      ++b;
    }
    if (*a == '\0' && *b == '\0') {
      out = ci.id;
      return true;
    }
  }
  return false;
}

}  // namespace driftwatch::model
