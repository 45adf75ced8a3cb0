// explain's building blocks against independent references: the batch SF of the Monte Carlo replicas equals
// the core estimator; the finite-record expectations (expected_sf.hpp) agree with Monte Carlo means; the
// Ci function against tabulated values; bad input gives a clear message and no cause; the JSON has the
// documented shape (explain/report.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "explain/band.hpp"
#include "explain/explain.hpp"
#include "explain/parallel.hpp"
#include "explain/periodogram.hpp"
#include "explain/report.hpp"
#include "explain/step_locator.hpp"
#include "explain/window_means.hpp"
#include "fit/fit.hpp"
#include "hidden_effect.hpp"
#include "io/recording.hpp"
#include "test_data.hpp"
#include "math_constants.hpp"
#include "sim/sf_harness.hpp"

using namespace driftwatch;
using model::Component;

TEST_CASE("batch_sf equals the core estimator's D^N", "[explain]") {
  const test::HiddenCase hc = test::make_case(Component::kRamp, 10.0, 5);
  const std::vector<std::int64_t> c = test::make_record(hc);
  const explain::RecordSf core = explain::record_sf(c, {}, test::kLsbRadS, 0.01);
  std::vector<std::uint32_t> ms = explain::half_octave_ladder(c.size());
  const explain::RecordSf fast = explain::batch_sf(c, ms, test::kLsbRadS, 0.01);
  REQUIRE(core.points.size() == fast.points.size());
  for (std::size_t i = 0; i < core.points.size(); ++i) {
    CAPTURE(core.points[i].order, core.points[i].m);
    CHECK(fast.points[i].order == core.points[i].order);
    CHECK(fast.points[i].count == core.points[i].count);
    CHECK(fast.points[i].sf == Approx(core.points[i].sf).epsilon(1e-9));
  }
}

TEST_CASE("cosine integral matches tabulated values", "[explain]") {
  // Abramowitz & Stegun Table 5.1 / mpmath: Ci(0.5) = -0.17778407880661290, Ci(1) = 0.33740392290096813,
  // Ci(5) = -0.19002974965664388, Ci(10) = -0.045456433004455372.
  CHECK(explain::cosine_integral(0.5) == Approx(-0.17778407880661290).epsilon(1e-12));
  CHECK(explain::cosine_integral(1.0) == Approx(0.33740392290096813).epsilon(1e-12));
  CHECK(explain::cosine_integral(5.0) == Approx(-0.19002974965664388).epsilon(1e-10));
  CHECK(explain::cosine_integral(10.0) == Approx(-0.045456433004455372).margin(1e-8));
  CHECK(explain::cosine_integral(30.0) == Approx(-0.033032417282071143).margin(1e-6));
}

// What the band's generator realises for bias_instability (its flicker poles re-derived from docs/driftsim.md,
// not read from the library): OU rates beta_i = 2 pi f_low 10^(i/2), i = 0, 1, ... up to the first
// f_i >= f_high, each of variance B^2 ln(10) / (2 pi), with f_low = 1/T (band.hpp) and f_high = 100 x the
// sample rate (the default); the pole sum is stationary, so the record's D^N is its variogram's (tests/sim
// harness closed form) plus the rest of the model's expectation.
namespace {
double realised_flicker_sf(const model::Params& fitted, unsigned order, double tau_s, const explain::RecordShape& shape) {
  const double b = fitted.get(Component::kBiasInstability);
  const double var = b * b * std::log(10.0) / 2.0 / kPi;
  double s = 0.0;
  for (int i = 0;; ++i) {
    const double f = std::pow(10.0, 0.5 * i) / shape.duration_s;
    s += testing::sf_gm_rate(order, std::sqrt(var), 2.0 * kPi * f, tau_s);
    if (f >= 100.0 / shape.tau0_s * (1.0 - 1e-12)) break;
  }
  model::Params rest = fitted;
  rest.present[static_cast<std::size_t>(Component::kBiasInstability)] = false;
  return s + explain::expected_sf(rest, order, tau_s, shape);
}
}  // namespace

