// The structure functions of generated data match the model's D^N(tau), component by component and in
// mixtures. Orders 1-3, octave tau = 1..1024 tau0, the production estimator
// (core/sf, full overlap).
//
// Random components: R independent records (seeds kSeed0 + r) per case. Two checks per (tau, N):
//  1. single-record coverage: the 95% chi-square interval of each record's estimate,
//     [D^ nu / chi2_0.975(nu), D^ nu / chi2_0.025(nu)], with nu = 2 mean^2 / var the EDF measured from
//     the Monte Carlo spread (core/stats does not exist yet), must contain the model in >= 90% of the
//     (tau, N, record) points;
//  2. bias: the Monte Carlo mean must lie within the 99% interval of the model scaled by chi2(R nu) / (R nu)
//     in >= 90% of the (tau, N) points. This one catches a generator that is off by a few per cent.
// Deterministic components: the estimate must equal a naive double-precision structure function of the
// closed-form angle Phi(t_k) (Eq. 2) to 1e-4 relative (the estimator's input is quantised at 2^-30 of the
// largest rate).
// The model values come from core/model (model_sf) where it defines them, cross-checked against the
// closed forms in sf_harness.hpp (written independently of the generators), which also cover the orders
// core/model calls non-stationary (D^1 of rrw from its start, of band-limited flicker, of a ramp).
// When core/stats is built, a third check uses the interval driftwatch reports (GR03 EDF, power laws).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "model/components.hpp"
#include "sf_harness.hpp"
#include "sim/synth.hpp"

#include "model/structure_function.hpp"
#include "stats/chi2.hpp"
#include "stats/edf.hpp"
#include "stats/interval.hpp"

