// driftlab explain: what the drift model gets wrong on a measured record, its cause, the extended model and
// the gain. The pipeline: explain/explain.hpp; output: explain/report.hpp; docs/explain.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <new>
#include <nlohmann/json.hpp>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <pthread.h>
#include <time.h>

#include "command.hpp"
#include "explain/explain.hpp"
#include "explain/report.hpp"
#include "explain/sensor_grid.hpp"
#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/output_file.hpp"
#include "io/progress.hpp"
#include "io/recording.hpp"
#include "io/units.hpp"
#include "math_constants.hpp"

namespace driftwatch::host {
namespace {


const char* const kUsage =
    "usage: driftlab explain INPUT [--column NAME|INDEX] [--kind rate|angle] (--rate HZ | --tau0 S) [--unit U]\n"
    "                        [--binary i32le --lsb VALUE]\n"
    "                        [--baseline paper|MODEL.json] [--report DIR] [--json]\n"
    "                        [--runs N] [--seed S] [--threads T] [--loop-hz F] [--max-causes K] [--quiet]\n"
    "                        [--band-draws fast|reference] [--timing]\n"
    "Fits the baseline drift model to the record's structure functions D^1..D^3, shows where the measurement\n"
    "leaves the model's Monte Carlo band, names the component(s) that explain it, refits the extended model and\n"
    "measures the gain (hold-out halves, AIC/BIC, a control loop).\n"
    "  INPUT          text recording (as for driftlab sf), '-' for standard input, or --binary i32le counts\n"
    "  --column C     column by header name or 0-based index (required when the file has several)\n"
    "  --kind K       rate (default) or angle samples (angle: differenced to rates; D^1..D^3 unchanged)\n"
    "  --rate HZ      sample rate; or --tau0 S, the sample period (exactly one of the two)\n"
    "  --unit U       what the input is in: rad/s, mrad/s, deg/s, deg/h (rate), rad, mrad, deg (angle); required\n"
    "                 unless the column name ends in a unit suffix (_rad_s, _dps, _dph, _deg, ...; io/units.hpp)\n"
    "  --binary i32le raw little-endian int32 counts, --lsb VALUE input unit per count (as for driftlab sf)\n"
    "  (--orders, --taus and --overlap do not apply: explain estimates D^1..D^3 at its own taus)\n"
    "  --baseline B   paper (default: bias + arw + gm_angle, Eq. 14) or a JSON file\n"
    "                 {\"components\": [\"bias\", \"arw\", ...]} (or an object keyed by component name)\n"
    "  --report DIR   write DIR/README.md with PNG plots (gnuplot)\n"
    "  --json         print the result as JSON (default: a short text summary)\n"
    "  --runs N       Monte Carlo runs per band (default 50); --seed S (default 1); --threads T (default 2)\n"
    "  --loop-hz F    natural frequency of the example loop (default 0.05 Hz, zeta 0.7071)\n"
    "  --max-causes K at most K added components (default 3)\n"
    "  --band-draws D fast (default) or reference: how the bands' replicas are drawn (both exact; reference, the\n"
    "                 bits of driftsim's generators, takes ~6x the CPU; other replicas, so borderline decisions\n"
    "                 can differ)\n"
    "  --timing       per stage: wall time, CPU of the process and of its main thread, to stderr\n"
    "  --quiet        no progress on stderr (shown only when stderr is a terminal; DRIFTWATCH_PROGRESS=always|never\n"
    "                 overrides the terminal test)\n"
    "status (of the extended model): ok | misfit | not_converged | not_separable | unresolved:<param>,...\n"
    "exit status: 0 ok or unresolved; 3 misfit (results printed, warning on stderr); 4 not_converged or\n"
    "             not_separable; 1 input error; 2 usage\n";

using io::UsageError;

// --timing: per stage of explain (its progress stages, plus the reading before them) the wall time, the
// process's CPU and the main thread's; "other" is the CPU of the other threads. With --threads 2 (or 1)
// max(main, other) is what the stage takes on an idle machine, whatever the load it was measured under; its
// sum over the stages is printed as the critical path. POSIX clocks (host only).
class StageTiming {
 public:
  StageTiming() { pthread_getcpuclockid(pthread_self(), &main_clock_); }
  // Starts stage `name` and ends the one before (thread-safe; repeats of the current name are ignored).
  void stage(const std::string& name) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!marks_.empty() && marks_.back().name == name) return;
    marks_.push_back({name, now_s(CLOCK_MONOTONIC), now_s(CLOCK_PROCESS_CPUTIME_ID), now_s(main_clock_)});
  }
  void print(std::FILE* out) {
    stage("end");
    std::fprintf(out, "driftlab explain: timing (s)      wall     cpu    main   other\n");
    double wall = 0.0, cpu = 0.0, critical = 0.0;
    for (std::size_t i = 0; i + 1U < marks_.size(); ++i) {
      const Mark& a = marks_[i];
      const Mark& b = marks_[i + 1U];
      const double w = b.wall - a.wall, c = b.cpu - a.cpu, m = b.main - a.main;
      const double other = std::max(0.0, c - m);  // the two clocks are read a few microseconds apart
      std::fprintf(out, "  %-30s %7.2f %7.2f %7.2f %7.2f\n", a.name.c_str(), w, c, m, other);
      wall += w;
      cpu += c;
      critical += std::max(m, other);
    }
    std::fprintf(out, "  total: wall %.2f, cpu %.2f, critical path (sum of max(main, other)) %.2f\n", wall, cpu, critical);
  }

