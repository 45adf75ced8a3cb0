// The hidden-effect suite (docs/validation.md): records from the paper's model plus one hidden component (chosen by
// seed, effect size from barely visible to dominant); explain runs blind and must name the component,
// estimate its parameters within the tolerances below and report a positive gain; control records with no
// hidden effect must report no cause. Prints the detection table (docs/explain.md) to stdout.
//
// Tolerances (stated): amplitude within a factor 2; gm_rate beta within a factor 2; sinusoid f within 10 %;
// resonance f0 within 10 % and Q = pi f0 / beta within a factor 2;
// bias_step time within 5 % of the record, size with the right sign; gain: two-fold hold-out error of the
// extended model below the baseline's.
// Detectability threshold: effect size z >= 300 (hidden_effect.hpp: the hidden component lifts ln D^N by
// 300 standard deviations of the estimate at its most visible point);
// required there: >= 95 % correct per component kind (over 2 magnitudes x seeds), controls <= 5 % false.
// The threshold was chosen after looking at the detection table of the default seeds (offset 0). It is
// validated on seeds never used to choose it: DRIFTWATCH_EXPLAIN_SEED_OFFSET=N adds N to every case and
// control seed (docs/validation.md: offsets 1000000 and 3000000 are the development seeds the decision
// rules were tuned on; the validation seeds are N = 5000000). DRIFTWATCH_EXPLAIN_VERBOSE=1 prints every case's notes.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "explain/explain.hpp"
#include "hidden_effect.hpp"

using namespace driftwatch;
using model::Component;

namespace {

constexpr double kThreshold = 300.0;

// CI: the sizes at and above the threshold, 3 seeds each. DRIFTWATCH_EXPLAIN_FULL=1: every size (the
// detection table of docs/explain.md); DRIFTWATCH_EXPLAIN_SEEDS=K: K seeds per cell.
unsigned seeds_per_cell() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_SEEDS");
  if (e != nullptr && std::atoi(e) > 0) return static_cast<unsigned>(std::atoi(e));
  return 3;
}
bool full_table() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_FULL");
  return e != nullptr && e[0] == '1';
}
// Added to every seed (0: the seeds the threshold was chosen on).
std::uint64_t seed_offset() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_SEED_OFFSET");
  return e != nullptr ? std::strtoull(e, nullptr, 10) : 0U;
}
// DRIFTWATCH_EXPLAIN_VERBOSE=1: every case's verdict and notes.
bool verbose() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_VERBOSE");
  return e != nullptr && e[0] == '1';
}
// Control records: 30 in CI, 60 with the full table; DRIFTWATCH_EXPLAIN_CONTROLS=K: K.
unsigned control_count() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_CONTROLS");
  if (e != nullptr && std::atoi(e) > 0) return static_cast<unsigned>(std::atoi(e));
  return full_table() ? 60U : 30U;
}

// DRIFTWATCH_EXPLAIN_BAND_DRAWS=reference: the bands' replicas with sim::DrawMode::kReference (driftsim's
// bits) instead of explain's default kFast (docs/benchmarks.md).
sim::DrawMode band_draws() {
  const char* e = std::getenv("DRIFTWATCH_EXPLAIN_BAND_DRAWS");
  return e != nullptr && std::string(e) == "reference" ? sim::DrawMode::kReference : sim::DrawMode::kFast;
}

explain::ExplainOptions suite_options(std::uint64_t seed) {
  explain::ExplainOptions o;
  o.band_draws = band_draws();
  o.mc_runs = 30;
  o.threads = 1;
  o.seed = seed;
  o.extended_band = false;
  return o;
}

explain::ExplainResult run_case(const test::HiddenCase& hc) {
  explain::ExplainInput in;
  in.counts = test::make_record(hc);
  in.lsb_rad_s = test::kLsbRadS;
  in.tau0_s = 1.0 / test::kRateHz;
  in.name = "hidden";
  return explain::explain(in, suite_options(hc.seed + 1U));
}