// Finite-record expectation vs the mean of Monte Carlo replicas from the simulator, per component and for
// both ways of drawing them. The statistic is the replicas' mean of D itself with its standard error (their
// sd / sqrt(runs)), in ln: 4 standard errors + 5 %. (ln of the mean taken as center + sd^2 / 2 assumes a
// normal ln D, which D^1 of flicker at long taus is not: at tau = 20 s that check failed in 11 and 10 of 50
// disjoint 40-run blocks with the reference and the fast draws; docs/benchmarks.md.) For bias_instability the
// replicas are compared with the pole sum the band generates, and expected_sf's ideal 1/f law cut at 1/T
// with that pole sum, within the approximation expected_sf.hpp states.
TEST_CASE("expected_sf agrees with the Monte Carlo mean of driftsim records", "[explain]") {
  for (sim::DrawMode draws : {sim::DrawMode::kFast, sim::DrawMode::kReference}) {
    for (Component k : test::hidden_kinds()) {
      const test::HiddenCase hc = test::make_case(k, 10.0, 77);
      CAPTURE(model::info(k).name, draws == sim::DrawMode::kFast);
      explain::RecordSf meas;
      meas.tau0_s = 0.01;
      meas.samples = test::kSamples;
      for (std::uint32_t m : explain::half_octave_ladder(test::kSamples))
        for (unsigned n = 1; n <= 3; ++n) meas.points.push_back({n, m, m * 0.01, 1.0, 1});
      explain::BandOptions bo;
      bo.runs = 40;
      bo.threads = 2;
      bo.seed = 3;
      bo.lsb_rad_s = test::kLsbRadS;
      bo.draws = draws;
      // The band takes a model in explain's convention (a1 = record mean rate) and converts it back to the
      // generator's (to_sim_params); its flicker band starts at 1/T (band.hpp), as expected_sf assumes.
      const model::Params fitted = test::fit_convention(hc.truth);
      const explain::Band b = explain::monte_carlo_band(fitted, meas, bo);
      const explain::RecordShape shape{0.01, test::kSamples * 0.01};
      for (std::size_t i = 0; i < meas.points.size(); ++i) {
        const explain::SfPoint& p = meas.points[i];
        if (p.tau_s > 40.0) continue;  // the top taus have few independent increments
        const double e = explain::expected_sf(fitted, p.order, p.tau_s, shape);
        const bool flicker = k == Component::kBiasInstability;
        const double e_gen = flicker ? realised_flicker_sf(fitted, p.order, p.tau_s, shape) : e;
        double s = 0.0, s2 = 0.0;
        for (const std::vector<double>& run : b.replica_ln) {
          s += std::exp(run[i]);
          s2 += std::exp(2.0 * run[i]);
        }
        const double runs = static_cast<double>(b.replica_ln.size());
        const double mean = s / runs;
        const double se_ln = std::sqrt(std::max(0.0, s2 / runs - mean * mean) / (runs - 1.0)) / mean;
        CAPTURE(p.order, p.tau_s, e, e_gen, mean, se_ln);
        CHECK(std::fabs(std::log(mean / e_gen)) < 4.0 * se_ln + 0.05);
        // expected_sf.hpp (on this record): D^1 within 11 % of the pole sum up to T/100 and 37 % up to T/8,
        // D^2 and D^3 within 12 %.
        if (flicker) CHECK(std::fabs(std::log(e / e_gen)) < (p.order == 1U ? (p.tau_s <= 3.3 ? 0.12 : 0.33) : 0.13));
      }
    }
  }
}

TEST_CASE("bad input gets a clear message and no cause", "[explain]") {
  explain::ExplainOptions o;
  o.mc_runs = 10;
  explain::ExplainInput in;
  in.lsb_rad_s = 1e-5;
  in.tau0_s = 0.01;
  in.name = "rec";
  SECTION("constant data") {
    in.counts.assign(5000, 42);
    try {
      (void)explain::explain(in, o);
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("constant data") != std::string::npos);
    }
  }
  SECTION("too short") {
    const test::HiddenCase hc = test::make_control(1);
    std::vector<std::int64_t> c = test::make_record(hc);
    in.counts.assign(c.begin(), c.begin() + 300);
    try {
      (void)explain::explain(in, o);
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("too short") != std::string::npos);
    }
  }
  SECTION("all missing") {
    in.counts.assign(5000, 0);
    in.status.assign(5000, sf::SampleStatus::kMissing);
    try {
      (void)explain::explain(in, o);
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("no valid samples") != std::string::npos);
    }
  }
}

TEST_CASE("the JSON has the documented shape: exactly five top-level keys", "[explain]") {
  const test::HiddenCase hc = test::make_case(Component::kSinusoid, 30.0, 11);
  explain::ExplainInput in;
  in.counts = test::make_record(hc);
  in.lsb_rad_s = test::kLsbRadS;
  in.tau0_s = 0.01;
  in.name = "rec";
  explain::ExplainOptions o;
  o.mc_runs = 20;
  const explain::ExplainResult r = explain::explain(in, o);
  const nlohmann::json j = explain::to_json(r, o, {"rec", "c", "rad/s", 1.0, "cmd"});
  for (const char* k : {"baseline", "misfit", "causes", "extended", "gain"}) CHECK(j.contains(k));
  CHECK(j.size() == 5U);
  CHECK(j["baseline"]["components"] == nlohmann::json({"bias", "arw", "gm_angle"}));
  CHECK(j["baseline"].contains("chi2_dof"));
  REQUIRE(j["misfit"].is_array());
  REQUIRE(!j["misfit"].empty());
  const auto& m = j["misfit"][0];
  CHECK(m["tau_s"].size() == 2U);
  CHECK((m["direction"] == "above" || m["direction"] == "below"));
  REQUIRE(j["causes"].size() >= 1U);
  CHECK(j["causes"][0]["component"] == "sinusoid");
  CHECK(j["causes"][0]["params"].contains("f"));
  CHECK(j["causes"][0]["evidence"].is_string());
  for (const char* k : {"holdout_error_baseline", "holdout_error_extended", "aic_delta", "loop"}) CHECK(j["gain"].contains(k));
}

