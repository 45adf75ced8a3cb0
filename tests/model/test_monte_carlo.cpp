// Every component's D^N(m tau0) against a Monte Carlo of its exact discrete-time synthesis (host-sim/sim,
// interval-average rate samples): the mean over R independent seeded records of the overlapping estimate,
// computed here by a deliberately naive direct sum, must lie within 4.5 standard errors of the model.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/components.hpp"
#include "model/structure_function.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;
using model::Component;

namespace {

// Naive overlapping D^N at lag m of angle points x (Eq. 4-5).
double naive_sf(const std::vector<double>& x, unsigned order, std::size_t m) {
  double c[5] = {1, 0, 0, 0, 0};
  for (unsigned k = 0; k < order; ++k) {
    for (unsigned j = k + 1; j > 0; --j) c[j] = c[j - 1] - c[j];
    c[0] = -c[0];
  }
  const std::size_t span = order * m;
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t t = 0; t + span < x.size(); ++t) {
    double inc = 0.0;
    for (unsigned j = 0; j <= order; ++j) inc += c[j] * x[t + j * m];
    s += inc * inc;
    ++n;
  }
  return s / static_cast<double>(n);
}

std::vector<double> angles(const std::vector<double>& rates, double tau0) {
  std::vector<double> x(rates.size() + 1, 0.0);
  for (std::size_t i = 0; i < rates.size(); ++i) x[i + 1] = x[i] + rates[i] * tau0;
  return x;
}

void check_component(Component c, double p0, double p1, double rel_extra, sim::SynthOptions opt = {},
                     double p2 = 0.0, double tau0 = 1.0) {
  model::Params params;
  params.set(c, p0, p1, p2);
  const std::size_t n = 4096;
  const int runs = 48;
  const std::size_t ms[] = {1, 4, 16, 64};
  double sum[4][4] = {};
  double sum2[4][4] = {};
  for (int r = 0; r < runs; ++r) {
    const std::uint64_t seed = 1000U + static_cast<std::uint64_t>(r);
    const std::vector<double> x = angles(sim::generate_rates(params, 1.0 / tau0, n, seed, {}, opt), tau0);
    for (unsigned order = 1; order <= 4; ++order) {
      for (std::size_t k = 0; k < 4; ++k) {
        const double d = naive_sf(x, order, ms[k]);
        sum[order - 1][k] += d;
        sum2[order - 1][k] += d * d;
      }
    }
  }
  for (unsigned order = 1; order <= 4; ++order) {
    for (std::size_t k = 0; k < 4; ++k) {
      const double p[model::kMaxParams] = {p0, p1, p2};
      const model::SfValue v = model::component_sf(c, p, order, static_cast<double>(ms[k]) * tau0);
      if (!v.ok()) continue;  // not stationary at this order
      const double mean = sum[order - 1][k] / runs;
      const double var = (sum2[order - 1][k] / runs - mean * mean) * runs / (runs - 1);
      const double se = std::sqrt(std::fmax(var, 0.0) / runs);
      CAPTURE(model::info(c).name, order, ms[k], mean, v.value, se, "seeds 1000..1047");
      CHECK(std::fabs(mean - v.value) <= 4.5 * se + rel_extra * v.value + 1e-30);
    }
  }
}

}  // namespace

TEST_CASE("Monte Carlo: white angle, arw, gm_angle, gm_rate, rrw match the model") {
  check_component(Component::kWhiteAngle, 1e-4, 0, 0.0);
  check_component(Component::kArw, 2e-4, 0, 0.0);
  check_component(Component::kGmAngle, 1e-3, 0.1, 0.0);
  check_component(Component::kGmRate, 1e-4, 0.05, 0.0);
  check_component(Component::kRrw, 1e-6, 0, 0.0);
}

TEST_CASE("Monte Carlo at 100 Hz: resonance below, near and above Nyquist matches its closed form") {
  // The interval averages of the continuous rate make D^N(m tau0) of the samples the continuous D^N exactly,
  // whatever f0 tau0: 19.5 Hz (the ADIS16405 z axes' mode), 45 Hz (near Nyquist), 70 Hz (aliased to 30 Hz).
  for (const double f0 : {19.5, 45.0, 70.0}) {
    CAPTURE(f0);
    check_component(Component::kResonance, 4e-3, 2.8, 0.0, {}, f0, 0.01);
  }
  check_component(Component::kResonance, 1e-3, 30.0, 0.0, {}, 5.0, 0.01);  // broad: Q = pi f0 / beta ~ 0.5
}

TEST_CASE("Monte Carlo: bias instability (sum of OU rates, 4 poles/decade) matches the flicker law") {
  sim::SynthOptions opt;
  opt.flicker_low_hz = 1e-6;
  opt.flicker_poles_per_decade = 4;
  check_component(Component::kBiasInstability, 1e-5, 0, 0.03, opt);  // + the synthesiser's ripple allowance
}

TEST_CASE("deterministic components: bias, ramp, sinusoid (long-record time average)") {
  check_component(Component::kBias, 1e-4, 0, 1e-9);
  check_component(Component::kRamp, 1e-7, 0, 1e-6);
  // Sinusoid with a fixed phase: the time average over ~40 periods approaches the random-phase mean.
  check_component(Component::kSinusoid, 1e-4, 0.01, 0.03);
}