namespace {

using driftwatch::model::Component;
using driftwatch::model::Params;
using driftwatch::sim::SynthOptions;
namespace t = driftwatch::testing;

constexpr double kRateHz = 100.0;
constexpr double kTau0 = 1.0 / kRateHz;
constexpr std::size_t kSamples = 16384;
constexpr std::uint32_t kMMax = 1024;
constexpr unsigned kOrders = 3;
constexpr int kReps = 32;
constexpr std::uint64_t kSeed0 = 20260401;

double tau_of(std::uint32_t m) { return static_cast<double>(m) * kTau0; }

// Expected D^N at tau = m tau0 (rad^2); NaN means "not compared".
using Expected = std::function<double(unsigned order, std::uint32_t m)>;

struct Mc {
  std::vector<std::uint32_t> m;
  std::vector<std::vector<std::vector<double>>> v;  // v[N-1][level][rep]
  std::vector<std::vector<std::uint64_t>> count;    // count[N-1][level], the same for every record
};

// Chi-square quantile: core/stats when it is built (exact), else Wilson-Hilferty (sf_harness.hpp).
double chi2_q(double p, double nu) {
  return driftwatch::stats::chi2_quantile(p, nu);
}

Mc monte_carlo(const Params& p, const SynthOptions& opt, int reps) {
  Mc mc;
  for (int r = 0; r < reps; ++r) {
    const auto y = driftwatch::sim::generate_rates(p, kRateHz, kSamples, kSeed0 + static_cast<std::uint64_t>(r), {}, opt);
    const t::SfTable tab = t::estimate_sf(y, kTau0, kMMax, kOrders);
    if (r == 0) {
      mc.m = tab.m;
      mc.v.assign(kOrders, std::vector<std::vector<double>>(tab.m.size()));
      mc.count = tab.count;
    }
    for (unsigned n = 0; n < kOrders; ++n)
      for (std::size_t l = 0; l < tab.m.size(); ++l) mc.v[n][l].push_back(tab.d[n][l]);
  }
  return mc;
}

struct Coverage {
  int single_in = 0, single_total = 0;
  int mean_in = 0, mean_total = 0;
  std::string table;
};

Coverage coverage(const Mc& mc, const Expected& expected) {
  Coverage c;
  char line[256];
  for (unsigned n = 1; n <= kOrders; ++n) {
    for (std::size_t l = 0; l < mc.m.size(); ++l) {
      const double model = expected(n, mc.m[l]);
      if (std::isnan(model)) continue;
      const auto& v = mc.v[n - 1][l];
      double mean = 0.0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double var = 0.0;
      for (double x : v) var += (x - mean) * (x - mean);
      var /= static_cast<double>(v.size() - 1U);
      const double nu = std::fmax(1.0, 2.0 * mean * mean / var);
      const double lo_q = chi2_q(0.025, nu);
      const double hi_q = chi2_q(0.975, nu);
      int in = 0;
      for (double x : v) {
        if (model >= x * nu / hi_q && model <= x * nu / lo_q) ++in;
      }
      c.single_in += in;
      c.single_total += static_cast<int>(v.size());
      // The mean of R records is ~ model chi2(R nu) / (R nu); its 99% interval keeps the skew of the
      // chi-square (low-EDF points such as D^1 of flicker are far from normal).
      const double nu_all = nu * static_cast<double>(v.size());
      const bool mean_ok = mean >= model * t::chi2_quantile(nu_all, -2.575829) / nu_all &&
                           mean <= model * t::chi2_quantile(nu_all, 2.575829) / nu_all;  // nu_all >= 32
      c.mean_in += mean_ok ? 1 : 0;
      ++c.mean_total;
      std::snprintf(line, sizeof line, "N=%u m=%5u model=%.4e mean=%.4e ratio=%.4f edf=%.1e in=%d/%zu mean_ok=%d\n", n,
                    mc.m[l], model, mean, mean / model, nu, in, v.size(), mean_ok ? 1 : 0);
      c.table += line;
    }
  }
  return c;
}

constexpr int kNoAlpha = 99;

// Check 3 (core/stats): the interval driftwatch itself reports, sf_interval(D^, edf_sf(alpha, N, m, count),
// 0.95) with the GR03 EDF of the component's power law, contains the model in >= 90% of the (tau, N,
// record) points where that EDF is defined (alpha + 2N > 1; D^1 of flicker and rrw has none).
void check_stats_coverage(const char* name, const Mc& mc, const Expected& expected, int alpha) {
  namespace st = driftwatch::stats;
  int in = 0;
  int total = 0;
  for (unsigned n = 1; n <= kOrders; ++n) {
    if (alpha + 2 * static_cast<int>(n) <= 1) continue;
    for (std::size_t l = 0; l < mc.m.size(); ++l) {
      const double model = expected(n, mc.m[l]);
      const double edf = st::edf_sf(alpha, n, mc.m[l], mc.count[n - 1][l], 1);
      for (double x : mc.v[n - 1][l]) {
        const st::Interval ci = st::sf_interval(x, edf, 0.95);
        in += (st::interval_valid(ci) && model >= ci.low && model <= ci.high) ? 1 : 0;
        ++total;
      }
    }
  }
  std::printf("%-34s core/stats 95%% CI (alpha %d) coverage %4d/%4d\n", name, alpha, in, total);
  INFO(name << ": core/stats interval coverage " << in << "/" << total);
  REQUIRE(total > 0);
  CHECK(static_cast<double>(in) >= 0.90 * static_cast<double>(total));
}

void check_random_case(const char* name, const Params& p, const Expected& expected, const SynthOptions& opt = {},
                       int alpha = kNoAlpha) {
  const Mc mc = monte_carlo(p, opt, kReps);
  // The model values: core/model's model_sf (Eq. 15 sum) where it gives one, else the test's own closed
  // forms (non-stationary orders: D^1 of rrw from the started process, D^1 of the band-limited flicker,
  // time-dependent polynomial terms). Where both exist they must agree.
  int disagree = 0;
  const Expected model_values = [&](unsigned n, std::uint32_t m) {
    const double mine = expected(n, m);
    const driftwatch::model::SfValue v = driftwatch::model::model_sf(p, n, tau_of(m));
    if (v.ok()) {
      if (!(std::fabs(v.value - mine) <= 1e-9 * std::fabs(mine))) ++disagree;
      return v.value;
    }
    return mine;
  };
  if (alpha != kNoAlpha) check_stats_coverage(name, mc, model_values, alpha);
  const Coverage c = coverage(mc, model_values);
  CHECK(disagree == 0);
  INFO(name << " seeds " << kSeed0 << ".." << kSeed0 + kReps - 1 << "\n" << c.table);
  std::printf("%-34s single-record 95%% CI coverage %4d/%4d, MC-mean 99%% CI %2d/%2d\n", name, c.single_in,
              c.single_total, c.mean_in, c.mean_total);
  REQUIRE(c.single_total > 0);
  CHECK(static_cast<double>(c.single_in) >= 0.90 * static_cast<double>(c.single_total));
  CHECK(static_cast<double>(c.mean_in) >= 0.90 * static_cast<double>(c.mean_total));
}

// The flicker generator's pole grid, re-derived here from docs/driftsim.md (not read from the library):
// beta_i = 2 pi f_low 10^(i / ppd) up to the first f_i >= f_high, each an OU rate with variance B^2 ln(10) / (ppd pi).
double sf_flicker_realised(unsigned order, double b, double tau, double f_low, double f_high, unsigned ppd) {
  double s = 0.0;
  const double var = b * b * std::log(10.0) / static_cast<double>(ppd) / t::kPiTest;
  for (int i = 0;; ++i) {
    const double f = f_low * std::pow(10.0, static_cast<double>(i) / static_cast<double>(ppd));
    s += t::sf_gm_rate(order, std::sqrt(var), 2.0 * t::kPiTest * f, tau);
    if (f >= f_high * (1.0 - 1e-12)) break;
  }
  return s;
}

constexpr double kFlickerLowHz = 1e-4;
constexpr double kFlickerHighHz = 100.0 * kRateHz;  // the default: 100 x the internal rate

SynthOptions flicker_options() {
  SynthOptions o;
  o.flicker_low_hz = kFlickerLowHz;
  return o;
}

// bias_instability B = 1e-4 alone: D^1 of the generator's band-limited process, D^2 and D^3 ideal flicker.
double flicker_expected(unsigned n, std::uint32_t m) {
  if (n == 1U) return sf_flicker_realised(1, 1e-4, tau_of(m), kFlickerLowHz, kFlickerHighHz, 2);
  return t::sf_flicker_ideal(n, 1e-4, tau_of(m));
}

// The IEEE 952 set: arw, bias_instability, rrw, gm_rate.
Params ieee952_params() {
  Params p;
  p.set(Component::kArw, 1e-4);
  p.set(Component::kBiasInstability, 5e-5);
  p.set(Component::kRrw, 1e-5);
  p.set(Component::kGmRate, 2e-4, 3.0);
  return p;
}
double ieee952_expected(unsigned n, std::uint32_t m) {
  const double tau = tau_of(m);
  const double fl = n == 1U ? sf_flicker_realised(1, 5e-5, tau, kFlickerLowHz, kFlickerHighHz, 2)
                            : t::sf_flicker_ideal(n, 5e-5, tau);
  const double rrw = n == 1U ? t::sf1_rrw_started(1e-5, kTau0, kSamples, m) : t::sf_rrw(n, 1e-5, tau);
  return t::sf_arw(n, 1e-4, tau) + fl + rrw + t::sf_gm_rate(n, 2e-4, 3.0, tau);
}

// The paper's model (Eq. 14, without bias) plus white angle.
Params eq14_white_params() {
  Params p;
  p.set(Component::kArw, 2e-4);
  p.set(Component::kGmAngle, 5e-5, 2.0);
  p.set(Component::kWhiteAngle, 1e-5);
  return p;
}
double eq14_white_expected(unsigned n, std::uint32_t m) {
  return t::sf_arw(n, 2e-4, tau_of(m)) + t::sf_gm_angle(n, 5e-5, 2.0, tau_of(m)) + t::sf_white_angle(n, 1e-5);
}

// filtered_arw (N = 3e-4) with a window of t_cells cells of 1/cells_per_sample sample against the brute-force
// kernel integral on that grid (sf_harness.hpp).
void check_filtered_arw(const char* name, std::size_t t_cells, std::size_t cells_per_sample, const SynthOptions& opt) {
  const double ds = kTau0 / static_cast<double>(cells_per_sample);
  Params p;
  p.set(Component::kFilteredArw, 3e-4, 1.0 / (static_cast<double>(t_cells) * ds));
  CAPTURE(t_cells, cells_per_sample);
  check_random_case(name, p, [=](unsigned n, std::uint32_t m) {
    return t::sf_filtered_arw_numeric(n, 3e-4, t_cells, cells_per_sample * m, ds);
  }, opt);
}

}  // namespace