// explain's fits go through core/fit with explain's finite-record model: on exact expectations of a known
// model (including a bias step at a held time and bias instability at N = 1) the parameters come back.
TEST_CASE("explain's fit through core/fit recovers a model from its exact finite-record expectation", "[explain]") {
  const explain::RecordShape shape{0.01, test::kSamples * 0.01};
  model::Params truth = test::paper_truth();
  truth.set(Component::kBiasInstability, 3e-4);
  truth.set(Component::kBiasStep, 2e-3, 150.0);
  std::vector<explain::SfPoint> pts;
  for (std::uint32_t m : explain::half_octave_ladder(test::kSamples))
    for (unsigned n = 1; n <= 3; ++n) pts.push_back({n, m, m * 0.01, explain::expected_sf(truth, n, m * 0.01, shape), 1});
  explain::FitData d;
  d.points = &pts;
  d.shape = shape;
  d.sd_ln.assign(pts.size(), 0.01);
  model::Params fixed;
  fixed.set(Component::kBiasStep, 0.0, 150.0);
  const std::vector<Component> cs{Component::kBias, Component::kArw, Component::kGmAngle, Component::kBiasInstability,
                                  Component::kBiasStep};
  const explain::ModelFit f = explain::fit_model(cs, d, fixed);
  REQUIRE(f.ok);
  CHECK(f.chi2 < 1e-6);
  CHECK(f.free_params == 6U);
  for (Component c : cs) {
    CAPTURE(model::info(c).name);
    CHECK(f.params.get(c, 0) == Approx(truth.get(c, 0)).epsilon(1e-4));
  }
  CHECK(f.params.get(Component::kGmAngle, 1) == Approx(0.5).epsilon(1e-4));
  CHECK(f.params.get(Component::kBiasStep, 1) == 150.0);
}

// The loop view's prediction is core/loop's: for a ramp in the type-2 example loop the mean error is
// a2 / wn^2 (Eq. 20), and arw adds N^2 / (4 zeta wn) (Eq. 21: int N^2 / w^2 |H|^2 dw / 2 pi, closed form).
TEST_CASE("the loop view predicts Eq. 20 and Eq. 21 for the example loop", "[explain]") {
  const explain::LoopSpec spec;
  const double wn = 2.0 * driftwatch::kPi * spec.natural_hz;
  model::Params p;
  p.set(Component::kRamp, 1e-6);
  p.set(Component::kArw, 1e-3);
  const explain::LoopPrediction lp = explain::predict_loop(p, spec, 0.01);
  CHECK(lp.status == loop::LoopStatus::kOk);
  CHECK(lp.mean_rad == Approx(1e-6 / (wn * wn)).epsilon(1e-9));
  CHECK(lp.sigma2_random_rad2 == Approx(1e-6 / (4.0 * spec.zeta * wn)).epsilon(1e-4));
}

// A fit regression seen on measured data: on ADIS16405 imu3 z the baseline's best gm_angle sits near its alpha
// cap (a white-angle-like term), but one unlimited LM step could throw sigma to its lower bound, where it stayed
// (chi2 8 % worse). Reference: the best of fits with alpha held on a grid (no time constant to search).
TEST_CASE("explain's baseline fit on ADIS16405 imu3 z reaches the best gm_angle, not sigma = 0", "[explain][adis]") {
  DRIFTWATCH_REQUIRE_DATA(path, "imudata-adis16405/adis16405_imu3.csv.gz");
  io::TextOptions to;
  to.columns.push_back("gyro_z_dps");
  to.integrate = true;
  to.max_order = 3;
  const io::Recording rec = io::read_text(path, to);
  const io::Column& col = rec.columns.at(0);
  std::vector<std::int64_t> counts(col.counts.size());
  for (std::size_t k = 0; k < counts.size(); ++k) counts[k] = col.counts[k] / 5;  // 0.05 deg/s on the 0.01 grid
  const double lsb = col.quant.lsb * 5.0 * driftwatch::kPi / 180.0;
  const explain::RecordSf meas = explain::record_sf(counts, col.status, lsb, 0.01);
  explain::FitData d;
  d.points = &meas.points;
  d.shape = {0.01, static_cast<double>(counts.size()) * 0.01};
  for (const explain::SfPoint& p : meas.points) {
    const double edf = std::max(1.0, static_cast<double>(p.count) / (static_cast<double>(p.order) * p.m));
    d.sd_ln.push_back(std::sqrt(2.0 / edf + 1e-4));  // explain's rough sd before any band
  }
  const std::vector<Component> cs{Component::kBias, Component::kArw, Component::kGmAngle};
  const explain::ModelFit f = explain::fit_model(cs, d, model::Params{});
  REQUIRE(f.ok);
  // Reference: alpha held at each grid value, the rest fitted by core/fit directly.
  std::vector<model::SfPoint> mp;
  for (const explain::SfPoint& p : meas.points) {
    model::SfPoint q;
    q.order = p.order;
    q.tau_s = p.tau_s;
    q.sf = p.sf;
    mp.push_back(q);
  }
  fit::ComponentSet set;
  for (Component c : cs) set.add(c);
  double best = HUGE_VAL;
  for (double alpha : {10.0, 20.0, 30.0, 35.0, 40.0, 45.0, 50.0}) {
    fit::FitOptions o;
    o.model = {[](const void* ctx, const model::Params& p, unsigned n, double tau) {
                 return explain::expected_sf(p, n, tau, *static_cast<const explain::RecordShape*>(ctx));
               },
               &d.shape};
    o.ln_sd = d.sd_ln.data();
    o.fixed[static_cast<std::size_t>(Component::kGmAngle)][1] = true;
    o.fixed_value[static_cast<std::size_t>(Component::kGmAngle)][1] = alpha;
    o.grid_starts = 4;
    fit::FitResult r;
    if (fit::fit_sf(mp.data(), mp.size(), set, o, r) == fit::FitStatus::kOk) best = std::fmin(best, r.chi2);
  }
  CAPTURE(f.chi2, best, f.params.get(Component::kGmAngle), f.params.get(Component::kGmAngle, 1));
  CHECK(f.params.get(Component::kGmAngle) > 0.0);
  CHECK(f.chi2 <= best * 1.001);
}

