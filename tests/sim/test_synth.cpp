// Synth behaviour: determinism and its golden pin, stream independence, sensor effects, validation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/components.hpp"
#include "sim/synth.hpp"

namespace {

using driftwatch::model::Component;
using driftwatch::model::Params;
using driftwatch::sim::MultiSynth;
using driftwatch::sim::Sample;
using driftwatch::sim::SensorEffects;
using driftwatch::sim::Synth;

std::uint64_t fnv_doubles(const std::vector<double>& v) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (double d : v) {
    std::uint64_t u = 0;
    std::memcpy(&u, &d, 8);
    for (int i = 0; i < 8; ++i) {
      h ^= (u >> (8 * i)) & 0xFFU;
      h *= 0x100000001B3ULL;
    }
  }
  return h;
}

// Every component at once, so the golden hash covers every generator.
Params everything() {
  Params p;
  p.set(Component::kBias, 1e-3);
  p.set(Component::kRamp, 1e-6);
  p.set(Component::kPoly, 1e-9, 1e-12);
  p.set(Component::kWhiteAngle, 1e-6);
  p.set(Component::kArw, 1e-4);
  p.set(Component::kGmAngle, 1e-5, 0.5);
  p.set(Component::kGmRate, 1e-4, 0.1);
  p.set(Component::kBiasInstability, 2e-5);
  p.set(Component::kRrw, 1e-6);
  p.set(Component::kSinusoid, 1e-4, 1.7);
  p.set(Component::kBiasStep, 2e-4, 1.5);
  return p;
}

}  // namespace

TEST_CASE("same seed, same bits: the first 4096 samples of every component together are pinned", "[sim][golden]") {
  // Golden hash: FNV-1a 64 over the IEEE-754 bits of the first 4096 rates of everything() at 200 Hz,
  // seed 7, no sensor effects, computed once on x86-64 / GCC 12 when the generators were written. It pins
  // the PRNG, the seeding of each (axis, component) stream, every generator's arithmetic and det_math.
  // If a generator is changed on purpose, update it and say why in the commit; it must never change by
  // itself (and must equal on aarch64: the library builds with -ffp-contract=off).
  const auto a = driftwatch::sim::generate_rates(everything(), 200.0, 4096, 7);
  const auto b = driftwatch::sim::generate_rates(everything(), 200.0, 4096, 7);
  CHECK(fnv_doubles(a) == fnv_doubles(b));
  CHECK(fnv_doubles(a) == 0x9993C8770DA2C5EFULL);
  const auto c = driftwatch::sim::generate_rates(everything(), 200.0, 4096, 8);
  CHECK(fnv_doubles(a) != fnv_doubles(c));
}

TEST_CASE("axes: axis i is the same whatever the number of axes; axes are different", "[sim][determinism]") {
  const Params p = everything();
  MultiSynth one(p, 1, 100.0, 99);
  MultiSynth three(p, 3, 100.0, 99);
  Synth solo1(p, 100.0, 99, {}, {}, 1);
  Sample s1[1];
  Sample s3[3];
  bool differ01 = false;
  bool differ12 = false;
  for (int i = 0; i < 2000; ++i) {
    one.next(s1);
    three.next(s3);
    const Sample x = solo1.next();
    REQUIRE(s1[0].rate_rad_s == s3[0].rate_rad_s);
    REQUIRE(x.rate_rad_s == s3[1].rate_rad_s);
    differ01 = differ01 || s3[0].rate_rad_s != s3[1].rate_rad_s;
    differ12 = differ12 || s3[1].rate_rad_s != s3[2].rate_rad_s;
  }
  CHECK(differ01);
  CHECK(differ12);
}