TEST_CASE("white_angle: D^N = C(2N, N) q^2 at every tau", "[sim][sf]") {
  Params p;
  p.set(Component::kWhiteAngle, 2e-5);
  check_random_case("white_angle", p, [](unsigned n, std::uint32_t) { return t::sf_white_angle(n, 2e-5); }, {}, 2);
}

TEST_CASE("arw: D^N = C(2N-2, N-1) N^2 tau", "[sim][sf]") {
  Params p;
  p.set(Component::kArw, 3e-4);
  check_random_case("arw", p, [](unsigned n, std::uint32_t m) { return t::sf_arw(n, 3e-4, tau_of(m)); }, {}, 0);
}

TEST_CASE("gm_angle: the Eq. 13 exponentially correlated angle", "[sim][sf]") {
  Params p;
  p.set(Component::kGmAngle, 1e-4, 1.0);
  check_random_case("gm_angle", p, [](unsigned n, std::uint32_t m) { return t::sf_gm_angle(n, 1e-4, 1.0, tau_of(m)); });
}

TEST_CASE("filtered_arw: white rate through a moving average of 0.75 and 2.5 samples", "[sim][sf]") {
  // Windows on the generator's 1/32-sample grid, so the synthesis is exact (no rounding of T).
  for (const std::size_t t_quarters : {3U, 10U}) check_filtered_arw("filtered_arw", t_quarters, 4U, {});  // T = 0.75, 2.5
}