namespace {
// A standard normal deviate from the suite's uniform stream (Box-Muller), for records made in these tests.
double box_muller(std::uint64_t& s) {
  const double u1 = std::max(test::uniform01(s), 1e-300), u2 = test::uniform01(s);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * driftwatch::kPi * u2);
}
}  // namespace

TEST_CASE("RatePeriodogram: several searches of one record give spectral_peak's results bit for bit", "[explain]") {
  // explain's sinusoid searches share one RatePeriodogram (its FFT, backgrounds and refinements kept): every
  // search must return what a fresh spectral_peak returns, whatever was searched before, in any order, also
  // from several threads at once.
  const double tau0 = 0.01;
  const std::size_t n = 30000;
  std::uint64_t s = 7;
  std::vector<double> x(n);
  double walk = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    walk += 0.01 * box_muller(s);
    x[i] = 0.2 * std::sin(2.0 * driftwatch::kPi * 2.345 * static_cast<double>(i) * tau0) +
           0.1 * std::sin(2.0 * driftwatch::kPi * 17.3 * static_cast<double>(i) * tau0) + box_muller(s) + walk;
  }
  const std::pair<double, double> ranges[] = {{0.8, 7.0}, {0.1, 50.0}, {10.0, 30.0}, {2.3, 2.4},
                                              {0.8, 7.0}, {30.0, 49.0}, {0.1, 50.0}, {5.0, 4.0}};
  auto same = [](const explain::SpectralPeak& a, const explain::SpectralPeak& b) {
    return a.found == b.found && a.f_hz == b.f_hz && a.amplitude == b.amplitude && a.f_stderr_hz == b.f_stderr_hz &&
           a.peak_to_background == b.peak_to_background;
  };
  std::vector<explain::SpectralPeak> fresh;
  for (const auto& r : ranges) fresh.push_back(explain::spectral_peak(x, tau0, r.first, r.second));
  CHECK(fresh[0].f_hz == Approx(2.345).epsilon(1e-3));  // the searches find different lines
  CHECK(fresh[2].f_hz == Approx(17.3).epsilon(1e-3));
  CHECK_FALSE(fresh[7].found);
  const explain::RatePeriodogram shared(x, tau0);
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    CAPTURE(i);
    CHECK(same(shared.peak(ranges[i].first, ranges[i].second), fresh[i]));
  }
  const explain::RatePeriodogram threaded(x, tau0);
  std::vector<explain::SpectralPeak> got(fresh.size());
  explain::parallel_for(fresh.size(), 4, [&](std::size_t i) { got[i] = threaded.peak(ranges[i].first, ranges[i].second); });
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    CAPTURE(i);
    CHECK(same(got[i], fresh[i]));
  }
}