TEST_CASE("each component has its own stream: adding a deterministic term changes nothing else", "[sim][determinism]") {
  Params noise;
  noise.set(Component::kArw, 1e-4);
  noise.set(Component::kGmRate, 1e-4, 0.2);
  Params with_bias = noise;
  with_bias.set(Component::kBias, 0.25);  // exactly representable, so the sum is exact
  const auto a = driftwatch::sim::generate_rates(noise, 100.0, 1000, 5);
  const auto b = driftwatch::sim::generate_rates(with_bias, 100.0, 1000, 5);
  for (std::size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i);
    REQUIRE(b[i] - 0.25 == Approx(a[i]).margin(1e-15));
  }
}

TEST_CASE("quantisation: counts = round-half-even(rate / lsb), rate = counts * lsb", "[sim][effects]") {
  Params p;
  p.set(Component::kArw, 1e-2);
  SensorEffects fx;
  fx.lsb_rad_s = 1e-3;
  Synth q(p, 100.0, 3, fx);
  Synth raw(p, 100.0, 3);
  for (int i = 0; i < 5000; ++i) {
    const Sample s = q.next();
    const double r = raw.next_rate_rad_s();
    const double expect = std::nearbyint(r / 1e-3);
    CAPTURE(i, r);
    REQUIRE(static_cast<double>(s.counts) == expect);
    REQUIRE(s.rate_rad_s == expect * 1e-3);
    REQUIRE(std::fabs(s.rate_rad_s - r) <= 0.5e-3 * (1.0 + 1e-12));
  }
  // Ties go to even: a bias of exactly 2.5 LSB reads 2 counts, 3.5 reads 4.
  for (double bias_lsb : {2.5, 3.5, -2.5}) {
    Params b;
    b.set(Component::kBias, bias_lsb * 0.125);
    SensorEffects f2;
    f2.lsb_rad_s = 0.125;
    Synth s(b, 10.0, 1, f2);
    CAPTURE(bias_lsb);
    CHECK(static_cast<double>(s.next().counts) == std::nearbyint(bias_lsb));
  }
}

TEST_CASE("next_counts: the same counts as next() for every component, both draws, across blocks", "[sim][block]") {
  // The block path (Generator::add_block, 256 samples a block) against one next() per sample: every
  // generator with its own add_block, filtered_arw at T on and off the sample grid and below it, flicker
  // merged (fast) and per pole (reference); calls of both kinds interleaved, so each must leave the state
  // where the other expects it. Quantised finely (1e-9 rad/s) so that a wrong last bit of a rate changes a count.
  Params all = everything();
  std::vector<Params> models = {all};
  for (double t_samples : {0.7, 1.7, 2.0, 2.3, 1e-14}) {
    Params f;
    f.set(Component::kFilteredArw, 1e-4, 100.0 / t_samples);
    f.set(Component::kGmAngle, 1e-5, 0.5);
    models.push_back(f);
  }
  SensorEffects fx;
  fx.lsb_rad_s = 1e-9;
  fx.full_scale_rad_s = 2.5e-3;  // everything() (bias 1e-3, arw 1e-3 rms at 100 Hz) passes it now and then
  const std::size_t lengths[] = {1, 255, 256, 257, 1000, 3, 600};
  for (auto draws : {driftwatch::sim::DrawMode::kFast, driftwatch::sim::DrawMode::kReference}) {
    driftwatch::sim::SynthOptions so;
    so.draws = draws;
    so.flicker_low_hz = 1e-4;
    for (std::size_t m = 0; m < models.size(); ++m) {
      Synth a(models[m], 100.0, 11, fx, so);
      Synth b(models[m], 100.0, 11, fx, so);
      for (std::size_t round = 0; round < 2; ++round) {
        for (std::size_t len : lengths) {
          std::vector<std::int64_t> block(len);
          a.next_counts(block.data(), len);
          for (std::size_t i = 0; i < len; ++i) {
            CAPTURE(static_cast<int>(draws), m, round, len, i);
            REQUIRE(block[i] == b.next().counts);
          }
          // and the other way round: next() on the block-driven one, next_counts on the other
          const Sample sa = a.next();
          std::int64_t cb = 0;
          b.next_counts(&cb, 1);
          REQUIRE(sa.counts == cb);
        }
      }
      CHECK(a.counters().samples == b.counters().samples);
      CHECK(a.counters().saturated == b.counters().saturated);
      if (m == 0U) CHECK(a.counters().saturated > 0U);
      CHECK(a.index() == b.index());
    }
  }
  // Effects that need the time or the internal rate take the per-sample path: still the same counts.
  SensorEffects lp = fx;
  lp.lowpass_hz = 10.0;
  lp.decimation = 4;
  Synth a(all, 100.0, 5, lp);
  Synth b(all, 100.0, 5, lp);
  std::vector<std::int64_t> block(700);
  a.next_counts(block.data(), block.size());
  for (std::int64_t c : block) REQUIRE(c == b.next().counts);
}