TEST_CASE("gm_rate: exponentially correlated rate", "[sim][sf]") {
  Params p;
  p.set(Component::kGmRate, 1e-3, 0.5);
  check_random_case("gm_rate", p, [](unsigned n, std::uint32_t m) { return t::sf_gm_rate(n, 1e-3, 0.5, tau_of(m)); });
}

TEST_CASE("rrw: N >= 2 stationary closed form, N = 1 from the started process", "[sim][sf]") {
  Params p;
  p.set(Component::kRrw, 2e-5);
  check_random_case("rrw", p, [](unsigned n, std::uint32_t m) {
    return n == 1U ? t::sf1_rrw_started(2e-5, kTau0, kSamples, m) : t::sf_rrw(n, 2e-5, tau_of(m));
  }, {}, -2);
}

TEST_CASE("bias_instability: N >= 2 ideal flicker, N = 1 the generator's band-limited process", "[sim][sf]") {
  Params p;
  p.set(Component::kBiasInstability, 1e-4);
  check_random_case("bias_instability", p, flicker_expected, flicker_options(), -1);
}

TEST_CASE("bias_instability: the pole sum follows the ideal 1/f law inside its band", "[sim][sf]") {
  // No randomness: the realised process's D^N against the ideal, for tau from tau0 to 2e-3 / f_low, with
  // the default f_high (100 x the sample rate): the accuracy docs/driftsim.md states.
  for (unsigned ppd : {1U, 2U, 4U}) {
    for (unsigned n = 2; n <= 3; ++n) {
      for (double tau = kTau0; tau <= 2e-3 / kFlickerLowHz; tau *= 1.25) {
        const double real = sf_flicker_realised(n, 1e-4, tau, kFlickerLowHz, kFlickerHighHz, ppd);
        const double ideal = t::sf_flicker_ideal(n, 1e-4, tau);
        CAPTURE(ppd, n, tau, real / ideal);
        CHECK(std::fabs(real / ideal - 1.0) < (ppd == 1U ? 0.035 : 0.005));
      }
    }
  }
}