TEST_CASE("the periodogram peak finds a sinusoid's f within its Cramer-Rao stderr and rejects noise", "[explain]") {
  // A sin(2 pi f t + phi) in white noise plus a random walk (coloured background), f off the FFT grid.
  const double tau0 = 0.01;
  const std::size_t n = 20000;
  std::uint64_t s = 42;
  auto gauss = [&s]() { return box_muller(s); };
  double sum_z2 = 0.0, sum_ratio = 0.0;
  unsigned within = 0;
  const unsigned trials = 40;
  for (unsigned t = 0; t < trials; ++t) {
    const double f = 0.7 + 3.1 * test::uniform01(s);  // Hz
    const double phi = 6.283 * test::uniform01(s);
    const double a = 0.3, sigma = 1.0;  // peak ~ (a n / 2)^2 / (sigma^2 n) = 450 x background
    std::vector<double> x(n);
    double walk = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      walk += 0.01 * gauss();
      x[i] = a * std::sin(2.0 * driftwatch::kPi * f * static_cast<double>(i) * tau0 + phi) + sigma * gauss() + walk;
    }
    const explain::SpectralPeak pk = explain::spectral_peak(x, tau0, f / 3.0, f * 3.0);
    REQUIRE(pk.found);
    CAPTURE(t, f, pk.f_hz, pk.f_stderr_hz, pk.amplitude, pk.peak_to_background);
    // Independent value: the Cramer-Rao bound with the generating sigma and A (Kay 1993, Eq. 3.41).
    const double crlb = std::sqrt(24.0 * sigma * sigma / (a * a * std::pow(static_cast<double>(n), 3))) /
                        (2.0 * driftwatch::kPi * tau0);
    CHECK(pk.f_stderr_hz == Approx(crlb).epsilon(0.4));  // the background median of ~180 bins: ~6 % sd
    sum_ratio += pk.f_stderr_hz / crlb;
    CHECK(pk.amplitude == Approx(a).epsilon(0.2));
    CHECK(pk.peak_to_background > 50.0);
    const double z = (pk.f_hz - f) / crlb;
    sum_z2 += z * z;
    if (std::fabs(z) < 3.0) ++within;
  }
  // Efficient estimator: mean z^2 ~ 1 (40 trials: 0.5..2 holds with probability > 0.999).
  CHECK(sum_z2 / trials > 0.5);
  CHECK(sum_z2 / trials < 2.0);
  CHECK(within >= trials - 1U);
  CHECK(sum_ratio / trials == Approx(1.0).epsilon(0.15));
  // Noise only: no bin reaches the line threshold of explain (50 x background).
  for (unsigned t = 0; t < 20; ++t) {
    std::vector<double> x(n);
    for (double& v : x) v = gauss();
    const explain::SpectralPeak pk = explain::spectral_peak(x, tau0, 0.1, 50.0);
    REQUIRE(pk.found);
    CHECK(pk.peak_to_background < 50.0);
  }
  // Too short, or an empty range: nothing found.
  CHECK_FALSE(explain::spectral_peak(std::vector<double>(10, 1.0), tau0, 0.1, 1.0).found);
  CHECK_FALSE(explain::spectral_peak(std::vector<double>(1000, 1.0), tau0, 2.0, 1.0).found);
}

TEST_CASE("window-mean likelihoods tell a Gauss-Markov rate, a random walk and a step apart", "[explain]") {
  // Records generated here (exact AR(1) for the Gauss-Markov rate, summed white steps for the walk), plus
  // white rate noise of known variance per sample; the window noise given to the tests is that variance
  // over the window length.
  const double tau0 = 0.01;
  const std::size_t n = 32768;
  std::uint64_t s = 7;
  auto gauss = [&s]() { return box_muller(s); };
  const double white_sd = 0.01;  // rad/s per sample
  unsigned gm_right = 0, rw_right = 0, step_right = 0, beta_within = 0;
  const unsigned trials = 10;
  for (unsigned t = 0; t < trials; ++t) {
    const double beta = 0.3;  // 1/s: beta T = 98
    const double sigma = 0.05;
    const double phi = std::exp(-beta * tau0);
    std::vector<double> gm(n), rw(n), st(n);
    double x = sigma * gauss(), w = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      x = phi * x + sigma * std::sqrt(1.0 - phi * phi) * gauss();
      w += 0.002 * gauss();
      gm[i] = x + white_sd * gauss();
      rw[i] = w + white_sd * gauss();
      st[i] = (i >= n / 3 ? 0.05 : 0.0) + white_sd * gauss();
    }
    const double len = static_cast<double>(n / 64);
    const double noise64 = white_sd * white_sd / len;
    const explain::GmVsRrw a = explain::gm_vs_rrw(gm, tau0, noise64, noise64);
    const explain::GmVsRrw b = explain::gm_vs_rrw(rw, tau0, noise64, noise64);
    REQUIRE(a.valid);
    REQUIRE(b.valid);
    CAPTURE(t, a.lnl_gm, a.lnl_rrw, a.beta, b.lnl_gm, b.lnl_rrw);
    if (a.lnl_gm > a.lnl_rrw + 2.0) ++gm_right;
    if (b.lnl_gm < b.lnl_rrw + 2.0) ++rw_right;
    if (a.beta > beta / 2.0 && a.beta < beta * 2.0) ++beta_within;
    const double noise32 = white_sd * white_sd / static_cast<double>(n / 32);
    const explain::StepVsRrw c = explain::step_vs_rrw(st, tau0, noise32, static_cast<double>(n / 3) * tau0);
    REQUIRE(c.valid);
    if (c.lnl_step > c.lnl_rrw) ++step_right;
  }
  CHECK(gm_right >= trials - 1U);
  CHECK(rw_right >= trials - 1U);
  CHECK(beta_within >= trials - 1U);
  CHECK(step_right == trials);
  // profiled_lnl against the closed form for a diagonal covariance: weighted mean, chi2 and log det.
  const std::vector<double> mu{1.0, 2.0, 4.0};
  const std::vector<double> var{1.0, 2.0, 4.0};
  std::vector<double> cov(9, 0.0);
  for (std::size_t i = 0; i < 3; ++i) cov[i * 3 + i] = var[i];
  double sw = 0.0, swm = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    sw += 1.0 / var[i];
    swm += mu[i] / var[i];
  }
  const double m = swm / sw;
  double q = 0.0, ld = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    q += (mu[i] - m) * (mu[i] - m) / var[i];
    ld += std::log(var[i]);
  }
  const double expect = -0.5 * q - 0.5 * ld - 1.5 * std::log(2.0 * driftwatch::kPi);
  CHECK(explain::profiled_lnl(mu, cov) == Approx(expect).epsilon(1e-12));
  cov[0] = -1.0;  // not positive definite
  CHECK(explain::profiled_lnl(mu, cov) == -HUGE_VAL);
}