TEST_CASE("saturation clips at full scale and counts it", "[sim][effects]") {
  Params p;
  p.set(Component::kArw, 1.0);  // 10 rad/s rms at 100 Hz
  SensorEffects fx;
  fx.full_scale_rad_s = 5.0;
  Synth s(p, 100.0, 11, fx);
  Synth raw(p, 100.0, 11);
  std::uint64_t clipped = 0;
  for (int i = 0; i < 10000; ++i) {
    const Sample x = s.next();
    const double r = raw.next_rate_rad_s();
    REQUIRE(std::fabs(x.rate_rad_s) <= 5.0);
    REQUIRE(x.saturated == (std::fabs(r) > 5.0));
    if (x.saturated) {
      ++clipped;
      REQUIRE(x.rate_rad_s == std::copysign(5.0, r));
    } else {
      REQUIRE(x.rate_rad_s == r);
    }
  }
  CHECK(clipped > 0U);
  CHECK(s.counters().saturated == clipped);
}

TEST_CASE("low-pass before decimation correlates consecutive outputs; DC passes unchanged", "[sim][effects]") {
  Params p;
  p.set(Component::kArw, 1e-3);
  p.set(Component::kBias, 0.01);
  SensorEffects fx;
  fx.decimation = 4;
  fx.lowpass_hz = 30.0;  // output 100 Hz, internal 400 Hz
  fx.lowpass_order = 2;
  Synth s(p, 100.0, 21, fx);
  const int n = 100000;
  std::vector<double> y(n);
  for (double& v : y) v = s.next_rate_rad_s();
  double mean = 0;
  for (double v : y) mean += v;
  mean /= n;
  double c0 = 0, c1 = 0;
  for (int i = 0; i + 1 < n; ++i) {
    c0 += (y[static_cast<std::size_t>(i)] - mean) * (y[static_cast<std::size_t>(i)] - mean);
    c1 += (y[static_cast<std::size_t>(i)] - mean) * (y[static_cast<std::size_t>(i) + 1U] - mean);
  }
  const double rho1 = c1 / c0;
  CAPTURE(rho1, mean);
  CHECK(rho1 > 0.1);  // white input: an unfiltered record has |rho1| < 0.01 here
  CHECK(mean == Approx(0.01).margin(2e-4));  // 5 sd of the mean of 1e5 white samples
  Synth plain(p, 100.0, 21);
  std::vector<double> z(n);
  for (double& v : z) v = plain.next_rate_rad_s();
  double d0 = 0, d1 = 0, zm = 0;
  for (double v : z) zm += v;
  zm /= n;
  for (int i = 0; i + 1 < n; ++i) {
    d0 += (z[static_cast<std::size_t>(i)] - zm) * (z[static_cast<std::size_t>(i)] - zm);
    d1 += (z[static_cast<std::size_t>(i)] - zm) * (z[static_cast<std::size_t>(i) + 1U] - zm);
  }
  CHECK(std::fabs(d1 / d0) < 0.02);
}

