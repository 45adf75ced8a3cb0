// Parameter recovery on simulated data with known parameters: host-sim/sim synthesises the drift,
// core/sf's streaming estimator measures D^N (the real pipeline, full overlap, octave taus), the fit
// recovers the parameters. Over 100 seeded runs per case, each parameter must lie within 2 reported standard
// errors of the truth in >= 90 % of the runs, and the spread of the estimates must match the mean reported
// stderr within 30 %. Short records (8192 samples) keep the whole test to seconds.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "fit/fit.hpp"
#include "model/structure_function.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "sim/synth.hpp"

using namespace driftwatch;
using model::Component;

namespace {

constexpr std::size_t kSamples = 8192;
constexpr int kSeeds = 100;

// One record -> SF points (orders 1..max_order, m = 1, 2, 4, ..., 1024). The first `skip` samples of the
// simulator's output are dropped (a seeded start time: a random phase for a sinusoid, which the simulator
// starts at phase 0).
std::vector<model::SfPoint> measure(const model::Params& truth, unsigned max_order, std::uint64_t seed,
                                    std::size_t skip = 0) {
  const double tau0 = 1.0;
  // Count LSB far below the noise so that quantisation (white angle of (lsb tau0)^2 / 12) is negligible: 1e-4
  // of the smallest component's sqrt(D) at tau0, over the orders where it is a number.
  double d_min = HUGE_VAL;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!truth.present[ci]) continue;
    for (unsigned order = 1; order <= 4; ++order) {
      const model::SfValue v = model::component_sf(static_cast<Component>(ci), truth.value[ci], order, tau0);
      if (v.ok() && v.value > 0.0) d_min = std::fmin(d_min, v.value);
    }
  }
  const double lsb = std::sqrt(d_min) / tau0 * 1e-4;
  std::vector<double> rates = sim::generate_rates(truth, 1.0 / tau0, kSamples + skip, seed);
  rates.erase(rates.begin(), rates.begin() + static_cast<std::ptrdiff_t>(skip));
  std::uint32_t ms[11];
  for (unsigned i = 0; i < 11; ++i) ms[i] = 1U << i;
  sf::Config cfg;
  cfg.kind = sf::InputKind::kRateCounts;
  cfg.max_order = max_order;
  cfg.m_list = ms;
  cfg.m_count = 11;
  const std::size_t bytes = sf::Estimator::state_bytes(cfg);
  // The estimator wants 16-byte aligned storage (max_align_t is only 8 on 32-bit ARM).
  struct alignas(16) Block16 {
    unsigned char b[16];
  };
  std::unique_ptr<Block16[]> storage(new Block16[bytes / sizeof(Block16) + 1]);
  sf::Estimator est;
  REQUIRE(est.init(cfg, storage.get(), bytes) == sf::ConfigStatus::kOk);
  for (double r : rates) est.push(static_cast<std::int64_t>(std::llround(r / lsb)));
  std::vector<model::SfPoint> pts;
  for (std::size_t level = 0; level < est.level_count(); ++level) {
    for (unsigned order = 1; order <= max_order; ++order) {
      const sf::RawEstimate raw = est.cumulative(level, order);
      const sf::Readout ro = sf::read(raw, sf::Scale{tau0, lsb * tau0});
      if (!ro.valid || ro.count < 16U || !(ro.sf > 0.0)) continue;
      model::SfPoint p;
      p.order = order;
      p.tau_s = ro.tau_s;
      p.sf = ro.sf;
      p.m = raw.m;
      p.count = raw.count;
      p.decimation = raw.decimation;
      p.mean = ro.mean;  // the fit takes a1 from the mean first increments
      p.has_mean = true;
      pts.push_back(p);
    }
  }
  return pts;
}