struct Verdict {
  bool named = false;
  bool only = false;
  bool params_ok = false;
  bool gain_ok = false;
  // Correct: the first named cause is the hidden component, its parameters are within tolerance and the
  // gain is positive. Further causes are counted separately ("extra").
  bool correct() const { return named && params_ok && gain_ok; }
  std::string why;
};

Verdict judge(const test::HiddenCase& hc, const explain::ExplainResult& r) {
  Verdict v;
  char buf[512];
  const explain::Cause* c = nullptr;
  if (!r.causes.empty() && r.causes[0].component == hc.hidden) c = &r.causes[0];
  v.named = c != nullptr;
  v.only = r.causes.size() == 1U;
  std::string named;
  for (const explain::Cause& k : r.causes) named += std::string(model::info(k.component).name) + " ";
  if (c != nullptr) {
    const double amp_ratio = std::fabs(c->params[0] / hc.p[0]);
    bool ok = amp_ratio > 0.5 && amp_ratio < 2.0;
    const double duration = static_cast<double>(test::kSamples) / test::kRateHz;
    switch (hc.hidden) {
      case Component::kGmRate: ok = ok && c->params[1] / hc.p[1] > 0.5 && c->params[1] / hc.p[1] < 2.0; break;
      case Component::kSinusoid: ok = ok && std::fabs(c->params[1] / hc.p[1] - 1.0) < 0.1; break;
      case Component::kResonance:  // f0 within 10 %, Q = pi f0 / beta within a factor 2
        ok = ok && std::fabs(c->params[2] / hc.p[2] - 1.0) < 0.1 &&
             (c->params[2] / c->params[1]) / (hc.p[2] / hc.p[1]) > 0.5 &&
             (c->params[2] / c->params[1]) / (hc.p[2] / hc.p[1]) < 2.0;
        break;
      case Component::kBiasStep:
        ok = ok && std::fabs(c->params[1] - hc.p[1]) < 0.05 * duration && (c->params[0] > 0.0) == (hc.p[0] > 0.0);
        break;
      default: break;
    }
    v.params_ok = ok;
    std::snprintf(buf, sizeof buf, "est %.3g %.3g true %.3g %.3g", c->params[0], c->params[1], hc.p[0], hc.p[1]);
    v.why = buf;
  }
  v.gain_ok = r.gain.holdout_extended < r.gain.holdout_baseline;
  std::snprintf(buf, sizeof buf, " | causes: %s| holdout %.3g -> %.3g (first->second %.3g -> %.3g) | misfit runs %zu",
                named.c_str(), r.gain.holdout_baseline, r.gain.holdout_extended, r.gain.holdout_first_to_second_baseline,
                r.gain.holdout_first_to_second_extended, r.baseline.misfit.size());
  v.why += buf;
  return v;
}

const double kSizes[] = {3.0, 10.0, 30.0, 100.0, 300.0, 1000.0};