TEST_CASE("temperature channel: bias = coefficient * (T - reference), T follows warm-up and swing", "[sim][effects]") {
  Params p;  // no components: the output is the temperature term alone
  SensorEffects fx;
  fx.temperature.enabled = true;
  fx.temperature.ambient_c = 30.0;
  fx.temperature.start_c = 10.0;
  fx.temperature.warmup_tau_s = 5.0;
  fx.temperature.swing_c = 2.0;
  fx.temperature.swing_period_s = 7.0;
  fx.temperature.reference_c = 25.0;
  fx.temperature.bias_coeff_rad_s_per_c = 1e-4;
  Synth s(p, 50.0, 1, fx);
  for (int k = 1; k <= 2000; ++k) {
    const Sample x = s.next();
    const double tk = k / 50.0;
    const double tm = (k - 0.5) / 50.0;
    const double pi = 3.14159265358979323846;
    const double temp_end = 30.0 - 20.0 * std::exp(-tk / 5.0) + 2.0 * std::sin(2.0 * pi * tk / 7.0);
    const double temp_mid = 30.0 - 20.0 * std::exp(-tm / 5.0) + 2.0 * std::sin(2.0 * pi * tm / 7.0);
    CAPTURE(k);
    REQUIRE(x.temperature_c == Approx(temp_end).margin(1e-12));
    REQUIRE(x.rate_rad_s == Approx(1e-4 * (temp_mid - 25.0)).margin(1e-15));
  }
}

TEST_CASE("validation: negative, non-finite and missing values name the component and parameter", "[sim][validate]") {
  {
    Params p;
    p.set(Component::kArw, -1e-4);
    const std::string e = driftwatch::sim::validate(p, 100.0);
    CAPTURE(e);
    CHECK(e.find("arw.N") != std::string::npos);
    CHECK(e.find(">= 0") != std::string::npos);
    CHECK_THROWS_AS(Synth(p, 100.0, 1), std::invalid_argument);
  }
  {
    Params p;
    p.set(Component::kGmAngle, 1e-4, 0.0);
    const std::string e = driftwatch::sim::validate(p, 100.0);
    CAPTURE(e);
    CHECK(e.find("gm_angle.alpha") != std::string::npos);
  }
  {
    Params p;
    p.set(Component::kGmRate, std::nan(""), 1.0);
    CHECK(driftwatch::sim::validate(p, 100.0).find("gm_rate.sigma") != std::string::npos);
  }
  {
    Params p;
    p.set(Component::kBias, -1.0);  // signed parameters are fine
    p.set(Component::kBiasStep, -1.0, 2.0);
    CHECK(driftwatch::sim::validate(p, 100.0).empty());
    CHECK(driftwatch::sim::validate(p, 0.0).find("rate") != std::string::npos);
    SensorEffects fx;
    fx.decimation = 0;
    CHECK(driftwatch::sim::validate(p, 100.0, fx).find("decimation") != std::string::npos);
  }
}

TEST_CASE("streaming: a long run stays finite and the time base does not drift", "[sim][determinism]") {
  // 10^6 samples of a sinusoid: the phase is computed from the sample index, so sample k equals the
  // closed-form interval average even at the end.
  Params p;
  p.set(Component::kSinusoid, 1.0, 0.123);
  Synth s(p, 1000.0, 1);
  double y = 0.0;
  const int n = 1000000;
  for (int k = 1; k <= n; ++k) y = s.next_rate_rad_s();
  const long double pi = 3.141592653589793238462643383279502884L;
  const long double w = 2.0L * pi * 0.123L;
  const long double t1 = static_cast<long double>(n) / 1000.0L;
  const long double t0 = static_cast<long double>(n - 1) / 1000.0L;
  const double ref = static_cast<double>((std::cos(w * t0) - std::cos(w * t1)) / (w * 1e-3L));
  CHECK(y == Approx(ref).margin(1e-12));
}