TEST_CASE("mixtures: the paper's model (Eq. 14) plus white angle", "[sim][sf]") {
  check_random_case("arw+gm_angle+white_angle", eq14_white_params(), eq14_white_expected);
}

TEST_CASE("mixtures: IEEE 952 set (arw, bias_instability, rrw, gm_rate)", "[sim][sf]") {
  check_random_case("arw+bias_instability+rrw+gm_rate", ieee952_params(), ieee952_expected, flicker_options());
}

TEST_CASE("fast draws (ziggurat, merged flicker innovations) carry the same law: IEEE 952 set and Eq. 14",
          "[sim][sf]") {
  // DrawMode::kFast changes the bits, not the process: the same closed forms hold.
  SynthOptions fast = flicker_options();
  fast.draws = driftwatch::sim::DrawMode::kFast;
  check_random_case("fast: arw+bias_instability+rrw+gm_rate", ieee952_params(), ieee952_expected, fast);
  Params b;
  b.set(Component::kBiasInstability, 1e-4);
  check_random_case("fast: bias_instability", b, flicker_expected, fast, -1);
  check_random_case("fast: arw+gm_angle+white_angle", eq14_white_params(), eq14_white_expected, fast);
}

TEST_CASE("fast draws: filtered_arw is exact for windows off the reference generator's 1/32-sample grid",
          "[sim][sf]") {
  // T = 0.7 and 2.3 samples (22.4 and 73.6 grid cells): the two-cell draw needs no rounding of T.
  SynthOptions fast;
  fast.draws = driftwatch::sim::DrawMode::kFast;
  for (const std::size_t t_tenths : {7U, 23U}) check_filtered_arw("fast: filtered_arw", t_tenths, 10U, fast);
}

namespace {

// Naive D^N of the points Phi(k tau0), k = 0..n, from a closed-form angle, in long double.
double naive_sf(const std::function<long double(long double)>& phi, unsigned order, std::uint32_t m, std::size_t n) {
  const std::size_t span = static_cast<std::size_t>(order) * m;
  long double s = 0.0L;
  std::size_t count = 0;
  for (std::size_t k = 0; k + span <= n; ++k) {
    long double d = 0.0L;
    for (unsigned j = 0; j <= order; ++j) {
      const long double c = ((order - j) % 2U == 0U ? 1.0L : -1.0L) * static_cast<long double>(t::choose(static_cast<int>(order), static_cast<int>(j)));
      d += c * phi(static_cast<long double>(k + j * m) * static_cast<long double>(kTau0));
    }
    s += d * d;
    ++count;
  }
  return static_cast<double>(s / static_cast<long double>(count));
}

void check_deterministic(const char* name, const Params& p, const std::function<long double(long double)>& phi) {
  const auto y = driftwatch::sim::generate_rates(p, kRateHz, kSamples, 1);
  const t::SfTable tab = t::estimate_sf(y, kTau0, kMMax, kOrders);
  int compared = 0;
  for (unsigned n = 1; n <= kOrders; ++n) {
    for (std::size_t l = 0; l < tab.m.size(); ++l) {
      const double ref = naive_sf(phi, n, tab.m[l], kSamples);
      CAPTURE(name, n, tab.m[l], ref, tab.d[n - 1][l]);
      const double scale = std::fmax(ref, 1e-300);
      // For terms that vanish at this order (e.g. D^2 of a bias), compare against the order-1 size instead.
      const double floor_v = naive_sf(phi, 1, tab.m[l], kSamples) * 1e-12;
      CHECK(std::fabs(tab.d[n - 1][l] - ref) <= 1e-4 * scale + floor_v);
      ++compared;
    }
  }
  CHECK(compared == static_cast<int>(kOrders * tab.m.size()));
}

}  // namespace