 private:
  struct Mark {
    std::string name;
    double wall, cpu, main;
  };
  static double now_s(clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }
  clockid_t main_clock_{};
  std::mutex mutex_;
  std::vector<Mark> marks_;
};

unsigned positive_unsigned(const std::string& opt, const std::string& text, unsigned max) {
  return static_cast<unsigned>(io::parse_count(opt, text, max));
}

std::vector<model::Component> baseline_from(const std::string& spec) {
  using model::Component;
  if (spec == "paper") return {Component::kBias, Component::kArw, Component::kGmAngle};
  std::ifstream f(spec);
  if (!f) throw UsageError("--baseline: cannot open '" + spec + "' (use 'paper' or a JSON model file)");
  nlohmann::json j;
  try {
    f >> j;
  } catch (const std::exception& e) {
    throw UsageError("--baseline " + spec + ": not valid JSON (" + e.what() + ")");
  }
  std::vector<Component> out;
  auto add = [&](const std::string& name) {
    Component c{};
    if (!model::component_from_name(name.c_str(), c))
      throw UsageError("--baseline " + spec + ": unknown component '" + name + "'");
    if (c == Component::kPoly)
      throw UsageError("--baseline " + spec + ": component 'poly' is not supported by explain");
    out.push_back(c);
  };
  const nlohmann::json* comps = j.contains("components") ? &j["components"] : &j;
  if (comps->is_array()) {
    for (const auto& e : *comps) {
      if (e.is_string()) add(e.get<std::string>());
      else if (e.is_object() && e.contains("component")) add(e["component"].get<std::string>());
      else throw UsageError("--baseline " + spec + ": each component must be a name");
    }
  } else if (comps->is_object()) {
    for (auto it = comps->begin(); it != comps->end(); ++it) add(it.key());
  } else {
    throw UsageError("--baseline " + spec + ": expected {\"components\": [...]}");
  }
  if (out.empty()) throw UsageError("--baseline " + spec + ": no components");
  return out;
}

// --kind angle: the first differences of the angle counts are rate counts of the same LSB per tau0, and their
// running sum is the angle again less its first sample, so every increment, and with it D^1..D^3, is
// unchanged. A difference is missing where either of its samples is; the record is one sample shorter.
void angle_to_rate(io::Column& col, double tau0_s) {
  const std::size_t n = col.counts.size();
  if (n < 2U) throw std::runtime_error(col.name + ": an angle record needs at least 2 samples");
  std::size_t missing = 0;
  for (std::size_t k = 0; k + 1U < n; ++k) {
    const bool valid = col.status[k] == sf::SampleStatus::kValid && col.status[k + 1U] == sf::SampleStatus::kValid;
    col.counts[k] = valid ? col.counts[k + 1U] - col.counts[k] : 0;
    col.status[k] = valid ? sf::SampleStatus::kValid : sf::SampleStatus::kMissing;
    missing += valid ? 0U : 1U;
  }
  col.counts.pop_back();
  col.status.pop_back();
  col.missing = missing;
  col.offset = 0.0;
  col.quant.lsb /= tau0_s;                     // angle unit per count -> angle unit per second per count
  col.quant.error_bound *= 2.0 / tau0_s;       // a difference of two samples, each within the bound
}