void run_kind(Component kind) {
  const unsigned seeds = seeds_per_cell();
  unsigned above_total = 0, above_ok = 0;
  std::string row = std::string("| ") + model::info(kind).name + " |";
  unsigned extra = 0, judged = 0;
  for (double size : kSizes) {
    if (!full_table() && size < kThreshold) {
      row += " - |";
      continue;
    }
    unsigned ok = 0;
    for (unsigned s = 0; s < seeds; ++s) {
      const std::uint64_t seed = seed_offset() + 1000U * static_cast<unsigned>(kind) + 10U * s +
                                 static_cast<std::uint64_t>(std::log(size) * 7.0);
      const test::HiddenCase hc = test::make_case(kind, size, seed);
      const explain::ExplainResult r = run_case(hc);
      const Verdict v = judge(hc, r);
      if (v.correct()) ++ok;
      if (v.named) {
        ++judged;
        if (!v.only) ++extra;
      }
      if (verbose()) {
        std::printf("  case %s r=%g seed=%llu: %s %s\n", model::info(kind).name, size, static_cast<unsigned long long>(seed),
                    v.correct() ? "ok" : "MISS", v.why.c_str());
        for (const std::string& note : r.notes) std::printf("    note: %s\n", note.c_str());
      }
      if (size >= kThreshold) {
        ++above_total;
        if (v.correct()) ++above_ok;
        if (!v.correct()) {
          std::printf("  miss %s r=%g seed=%llu: %s\n", model::info(kind).name, size,
                      static_cast<unsigned long long>(seed), v.why.c_str());
          for (const std::string& note : r.notes) std::printf("    note: %s\n", note.c_str());
          for (const explain::Candidate& cd : r.candidates)
            if (cd.ok)
              std::printf("    candidate %s: dBIC %.4g params %.3g %.3g\n", model::info(cd.component).name, cd.delta_bic,
                          cd.params.get(cd.component, 0), cd.params.get(cd.component, 1));
        }
      }
    }
    char cell[32];
    std::snprintf(cell, sizeof cell, " %u/%u |", ok, seeds);
    row += cell;
  }
  char tail[64];
  std::snprintf(tail, sizeof tail, " %u/%u |", extra, judged);
  row += tail;
  std::printf("%s (seed offset %llu, %u seeds per cell)\n", row.c_str(), static_cast<unsigned long long>(seed_offset()), seeds);
  std::fflush(stdout);
  CAPTURE(model::info(kind).name, above_ok, above_total);
  CHECK(static_cast<double>(above_ok) >= 0.95 * static_cast<double>(above_total));
}

}  // namespace

TEST_CASE("explain names a hidden ramp", "[explain][hidden]") { run_kind(Component::kRamp); }
TEST_CASE("explain names hidden white angle noise", "[explain][hidden]") { run_kind(Component::kWhiteAngle); }
TEST_CASE("explain names a hidden Gauss-Markov rate", "[explain][hidden]") { run_kind(Component::kGmRate); }
TEST_CASE("explain names hidden bias instability", "[explain][hidden]") { run_kind(Component::kBiasInstability); }
TEST_CASE("explain names a hidden rate random walk", "[explain][hidden]") { run_kind(Component::kRrw); }
TEST_CASE("explain names a hidden sinusoid", "[explain][hidden]") { run_kind(Component::kSinusoid); }
TEST_CASE("explain names a hidden bias step", "[explain][hidden]") { run_kind(Component::kBiasStep); }
TEST_CASE("explain names a hidden resonance", "[explain][hidden]") { run_kind(Component::kResonance); }

TEST_CASE("explain reports no cause on control records", "[explain][hidden]") {
  const unsigned n = control_count();
  const std::uint64_t first = 90000U + seed_offset();
  unsigned false_pos = 0;
  for (unsigned s = 0; s < n; ++s) {
    const std::uint64_t seed = first + s;
    const test::HiddenCase hc = test::make_control(seed);
    const explain::ExplainResult r = run_case(hc);
    if (!r.causes.empty()) {
      ++false_pos;
      std::printf("  control seed %llu: named %s (dBIC %.3g)\n", static_cast<unsigned long long>(seed),
                  model::info(r.causes[0].component).name, r.causes[0].delta_bic);
    }
    double best = -1e300;
    const char* bn = "";
    for (const explain::Candidate& c : r.candidates)
      if (c.ok && c.delta_bic > best) {
        best = c.delta_bic;
        bn = model::info(c.component).name;
      }
    std::printf("  control seed %llu: misfit runs %zu, best candidate %s dBIC %.3g\n", static_cast<unsigned long long>(seed),
                r.baseline.misfit.size(), bn, best);
  }
  std::printf("| controls (no hidden effect) | false positives %u/%u | seeds %llu..%llu |\n", false_pos, n,
              static_cast<unsigned long long>(first), static_cast<unsigned long long>(first + n - 1U));
  CAPTURE(false_pos, n);
  CHECK(static_cast<double>(false_pos) <= 0.05 * static_cast<double>(n));
}