TEST_CASE("deterministic terms: the integrated angle is Phi(t_k) of Eq. 2 exactly", "[sim][sf]") {
  {
    Params p;
    p.set(Component::kBias, 1e-3);
    check_deterministic("bias", p, [](long double tt) { return 1e-3L * tt; });
  }
  {
    Params p;
    p.set(Component::kRamp, 2e-5);
    check_deterministic("ramp", p, [](long double tt) { return 2e-5L * tt * tt / 2.0L; });
  }
  {
    Params p;
    p.set(Component::kPoly, 3e-7, -4e-9);
    check_deterministic("poly", p, [](long double tt) { return 3e-7L * tt * tt * tt / 3.0L - 4e-9L * tt * tt * tt * tt / 4.0L; });
  }
  {
    Params p;
    p.set(Component::kSinusoid, 1e-3, 0.37);
    const long double w = 2.0L * 3.141592653589793238462643383279502884L * 0.37L;
    check_deterministic("sinusoid", p, [w](long double tt) { return 1e-3L * (1.0L - std::cos(w * tt)) / w; });
  }
  {
    Params p;
    p.set(Component::kBiasStep, 5e-4, 40.005);
    check_deterministic("bias_step", p, [](long double tt) { return tt > 40.005L ? 5e-4L * (tt - 40.005L) : 0.0L; });
  }
  {
    Params p;  // everything deterministic at once (Eq. 1)
    p.set(Component::kBias, -2e-3);
    p.set(Component::kRamp, 1e-5);
    p.set(Component::kPoly, 1e-7, 1e-9);
    p.set(Component::kSinusoid, 2e-4, 3.3);
    const long double w = 2.0L * 3.141592653589793238462643383279502884L * 3.3L;
    check_deterministic("bias+ramp+poly+sinusoid", p, [w](long double tt) {
      return -2e-3L * tt + 1e-5L * tt * tt / 2.0L + 1e-7L * tt * tt * tt / 3.0L + 1e-9L * tt * tt * tt * tt / 4.0L +
             2e-4L * (1.0L - std::cos(w * tt)) / w;
    });
  }
}

TEST_CASE("mixtures: deterministic and random terms together (bias + ramp + arw + gm_angle)", "[sim][sf]") {
  // E[D^] = the deterministic naive SF + the random model (cross terms have zero mean).
  Params p;
  p.set(Component::kBias, 1e-4);
  p.set(Component::kRamp, 1e-6);
  p.set(Component::kArw, 1e-4);
  p.set(Component::kGmAngle, 2e-5, 0.3);
  const auto phi = [](long double tt) { return 1e-4L * tt + 1e-6L * tt * tt / 2.0L; };
  check_random_case("bias+ramp+arw+gm_angle", p, [&](unsigned n, std::uint32_t m) {
    return naive_sf(phi, n, m, kSamples) + t::sf_arw(n, 1e-4, tau_of(m)) + t::sf_gm_angle(n, 2e-5, 0.3, tau_of(m));
  });
}

TEST_CASE("decimation without low-pass is an exact boxcar: the output still carries the model", "[sim][sf]") {
  Params p;
  p.set(Component::kArw, 3e-4);
  p.set(Component::kGmAngle, 1e-4, 1.0);
  driftwatch::sim::SensorEffects fx;
  fx.decimation = 8;
  Mc mc;
  for (int r = 0; r < kReps; ++r) {
    const auto y = driftwatch::sim::generate_rates(p, kRateHz, kSamples, kSeed0 + 1000U + static_cast<std::uint64_t>(r), fx);
    const t::SfTable tab = t::estimate_sf(y, kTau0, kMMax, kOrders);
    if (r == 0) {
      mc.m = tab.m;
      mc.v.assign(kOrders, std::vector<std::vector<double>>(tab.m.size()));
    }
    for (unsigned n = 0; n < kOrders; ++n)
      for (std::size_t l = 0; l < tab.m.size(); ++l) mc.v[n][l].push_back(tab.d[n][l]);
  }
  const Coverage c = coverage(mc, [](unsigned n, std::uint32_t m) {
    return t::sf_arw(n, 3e-4, tau_of(m)) + t::sf_gm_angle(n, 1e-4, 1.0, tau_of(m));
  });
  INFO(c.table);
  CHECK(static_cast<double>(c.single_in) >= 0.90 * static_cast<double>(c.single_total));
  CHECK(static_cast<double>(c.mean_in) >= 0.90 * static_cast<double>(c.mean_total));
}