// The rate unit of the input: for rate samples the unit of --unit or the column name; for angle samples
// (--kind angle, differenced per tau0) the angle unit per second (deg -> deg/s), from the same table.
const io::Unit& input_rate_unit(const io::InputOptions& o, const std::string& column, std::string& from) {
  if (o.rate_kind) return io::resolve_unit(o.unit, column, io::Quantity::kRate, from);
  const io::Unit& angle = io::resolve_unit(o.unit, column, io::Quantity::kAngle, from);
  const io::Unit* rate = io::find_unit(std::string(angle.name) + "/s");
  if (rate == nullptr || rate->quantity != io::Quantity::kRate) throw UsageError(std::string("no rate unit for ") + angle.name + "/s");
  return *rate;
}

int run(int argc, char** argv) {
  std::string baseline = "paper", report;
  bool json = false;
  bool quiet = false;
  bool timing = false;
  explain::ExplainOptions opt;
  std::string cmdline = "driftlab explain";
  for (int i = 1; i < argc; ++i) cmdline += std::string(" ") + argv[i];
  // The input options as for driftlab sf (INPUT, --column, --kind, --rate / --tau0, --unit, --binary / --lsb),
  // but not the estimator's: explain fits D^1..D^3 on its own tau ladder, full overlap, in every band.
  io::InputOptionSet accepted;
  accepted.orders = accepted.taus = accepted.overlap = false;
  accepted.reason = "explain estimates D^1..D^3 at its own taus, with full overlap";
  const std::vector<io::CommandOption> own = {{"--baseline", true}, {"--report", true},   {"--runs", true},
                                              {"--seed", true},     {"--threads", true},  {"--loop-hz", true},
                                              {"--max-causes", true}, {"--json", false},    {"--quiet", false},
                                              {"--band-draws", true}, {"--timing", false}};
  const io::InputOptions in_opts =
      io::parse_input_options(argc, argv, accepted, own, [&](const std::string& a, const std::string& value) {
        if (a == "--json") json = true;
        else if (a == "--quiet") quiet = true;
        else if (a == "--timing") timing = true;
        else if (a == "--band-draws") {
          if (value == "fast") opt.band_draws = sim::DrawMode::kFast;
          else if (value == "reference") opt.band_draws = sim::DrawMode::kReference;
          else throw UsageError("--band-draws: '" + value + "' is neither 'reference' nor 'fast'");
        }
        else if (a == "--baseline") baseline = value;
        else if (a == "--report") report = value;
        else if (a == "--runs") opt.mc_runs = positive_unsigned(a, value, 10000);
        else if (a == "--seed") opt.seed = positive_unsigned(a, value, 1000000000);
        else if (a == "--threads") opt.threads = positive_unsigned(a, value, 64);
        else if (a == "--loop-hz") opt.loop.natural_hz = io::parse_positive(a, value);
        else if (a == "--max-causes") opt.max_causes = positive_unsigned(a, value, 7);
      });
  const std::string& input = in_opts.input;
  const double tau0 = in_opts.tau0_s;
  if (opt.mc_runs < 10U) throw UsageError("--runs must be at least 10 for a band");
  // The unit is never assumed (io/units.hpp): --unit, or the column's name. Checked before the record is
  // read when the options alone decide it.
  std::string unit_from;
  const std::string& cname = in_opts.column;
  if (!in_opts.unit.empty() || (!cname.empty() && cname.find_first_not_of("0123456789") != std::string::npos)) {
    (void)io::resolve_unit(in_opts.unit, cname, in_opts.rate_kind ? io::Quantity::kRate : io::Quantity::kAngle, unit_from);
  }
  opt.baseline = baseline_from(baseline);
  std::vector<model::Component> cands;
  for (model::Component c : opt.candidates) {
    bool in_base = false;
    for (model::Component b : opt.baseline) in_base = in_base || b == c;
    if (!in_base) cands.push_back(c);
  }
  opt.candidates = cands;

  StageTiming stages;
  stages.stage("reading the record");
  io::Recording rec = io::read_input(in_opts, 3);  // D^1..D^3
  io::Column& col = rec.columns.at(0);
  if (!in_opts.rate_kind) angle_to_rate(col, tau0);
  const io::Unit& rate_unit = input_rate_unit(in_opts, col.name, unit_from);
  const std::string unit = rate_unit.name;
  const double to_si = rate_unit.to_si;
  std::fprintf(stderr, "driftlab explain: column '%s' in %s (from the %s)\n", col.name.c_str(), rate_unit.name,
               unit_from.c_str());
  explain::ExplainInput in;
  in.name = input + " column '" + col.name + "'";
  if (col.missing == col.counts.size()) throw std::runtime_error(in.name + ": every sample is missing");
  // The sensor's own LSB: the greatest common divisor of the counts (ADIS16405: 0.05 deg/s on a 0.01 grid).
  const std::int64_t gcd = explain::sensor_lsb_counts(col);
  in.counts.resize(col.counts.size());
  for (std::size_t k = 0; k < col.counts.size(); ++k) in.counts[k] = col.counts[k] / gcd;
  in.status = col.status;
  in.lsb_rad_s = col.quant.lsb * static_cast<double>(gcd) * to_si;
  in.tau0_s = tau0;
  explain::ExplainResult r;
  {
    io::Progress progress("driftlab explain", quiet);
    if (progress.enabled() || timing) {
      const bool show = progress.enabled();
      opt.progress = [&progress, &stages, show, timing](const std::string& stage, double fraction) {
        if (show) progress.update(stage, fraction);
        if (timing) stages.stage(stage);
      };
    }
    r = explain::explain(in, opt);
  }  // the progress line is cleared before anything else is written
  if (timing) stages.print(stderr);
  explain::ReportContext ctx{input, col.name, unit, to_si, cmdline};
  if (!report.empty()) {
    const std::string err = explain::write_report(r, opt, ctx, report);
    if (!err.empty()) throw std::runtime_error(err);
  }
  if (json) {
    std::printf("%s\n", explain::to_json(r, opt, ctx).dump(2).c_str());
  } else {
    std::printf("%s (in %s from the %s)\n", in.name.c_str(), unit.c_str(), unit_from.c_str());
    std::printf("%s: baseline %s chi2/dof %.3g, %zu misfit run(s)\n", in.name.c_str(),
                explain::component_list(r.baseline.fit.components).c_str(), r.baseline.chi2_dof, r.baseline.misfit.size());
    for (const explain::Misfit& m : r.baseline.misfit)
      std::printf("  misfit D^%u tau %.3g-%.3g s %s, factor %.3g\n", m.order, m.tau_lo_s, m.tau_hi_s, m.above ? "above" : "below",
                  m.factor);
    if (r.causes.empty()) std::printf("  causes: none\n");
    for (const explain::Cause& c : r.causes)
      std::printf("  cause %s: %s\n", model::info(c.component).name, c.evidence.c_str());
    for (const explain::GmAngleReview& g : r.gm_angle_review) std::printf("  baseline review: %s\n", g.evidence.c_str());
    std::printf("  extended %s chi2/dof %.3g; hold-out error %.3g -> %.3g; AIC delta %.4g\n",
                explain::component_list(r.extended.fit.components).c_str(), r.extended.chi2_dof, r.gain.holdout_baseline,
                r.gain.holdout_extended, r.gain.aic_delta);
    std::printf("  status %s (extended model: chi2/dof %.3g, misfit above %.3g on its own Monte Carlo band)\n",
                r.extended.status.c_str(), r.extended.chi2_dof, r.extended.chi2_dof_limit);
  }
  io::finish_stdout();
  if (r.extended.verdict == fit::Verdict::kMisfit) {
    std::fprintf(stderr,
                 "driftlab explain: warning: misfit: the extended model's chi2/dof %.3g is above %.3g; %zu misfit run(s) "
                 "remain (a component outside the table, e.g. the sensor's output filter, or more causes: --max-causes)\n",
                 r.extended.chi2_dof, r.extended.chi2_dof_limit, r.extended.misfit.size());
    return exit_code::kWarnings;
  }
  if (r.extended.verdict == fit::Verdict::kNotConverged || r.extended.verdict == fit::Verdict::kNotSeparable) {
    std::fprintf(stderr, "driftlab explain: warning: the extended model's fit is %s\n", r.extended.status.c_str());
    return exit_code::kNotConverged;
  }
  return exit_code::kOk;
}

}  // namespace

DRIFTWATCH_COMMAND(explain, "explain a recording: misfit, cause, extended model, gain", kUsage, run);

}  // namespace driftwatch::host