// Records made here: white rate noise plus a rate random walk (the wander), with or without one level shift
// at a known time, or with a ramp or a slow Gauss-Markov rate instead. The step must be located at its
// time and size; the wanders, however large, must not reach the threshold.
TEST_CASE("a single level shift is located in time; a random walk, a ramp and a slow Gauss-Markov rate are not",
          "[explain][step]") {
  const double tau0 = 0.01;
  const std::size_t n = 32768;
  const double duration = static_cast<double>(n) * tau0;
  std::uint64_t s = 11;
  auto gauss = [&s]() { return box_muller(s); };
  const double white_sd = 0.01, walk_sd = 5e-4, step = 0.1;  // rad/s per sample, rad/s
  const double beta = 0.1, gm_sigma = 0.05;                  // 1/s (beta T = 33), rad/s
  const double phi = std::exp(-beta * tau0);
  for (unsigned t = 0; t < 10; ++t) {
    const std::size_t at = n / 4 + t * (n / 20);  // 25 .. 70 % of the record
    std::vector<double> with(n), walk(n), ramp(n), gm(n);
    double w = 0.0, x = gm_sigma * gauss();
    for (std::size_t i = 0; i < n; ++i) {
      w += walk_sd * gauss();
      x = phi * x + gm_sigma * std::sqrt(1.0 - phi * phi) * gauss();
      const double white = white_sd * gauss();
      walk[i] = w + white;
      with[i] = walk[i] + (i >= at ? (t % 2U == 0U ? step : -step) : 0.0);
      ramp[i] = 1e-3 * static_cast<double>(i) * tau0 + white;
      gm[i] = x + white;
    }
    const explain::LocalStep a = explain::locate_step(with, tau0);
    CAPTURE(t, a.z, a.at_s, a.size_rad_s, a.window_s);
    REQUIRE(a.valid);
    CHECK(a.localised);
    CHECK(std::fabs(a.at_s - static_cast<double>(at) * tau0) <= 0.01 * duration);
    CHECK(a.size_rad_s == Approx(t % 2U == 0U ? step : -step).epsilon(0.2));
    for (const std::vector<double>* r : {&walk, &ramp, &gm}) {
      const explain::LocalStep b = explain::locate_step(*r, tau0);
      CAPTURE(b.z, b.at_s, b.window_s);
      REQUIRE(b.valid);
      CHECK_FALSE(b.localised);
    }
  }
  // Too short for the finest scale's robust sd: not valid, never localised.
  const explain::LocalStep c = explain::locate_step(std::vector<double>(500, 1.0), tau0);
  CHECK_FALSE(c.valid);
  CHECK_FALSE(c.localised);
}

// The sensor's output filter: white rate through a moving average of K = 2 samples (host-sim/sim's exact
// filtered_arw generator), with the paper model's bias and gm_angle. The filter lowers the first octaves
// (D^2 at tau0 is 2/3 of the unfiltered white rate's, docs/model.md), which gm_rate at its beta cap can
// also bend, but only by trading arw against its own white-like part. explain must name filtered_arw and
// recover the generator's N within 5 % (the long-tau white rate of 32768 samples holds N to ~1 %) and the
// window within 25 %.
namespace {
// explain on a simulated 100 Hz record of the hidden-effect suite's sensor, 30 Monte Carlo runs, no hold-out;
// the notes go into the failure message.
explain::ExplainResult explain_simulated(const test::HiddenCase& hc, const char* name, bool extended_band) {
  explain::ExplainInput in;
  in.counts = test::make_record(hc);
  in.lsb_rad_s = test::kLsbRadS;
  in.tau0_s = 1.0 / test::kRateHz;
  in.name = name;
  explain::ExplainOptions o;
  o.mc_runs = 30;
  o.threads = 2;
  o.extended_band = extended_band;
  o.holdout = false;
  explain::ExplainResult r = explain::explain(in, o);
  std::string notes;
  for (const std::string& s : r.notes) notes += s + "\n";
  UNSCOPED_INFO(notes);
  return r;
}
}  // namespace