TEST_CASE("the test's closed forms agree with core/model's component_sf", "[sim][sf][model]") {
  namespace m = driftwatch::model;
  struct Row {
    Component c;
    double p[2];
    std::function<double(unsigned, double)> mine;
  };
  const std::vector<Row> rows = {
      {Component::kWhiteAngle, {2e-5, 0}, [](unsigned n, double) { return t::sf_white_angle(n, 2e-5); }},
      {Component::kArw, {3e-4, 0}, [](unsigned n, double tau) { return t::sf_arw(n, 3e-4, tau); }},
      {Component::kGmAngle, {1e-4, 1.0}, [](unsigned n, double tau) { return t::sf_gm_angle(n, 1e-4, 1.0, tau); }},
      {Component::kGmRate, {1e-3, 0.5}, [](unsigned n, double tau) { return t::sf_gm_rate(n, 1e-3, 0.5, tau); }},
  };
  for (const Row& r : rows) {
    for (unsigned n = 1; n <= 3; ++n) {
      for (double tau = kTau0; tau < 20.0; tau *= 2.0) {
        const m::SfValue v = m::component_sf(r.c, r.p, n, tau);
        CAPTURE(m::info(r.c).name, n, tau, v.value, r.mine(n, tau));
        REQUIRE(v.ok());
        CHECK(v.value == Approx(r.mine(n, tau)).epsilon(1e-9));
      }
    }
  }
  for (unsigned n = 2; n <= 3; ++n) {
    for (double tau = kTau0; tau < 20.0; tau *= 2.0) {
      const double prr[m::kMaxParams] = {2e-5, 0};
      const double pbi[m::kMaxParams] = {1e-4, 0};
      CAPTURE(n, tau);
      CHECK(m::component_sf(Component::kRrw, prr, n, tau).value == Approx(t::sf_rrw(n, 2e-5, tau)).epsilon(1e-9));
      CHECK(m::component_sf(Component::kBiasInstability, pbi, n, tau).value ==
            Approx(t::sf_flicker_ideal(n, 1e-4, tau)).epsilon(1e-9));
    }
  }
  // filtered_arw: the three branches of the closed form (tau >= T, N tau <= T, between) against the brute-force
  // kernel integral, windows of 0.75, 2.5 and 9 samples.
  for (const std::size_t t_quarters : {3U, 10U, 36U}) {  // T = 0.75, 2.5 and 9 samples
    const double pfa[m::kMaxParams] = {3e-4, 1.0 / (static_cast<double>(t_quarters) * 0.25 * kTau0)};
    for (unsigned n = 1; n <= 3; ++n) {
      for (std::uint32_t m = 1; m <= 32U; m *= 2U) {
        CAPTURE(t_quarters, n, m);
        CHECK(m::component_sf(Component::kFilteredArw, pfa, n, tau_of(m)).value ==
              Approx(t::sf_filtered_arw_numeric(n, 3e-4, t_quarters, 4U * m, 0.25 * kTau0)).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("the checks have power: a model 5% off fails the bias check", "[sim][sf]") {
  // The same Monte Carlo as the arw case against 1.05 x the model: the single-record check may still pass
  // (one record cannot see 5%), the Monte Carlo mean must not.
  Params p;
  p.set(Component::kArw, 3e-4);
  const Mc mc = monte_carlo(p, {}, kReps);
  const Coverage c = coverage(mc, [](unsigned n, std::uint32_t m) { return 1.05 * t::sf_arw(n, 3e-4, tau_of(m)); });
  INFO(c.table);
  CHECK(static_cast<double>(c.mean_in) < 0.90 * static_cast<double>(c.mean_total));
}