// skip_range > 0: each seed drops (seed * 2654435761) mod skip_range leading samples (see measure()).
// DRIFTWATCH_FIT_RECOVERY_PRINT set: one line per parameter (the figures in docs/model.md).
void check_recovery(const std::string& name, const model::Params& truth, const fit::ComponentSet& set,
                    unsigned max_order, std::size_t skip_range = 0) {
  struct Acc {
    int inside = 0;
    int n = 0;
    double sum = 0, sum2 = 0, se_sum = 0;
  } acc[model::kComponentCount][model::kMaxParams];
  int failed = 0;
  for (int s = 0; s < kSeeds; ++s) {
    const std::uint64_t seed = 7000U + static_cast<std::uint64_t>(s);
    const std::size_t skip = skip_range > 0U ? static_cast<std::size_t>((seed * 2654435761U) % skip_range) : 0U;
    const std::vector<model::SfPoint> pts = measure(truth, max_order, seed, skip);
    fit::FitResult r;
    const fit::FitStatus st = fit::fit_sf(pts.data(), pts.size(), set, {}, r);
    if (st != fit::FitStatus::kOk) {
      ++failed;
      continue;
    }
    for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
      if (!set.on[ci]) continue;
      for (std::size_t k = 0; k < model::kComponents[ci].param_count; ++k) {
        Acc& a = acc[ci][k];
        const double v = r.params.value[ci][k];
        const double se = r.stderr_si[ci][k];
        // The polynomial terms come signed from the mean increments (the points carry them); the rest are
        // magnitudes.
        const auto c = static_cast<Component>(ci);
        const bool signed_term = c == Component::kBias || c == Component::kRamp || c == Component::kPoly;
        const double t = signed_term ? truth.value[ci][k] : std::fabs(truth.value[ci][k]);
        a.inside += std::fabs(v - t) <= 2.0 * se ? 1 : 0;
        a.n += 1;
        a.sum += v;
        a.sum2 += v * v;
        a.se_sum += std::isfinite(se) ? se : 0.0;
      }
    }
  }
  CAPTURE(name, failed, "seeds 7000..7099");
  CHECK(failed <= kSeeds / 10);
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!set.on[ci]) continue;
    for (std::size_t k = 0; k < model::kComponents[ci].param_count; ++k) {
      const Acc& a = acc[ci][k];
      REQUIRE(a.n > 0);
      const double mean = a.sum / a.n;
      const double spread = std::sqrt(std::fmax(a.sum2 / a.n - mean * mean, 0.0) * a.n / (a.n - 1));
      const double mean_se = a.se_sum / a.n;
      const double coverage = static_cast<double>(a.inside) / a.n;
      CAPTURE(model::kComponents[ci].name, model::kComponents[ci].params[k].name, truth.value[ci][k], mean, spread,
              mean_se, coverage);
      if (std::getenv("DRIFTWATCH_FIT_RECOVERY_PRINT") != nullptr) {
        std::printf("%s %s.%s truth %g mean %g spread %g mean_stderr %g coverage %.2f spread/stderr %.2f failed %d\n",
                    name.c_str(), model::kComponents[ci].name, model::kComponents[ci].params[k].name,
                    truth.value[ci][k], mean, spread, mean_se, coverage, spread / mean_se, failed);
      }
      CHECK(coverage >= 0.9);
      CHECK(spread / mean_se == Approx(1.0).margin(0.3));
    }
  }
}

}  // namespace

TEST_CASE("recovery: each component alone") {
  struct C {
    Component c;
    double p0, p1;
    unsigned max_order;
  } cases[] = {
      {Component::kArw, 1e-3, 0, 3},
      {Component::kWhiteAngle, 1e-4, 0, 3},
      {Component::kBiasInstability, 1e-5, 0, 3},
      {Component::kRrw, 1e-6, 0, 3},
      {Component::kGmAngle, 1e-3, 0.02, 2},
      {Component::kGmRate, 1e-4, 0.02, 3},
  };
  for (const C& c : cases) {
    model::Params truth;
    truth.set(c.c, c.p0, c.p1);
    fit::ComponentSet set;
    set.add(c.c);
    check_recovery(model::info(c.c).name, truth, set, c.max_order);
  }
}

TEST_CASE("recovery: the paper model (bias + arw + gm_angle)") {
  model::Params truth;
  truth.set(Component::kBias, 1e-5);
  truth.set(Component::kArw, 1e-4);
  truth.set(Component::kGmAngle, 1e-3, 0.05);
  // a1 comes from the mean first increments (has_mean): without them, a1 and N trade off in D^1 and the
  // 2-stderr coverage of a1 drops to ~0.85 (docs/model.md).
  check_recovery("paper", truth, fit::paper_set(), 1);
}