TEST_CASE("explain names a moving-average output filter filtered_arw and keeps the white rate's N",
          "[explain][filter]") {
  constexpr double kN = 1e-3;       // rad/s^0.5, the generator's white rate
  constexpr double kWindow = 0.02;  // s: K = 2 samples at 100 Hz
  test::HiddenCase hc = test::make_control(4242);
  hc.truth = model::Params{};
  hc.truth.set(Component::kBias, 2e-4);
  hc.truth.set(Component::kFilteredArw, kN, 1.0 / kWindow);
  hc.truth.set(Component::kGmAngle, 5e-4, 0.5);
  const explain::ExplainResult r = explain_simulated(hc, "filtered", false);
  REQUIRE(!r.causes.empty());
  CHECK(std::string(model::info(r.causes[0].component).name) == "filtered_arw");
  const model::Params& ext = r.extended.fit.params;
  CHECK(!ext.has(Component::kArw));
  REQUIRE(ext.has(Component::kFilteredArw));
  CHECK(ext.get(Component::kFilteredArw, 0) == Approx(kN).epsilon(0.05));
  CHECK(1.0 / ext.get(Component::kFilteredArw, 1) == Approx(kWindow).epsilon(0.25));
}

// The output filter and a slow wander without any gm_angle: white rate through a 2-sample moving average
// plus flicker (bias_instability, its Allan floor crossing the white rate's -1/2 line near 10 s, as on
// ADIS16405). The paper baseline's gm_angle (Eq. 13), white above alpha, is a second white rate beside
// filtered_arw; the data do not need it. explain must drop it after a cause (removing it costs less than the
// BIC bar of a cause), end without it, and keep filtered_arw's N within 10 % of the generator's. (On this
// record a fit that keeps gm_angle leaves it a negligible share of the white rate; on measured data it took
// half, next test.)
TEST_CASE("explain drops the baseline's gm_angle that splits the white rate and keeps N", "[explain][filter]") {
  constexpr double kN = 1e-3;       // rad/s^0.5
  constexpr double kWindow = 0.02;  // s: 2 samples at 100 Hz
  constexpr double kB = 5e-4;       // rad/s: sigma_floor = 0.664 B = N / sqrt(10 s)
  test::HiddenCase hc = test::make_control(5151);
  hc.truth = model::Params{};
  hc.truth.set(Component::kBias, 2e-4);
  hc.truth.set(Component::kFilteredArw, kN, 1.0 / kWindow);
  hc.truth.set(Component::kBiasInstability, kB);
  const explain::ExplainResult r = explain_simulated(hc, "filter + flicker", true);
  REQUIRE(!r.causes.empty());
  CHECK(std::string(model::info(r.causes[0].component).name) == "filtered_arw");
  const model::Params& ext = r.extended.fit.params;
  const double gm_sigma = ext.get(Component::kGmAngle, 0), gm_alpha = ext.get(Component::kGmAngle, 1);
  CAPTURE(gm_sigma, gm_alpha);
  REQUIRE(ext.has(Component::kFilteredArw));
  CHECK(ext.get(Component::kFilteredArw, 0) == Approx(kN).epsilon(0.10));
  CHECK(!ext.has(Component::kGmAngle));
  CHECK(r.extended.status == "ok");
  REQUIRE(!r.gm_angle_review.empty());
  CHECK(r.gm_angle_review.back().dropped);
  CHECK(r.gm_angle_review.back().delta_bic < explain::ExplainOptions{}.min_delta_bic);
}