TEST_CASE("recovery: white_angle + arw + bias_instability + rrw") {
  model::Params truth;
  truth.set(Component::kWhiteAngle, 1e-5);
  truth.set(Component::kArw, 1e-5);
  truth.set(Component::kBiasInstability, 3.4e-6);
  truth.set(Component::kRrw, 1.7e-7);
  fit::ComponentSet set;
  set.add(Component::kWhiteAngle);
  set.add(Component::kArw);
  set.add(Component::kBiasInstability);
  set.add(Component::kRrw);
  check_recovery("ieee4", truth, set, 3);
}

// The deterministic components (ramp, poly, sinusoid) are exact in the simulator: alone they would give the
// same record for every seed. So each is measured in white rate noise (arw, fitted with it), which is what
// makes the estimates random; both parameters are checked. The polynomial comes signed from the mean
// increments (fit/poly_means.hpp). Tolerances as above: coverage of truth +- 2 stderr >= 0.9 over 100 seeds,
// spread / mean stderr within 1 +- 0.3. The identifiable regime, which these cases stay inside: the term's
// share of D^N must rise above the noise's within the taus (here by 10^2..10^4 at tau = 1024 s), and the
// random part must be well determined (relative stderr below ~10 %: with a rate random walk at 50 % the
// ramp's 2-stderr coverage fell to 0.86, its stderr scaling with the poorly known K).

TEST_CASE("recovery: ramp alone in white rate noise: signed a2") {
  model::Params truth;
  truth.set(Component::kRamp, -1e-5);
  truth.set(Component::kArw, 1e-3);
  fit::ComponentSet set;
  set.add(Component::kRamp);
  set.add(Component::kArw);
  check_recovery("ramp", truth, set, 3);
}

TEST_CASE("recovery: poly alone in white rate noise: signed a3 and a4") {
  // a3 is the coefficient about t = 0 at the record's first point: next to a4 it is identifiable only through
  // the time dependence of the order-3 means (a rate polynomial shifted in time changes its lower
  // coefficients), which needs the points' increments to be the gap-free record (poly_means.hpp).
  model::Params truth;
  truth.set(Component::kPoly, 1e-8, -1e-12);
  truth.set(Component::kArw, 1e-3);
  fit::ComponentSet set;
  set.add(Component::kPoly);
  set.add(Component::kArw);
  check_recovery("poly", truth, set, 4);
  // a4 = 0: the fit of both still covers a3 and gives a4 = 0 within its stderr.
  truth.set(Component::kPoly, 1e-8, 0.0);
  check_recovery("poly_a4_zero", truth, set, 4);
}

TEST_CASE("recovery: sinusoid alone in white rate noise: random phase") {
  // Identifiable: A and f. Not the phase: the model is the random-phase average (a structure function has no
  // time origin), so each seed starts the record at a different time (a uniform phase) and the fit's stderr
  // includes the phase's finite-record term (fit/sinusoid_share.hpp). Regime: f T >> 1 (82 periods here),
  // f < 1 / (2 tau0) (above, the taus alias it), and the bump at tau = 1/(2 f) above the noise (here 3x).
  model::Params truth;
  truth.set(Component::kSinusoid, 1e-3, 0.01);
  truth.set(Component::kArw, 1e-3);
  fit::ComponentSet set;
  set.add(Component::kSinusoid);
  set.add(Component::kArw);
  check_recovery("sinusoid", truth, set, 3, 1000);
}

TEST_CASE("recovery: mixture ramp + white_angle + arw + bias_instability") {
  model::Params truth;
  truth.set(Component::kRamp, 1e-7);
  truth.set(Component::kWhiteAngle, 1e-5);
  truth.set(Component::kArw, 1e-5);
  truth.set(Component::kBiasInstability, 3.4e-6);
  fit::ComponentSet set;
  set.add(Component::kRamp);
  set.add(Component::kWhiteAngle);
  set.add(Component::kArw);
  set.add(Component::kBiasInstability);
  check_recovery("ramp+ieee3", truth, set, 3);
}

TEST_CASE("recovery: mixture bias + ramp + arw (signed a1 and a2 jointly from the order-1 and -2 means)") {
  model::Params truth;
  truth.set(Component::kBias, -1e-4);
  truth.set(Component::kRamp, 4e-6);
  truth.set(Component::kArw, 1e-3);
  fit::ComponentSet set;
  set.add(Component::kBias);
  set.add(Component::kRamp);
  set.add(Component::kArw);
  check_recovery("bias+ramp", truth, set, 3);
}