// The same on measured data: ADIS16405 imu2 gyro x, its first 3 * 10^5 samples (3000 s at 100 Hz). Without the
// review the extended model (filtered_arw, rrw) kept the paper baseline's gm_angle at alpha's lower bound,
// white over every tau: filtered_arw's N came out 0.88 of sigma(1 s) and the fit did not converge. Reference:
// the classic ARW of the same samples, sigma(1 s) * 60 = 2.421 deg/sqrt(h), from scripts/classic-allan.py
// (independent of driftwatch's code):
//   zcat adis16405_imu2.csv.gz | head -n 300001 > head.csv
//   scripts/classic-allan.py head.csv --rate 100 --columns gyro_x_dps
// explain's N must be within 10 % of it, the fit must converge, and gm_angle must be dropped.
TEST_CASE("explain on ADIS16405 imu2 x keeps one white rate within 10 % of sigma(1 s)", "[explain][adis][filter]") {
  DRIFTWATCH_REQUIRE_DATA(path, "imudata-adis16405/adis16405_imu2.csv.gz");
  constexpr std::size_t kHead = 300000;
  constexpr double kClassicArwDegSqrtH = 2.421;
  io::TextOptions to;
  to.columns.push_back("gyro_x_dps");
  to.integrate = true;
  to.max_order = 3;
  const io::Recording rec = io::read_text(path, to);
  const io::Column& col = rec.columns.at(0);
  REQUIRE(col.counts.size() >= kHead);
  explain::ExplainInput in;
  for (std::size_t k = 0; k < kHead; ++k) in.counts.push_back(col.counts[k] / 5);  // 0.05 deg/s on the 0.01 grid
  if (!col.status.empty()) in.status.assign(col.status.begin(), col.status.begin() + static_cast<std::ptrdiff_t>(kHead));
  in.lsb_rad_s = col.quant.lsb * 5.0 * driftwatch::kPi / 180.0;
  in.tau0_s = 0.01;
  in.name = "imu2 gyro_x_dps head";
  explain::ExplainOptions o;
  o.threads = 2;
  o.holdout = false;
  const explain::ExplainResult r = explain::explain(in, o);
  std::string notes;
  for (const std::string& s : r.notes) notes += s + "\n";
  CAPTURE(notes);
  const model::Params& ext = r.extended.fit.params;
  REQUIRE(ext.has(Component::kFilteredArw));
  const double n_deg_sqrt_h = ext.get(Component::kFilteredArw, 0) * 180.0 / driftwatch::kPi * 60.0;
  CHECK(n_deg_sqrt_h == Approx(kClassicArwDegSqrtH).epsilon(0.10));
  CHECK(r.extended.verdict != fit::Verdict::kNotConverged);
  CHECK(!ext.has(Component::kGmAngle));
  REQUIRE(!r.gm_angle_review.empty());
  CHECK(r.gm_angle_review.front().dropped);
}

// Resonance against sinusoid (ResonanceVsTone, explain.hpp) both ways, and a control: the paper's model plus
// (a) a resonance (driftsim's generator: a complex Gauss-Markov rate) at f0 = 5 Hz, Q = 20 (half-power width
// 0.25 Hz, 10 Welch bins of 100/4096 Hz), (b) a pure tone at 5 Hz of the same rms, (c) neither. (a) must name
// resonance first with f0 within 2 % and Q within a factor 1.5 of the truth; (b) sinusoid, never resonance;
// (c) no cause.
namespace {
constexpr double kResF0 = 5.0;
constexpr double kResQ = 20.0;
constexpr double kResSigma = 3e-3;  // rad/s
bool names(const explain::ExplainResult& r, Component c) {
  for (const explain::Cause& k : r.causes)
    if (k.component == c) return true;
  return false;
}
}  // namespace

TEST_CASE("explain names a hidden resonance with its f0 and Q", "[explain][resonance]") {
  test::HiddenCase hc = test::make_control(6161);
  hc.truth.set(Component::kResonance, kResSigma, kPi * kResF0 / kResQ, kResF0);
  const explain::ExplainResult r = explain_simulated(hc, "resonance", false);
  REQUIRE(!r.causes.empty());
  CHECK(std::string(model::info(r.causes[0].component).name) == "resonance");
  CHECK(!names(r, Component::kSinusoid));
  const model::Params& ext = r.extended.fit.params;
  REQUIRE(ext.has(Component::kResonance));
  const double f0 = ext.get(Component::kResonance, 2), beta = ext.get(Component::kResonance, 1);
  CAPTURE(f0, beta, kPi * f0 / beta, ext.get(Component::kResonance, 0));
  CHECK(f0 == Approx(kResF0).epsilon(0.02));
  CHECK(kPi * f0 / beta / kResQ > 1.0 / 1.5);
  CHECK(kPi * f0 / beta / kResQ < 1.5);
  CHECK(r.resonance_vs_tone.tested);
}

TEST_CASE("explain names a pure tone sinusoid, not resonance", "[explain][resonance]") {
  test::HiddenCase hc = test::make_control(6262);
  hc.truth.set(Component::kSinusoid, kResSigma * std::sqrt(2.0), kResF0);  // the same rms as the resonance
  const explain::ExplainResult r = explain_simulated(hc, "tone", false);
  REQUIRE(!r.causes.empty());
  CHECK(std::string(model::info(r.causes[0].component).name) == "sinusoid");
  CHECK(!names(r, Component::kResonance));
  CHECK(!r.extended.fit.params.has(Component::kResonance));
}

TEST_CASE("explain names neither a resonance nor a sinusoid on a control", "[explain][resonance]") {
  const test::HiddenCase hc = test::make_control(6363);
  const explain::ExplainResult r = explain_simulated(hc, "control", false);
  CHECK(r.causes.empty());
  CHECK(!r.extended.fit.params.has(Component::kResonance));
  CHECK(!r.extended.fit.params.has(Component::kSinusoid));
}
