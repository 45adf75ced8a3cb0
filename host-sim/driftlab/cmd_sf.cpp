// driftlab sf: structure functions D^N(tau) of a recording (Eq. 3-5, 10, 16 of Choi 1989), with the mean of
// the increments (the deterministic term of Eq. 8) and the deviations (TIE rms, OADEV, OHDEV, ...).
// Reading and the LSB rule: io/recording.hpp; the driver of the core estimator: io/sf_batch.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.hpp"
#include "driftlab/time_axis_json.hpp"
#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/output_file.hpp"
#include "io/recording.hpp"
#include "io/sf_batch.hpp"
#include "io/sf_stream.hpp"
#include "io/time_axis.hpp"
#include "stats/noise_alpha.hpp"


namespace driftwatch::host {
namespace {

const char* const kUsage =
    "usage: driftlab sf INPUT [--column NAME|INDEX] [--kind rate|angle]\n"
    "                  (--rate HZ | --tau0 S | --time-column NAME [--time-unit s|ms|us|ns]) [--unit U]\n"
    "                  [--orders 1,2,3] [--taus octave|decade|all|M1,M2,...] [--overlap full|P]\n"
    "                  [--format json|csv] [--binary i32le --lsb VALUE]\n"
    "Structure functions D^N(tau) of one column of a recording, tau = m * tau0.\n"
    "  INPUT          text file (comma or whitespace separated, '#' comments, optional header row),\n"
    "                 .gz read directly, '-' for standard input; or raw int32 LE counts with --binary\n"
    "  --column C     column by header name or 0-based index (required when the file has several)\n"
    "  --kind K       rate (default: samples are rates, integrated to angle) or angle (phase/angle samples)\n"
    "  --rate HZ      sample rate; or --tau0 S, the sample period (exactly one of the two)\n"
    "  --time-column T  the rate from the timestamps of column T instead (unit from its name's suffix _s,\n"
    "                 _ms, _us, _ns or --time-unit); gaps become missing samples (counted, never\n"
    "                 interpolated), jitter is reported; the record is held\n"
    "  --unit U       unit of the input values (deg/s, rad/s, deg, rad, s, or any name)\n"
    "  --orders L     structure-function orders N, 1..4 (default 1,2,3)\n"
    "  --taus T       octave (default), decade (1,2,5,10,...), all, or a list of m\n"
    "  --overlap O    full (default: every increment) or P: bounded memory, increments every m/P samples\n"
    "  --format F     json (default) or csv\n"
    "  --binary i32le raw little-endian int32 counts; --lsb VALUE gives the input unit per count\n"
    "  --edf MODEL    point-sampled (default: exact for sampled angle/integrated rate) or stable32\n"
    "                 (GR03 with F = m as Stable32 uses it; for comparisons with Stable32 output)\n"
    "  --timing       print reading and estimator wall times, and whether the record was held, to stderr\n"
    "  --hold         hold the whole record in memory (otherwise a regular file is streamed in two passes:\n"
    "                 only the estimator's state is held, with full overlap its history; same output)\n"
    "Output: sf = D^N in angle_unit^2, mean = E[d^N] in angle_unit, dev = sqrt(D^1) (N = 1, angle_unit) or\n"
    "sqrt(D^N / (C(2N-2,N-1) tau^2)) (N >= 2, angle_unit/s: N = 2 overlapping Allan, N = 3 overlapping\n"
    "Hadamard deviation); count = increments used.\n";

using io::UsageError;

// Units: the angle unit the estimator integrates to, and the unit of dev for N >= 2 (angle unit per s).
struct Units {
  std::string input;
  std::string angle;
  std::string dev_rate;
};

Units units_for(const std::string& unit, bool rate) {
  Units u;
  u.input = unit;
  const auto strip_per_s = [](const std::string& s, std::string& out) {
    if (s.size() > 2U && s.compare(s.size() - 2U, 2U, "/s") == 0) {
      out = s.substr(0, s.size() - 2U);
      return true;
    }
    return false;
  };
  if (rate) {
    if (!strip_per_s(unit, u.angle)) u.angle = (unit == "1") ? "s" : unit + "*s";
    u.dev_rate = unit;
  } else {
    u.angle = unit;
    if (unit == "s") {
      u.dev_rate = "1";  // phase in seconds -> fractional frequency
    } else if (unit.size() > 2U && unit.compare(unit.size() - 2U, 2U, "*s") == 0) {
      u.dev_rate = unit.substr(0, unit.size() - 2U);
    } else {
      u.dev_rate = unit + "/s";
    }
  }
  return u;
}

struct Options {
  io::InputOptions in;
  std::string unit = "unspecified";
  bool csv = false;
  bool timing = false;
  bool stable32_edf = false;
  bool hold = false;
};

Options parse(int argc, char** argv) {
  Options o;
  const std::vector<io::CommandOption> own = {{"--format", true}, {"--edf", true}, {"--timing", false}, {"--hold", false}};
  io::InputOptionSet accepted;
  accepted.time = true;
  o.in = io::parse_input_options(argc, argv, accepted, own, [&](const std::string& a, const std::string& v) {
    if (a == "--timing") {
      o.timing = true;
    } else if (a == "--hold") {
      o.hold = true;
    } else if (a == "--format") {
      if (v != "json" && v != "csv") throw UsageError("--format expects json or csv, got '" + io::printable(v) + "'");
      o.csv = v == "csv";
    } else if (a == "--edf") {
      if (v != "point-sampled" && v != "stable32") throw UsageError("--edf expects point-sampled or stable32, got '" + io::printable(v) + "'");
      o.stable32_edf = v == "stable32";
    }
  });
  if (!o.in.unit.empty()) o.unit = o.in.unit;
  return o;
}

// An estimate whose value does not fit double precision, though its integer sums are exact: a cell of
// 1e300, --lsb 1e300 or --rate 1e-300 make lsb^2 * sumsq or tau^2 overflow (inf, NaN) or underflow (dev 0
// for sf > 0). Printed as null, flagged `beyond_double`, exit 3 like an integer overflow.
bool beyond_double(const sf::Readout& r) {
  if (!r.valid) return false;
  const bool finite = std::isfinite(r.sf) && std::isfinite(r.mean) && std::isfinite(r.var) && std::isfinite(r.dev);
  return !finite || (r.sf > 0.0 && !(r.dev > 0.0)) || !(r.sf >= 0.0);
}

nlohmann::ordered_json number_or_null(double v, bool ok) {
  if (!ok || !std::isfinite(v)) return nullptr;
  return v;
}

int run(int argc, char** argv) {
  Options opts = parse(argc, argv);
  const io::InputOptions& o = opts.in;
  const unsigned max_order = o.orders.back();
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t_start = Clock::now();
  // The record is streamed (io/sf_stream.hpp) where it can be read twice: the estimator then holds only its
  // state (with full overlap, its angle history). Held: standard input, a time column, and full overlap over
  // more taus than one estimator instance keeps (each instance would read the file again; octave and decade
  // ladders are one instance). Both give the same output byte for byte.
  const bool timed = !o.time_column.empty();
  const bool one_instance = o.ladder == io::TauLadder::kOctave || o.ladder == io::TauLadder::kDecade ||
                            (o.ladder == io::TauLadder::kList && o.m_list.size() <= sf::Estimator::kMaxLevels);
  const bool stream = !opts.hold && !timed && (o.overlap_p != 0U || one_instance) && io::rereadable_file(o.input);
  const io::TextOptions text = io::text_options(o, max_order);
  std::int64_t bias = 0;
  io::TextScan scan;
  io::TimeAxis axis;
  const io::Recording rec = !stream  ? io::read_input(o, max_order, &axis)
                            : o.binary ? io::scan_binary_i32le(o.input, o.lsb, o.rate_kind, bias)
                                       : (scan = io::scan_text(o.input, text)).rec;
  const io::Column& col = rec.columns.front();
  if (timed) {
    opts.in.tau0_s = axis.tau0_s;  // o is opts.in
    if (axis.gaps > 0U) std::fprintf(stderr, "driftlab sf: note: %s\n", io::gap_note(axis).c_str());
  }
  for (const std::string& w : rec.warnings) std::fprintf(stderr, "driftlab sf: warning: %s\n", w.c_str());

  io::SfRequest req = io::sf_request(o, col);
  req.stable32_edf = opts.stable32_edf;
  const io::SfPlan plan = io::plan_sf(rec.rows, req);
  if (plan.state_bytes > (std::size_t{1} << 30U)) {
    std::fprintf(stderr, "driftlab sf: note: estimator state %.2f GiB (full overlap to m = %u)\n",
                 static_cast<double>(plan.state_bytes) / 1073741824.0, plan.m_values.back());
  }
  const Clock::time_point t_read = Clock::now();
  const io::SfResult res =
      !stream  ? io::run_sf(col.counts, col.status, req, plan)
      : o.binary ? io::stream_sf_i32le(o.input, bias, req, plan)
                 : io::stream_sf_text(o.input, text, scan, req, plan);
  const Clock::time_point t_done = Clock::now();
  if (opts.timing) {
    const std::string path_taken =
        !stream ? "held" : "streamed in " + std::to_string(o.binary ? 2U : scan.passes + 1U) + " passes";
    const double read_s = std::chrono::duration<double>(t_read - t_start).count();
    const double core_s = std::chrono::duration<double>(t_done - t_read).count();
    // Streamed: "reading" is the first pass, "estimator" the second (reading and estimating interleaved).
    std::fprintf(stderr,
                 "driftlab sf: timing: reading %.3f s, estimator %.3f s (%.1f ns/sample, %zu taus, %zu instance%s, "
                 "state %zu bytes, record %s)\n",
                 read_s, core_s, core_s * 1e9 / static_cast<double>(std::max<std::size_t>(rec.rows, 1U)),
                 plan.m_values.size(), plan.groups.size(), plan.groups.size() == 1U ? "" : "s", plan.state_bytes,
                 path_taken.c_str());
  }
  const Units u = units_for(opts.unit, o.rate_kind);
  const std::string dev1_unit = u.angle;
  auto dev_unit = [&](unsigned n) { return n == 1U ? dev1_unit : u.dev_rate; };

  std::size_t overflows = 0;
  std::size_t beyond_count = 0;
  for (const io::SfEstimate& e : res.estimates) {
    if (e.readout.overflowed) ++overflows;
    if (beyond_double(e.readout)) ++beyond_count;
  }

  if (opts.csv) {
    std::printf("# driftlab sf %s column '%s': kind %s, tau0_s %.17g, samples %zu, unit %s, lsb %.15g %s\n",
                rec.source.c_str(), col.name.c_str(), o.rate_kind ? "rate" : "angle", o.tau0_s, rec.rows,
                u.input.c_str(), col.quant.lsb, u.input.c_str());
    if (timed) {
      std::printf("# time column '%s' (%s, from the %s): rate_hz %.17g, nominal_interval_s %.17g, gaps %llu, "
                  "missing_inserted %llu, longest_gap_s %.17g, jitter_rms_s %.6g, jitter_max_s %.6g\n",
                  axis.column.c_str(), axis.unit.c_str(), axis.unit_from.c_str(), axis.rate_hz, axis.nominal_s,
                  static_cast<unsigned long long>(axis.gaps), static_cast<unsigned long long>(axis.missing_inserted),
                  axis.longest_gap_s, axis.jitter_rms_s, axis.jitter_max_s);
    }
    std::printf("# sf in %s^2, mean in %s, dev in %s (N=1) or %s (N>=2); ci_low/ci_high of sf at confidence %.4f\n",
                u.angle.c_str(), u.angle.c_str(), u.angle.c_str(), u.dev_rate.c_str(), io::sf_confidence());
    std::printf("order,m,tau_s,count,skipped,sf,mean,dev,edf,ci_low,ci_high,alpha,quant_rel_bound,overflowed\n");
    auto opt = [](bool ok, double v) {
      char b[40] = "";
      if (ok && std::isfinite(v)) std::snprintf(b, sizeof b, "%.10g", v);
      return std::string(b);
    };
    for (const io::SfEstimate& e : res.estimates) {
      const sf::Readout& r = e.readout;
      if (r.valid && !beyond_double(r)) {
        std::printf("%u,%u,%.17g,%llu,%llu,%.17g,%.17g,%.17g,%s,%s,%s,%s,%.3g,0\n", r.order, r.m, r.tau_s,
                    static_cast<unsigned long long>(r.count), static_cast<unsigned long long>(r.skipped), r.sf, r.mean,
                    r.dev, opt(e.have_stats, e.edf).c_str(), opt(e.have_stats, e.ci_low).c_str(),
                    opt(e.have_stats, e.ci_high).c_str(),
                    e.have_stats && e.alpha_known ? std::to_string(e.alpha).c_str() : "", e.quant_rel_bound);
      } else {
        std::printf("%u,%u,%.17g,%llu,%llu,,,,,,,,,%d\n", r.order, r.m, r.tau_s, static_cast<unsigned long long>(r.count),
                    static_cast<unsigned long long>(r.skipped), r.overflowed || beyond_double(r) ? 1 : 0);
      }
    }
  } else {
    nlohmann::ordered_json j;
    j["tau0_s"] = o.tau0_s;
    j["samples"] = rec.rows;
    j["kind"] = o.rate_kind ? "rate" : "angle";
    j["unit"] = u.input;
    j["input"] = rec.source;
    j["column"] = col.name;
    j["points"] = plan.points;
    j["missing"] = col.missing;
    if (timed) {
      j["time_axis"] = time_axis_json(axis);
    }
    j["lsb"] = col.quant.lsb;
    j["lsb_unit"] = u.input;
    nlohmann::ordered_json q;
    q["exact"] = col.quant.exact;
    if (!o.binary) {
      q["lsb_exp10"] = col.quant.lsb_exp10;
      q["finest_digit_exp10"] = col.quant.finest_exp10;
    }
    q["coarsened"] = col.quant.coarsened;
    q["error_bound"] = col.quant.error_bound;
    q["rel_error_to_rms"] = col.quant.rel_error_to_rms;
    if (col.quant.long_values > 0U) q["values_over_18_digits"] = col.quant.long_values;
    j["quantisation"] = q;
    j["angle_unit"] = u.angle;
    j["units"] = {{"sf", u.angle + "^2"}, {"mean", u.angle}, {"var", u.angle + "^2"},
                  {"dev_order1", u.angle}, {"dev_order2plus", u.dev_rate}, {"tau_s", "s"}};
    j["overlap"] = o.overlap_p == 0U ? nlohmann::ordered_json("full") : nlohmann::ordered_json(o.overlap_p);
    j["confidence"] = io::sf_confidence();
    j["edf_method"] = "Greenhall & Riley 2003 EDF for the noise alpha identified from the slope of D^N between "
                      "neighbouring taus (core/stats); ci_low/ci_high bound sf, dev_low/dev_high bound dev "
                      "(chi-square, NIST SP 1065 Eq. 45)";
    j["edf_model"] = opts.stable32_edf ? "stable32" : "point-sampled";
    if (o.rate_kind) j["rate_bias_counts"] = res.rate_bias_counts;  // removed before the core, restored in D^1
    j["state_bytes"] = plan.state_bytes;
    j["counters"] = {{"samples", res.counters.samples}, {"points", res.counters.points},
                     {"missing", res.counters.missing}, {"saturated", res.counters.saturated},
                     {"input_overflows", res.counters.input_overflows}};
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const io::SfEstimate& e : res.estimates) {
      sf::Readout r = e.readout;
      const bool beyond = beyond_double(r);
      if (beyond) r.valid = false;  // every value null
      nlohmann::ordered_json x;
      x["order"] = r.order;
      x["m"] = r.m;
      x["tau_s"] = r.tau_s;
      x["count"] = r.count;
      x["sf"] = number_or_null(r.sf, r.valid);
      x["mean"] = number_or_null(r.mean, r.valid);
      x["dev"] = number_or_null(r.dev, r.valid);
      const bool st = r.valid && e.have_stats;
      x["edf"] = number_or_null(e.edf, st);
      x["ci_low"] = number_or_null(e.ci_low, st);
      x["ci_high"] = number_or_null(e.ci_high, st);
      x["var"] = number_or_null(r.var, r.valid);
      x["dev_unit"] = dev_unit(r.order);
      x["dev_low"] = number_or_null(e.dev_low, st);
      x["dev_high"] = number_or_null(e.dev_high, st);
      if (st) {
        x["alpha"] = e.alpha_known ? nlohmann::ordered_json(e.alpha) : nlohmann::ordered_json(nullptr);
        x["noise"] = e.alpha_known ? stats::noise_name(e.alpha) : "unknown";
        if (e.edf_fallback) x["edf_fallback"] = true;
      }
      x["skipped"] = r.skipped;
      if (e.decimation != 1U) x["decimation"] = e.decimation;
      x["overflowed"] = r.overflowed || beyond;
      if (beyond) x["beyond_double"] = true;
      x["quant_rel_bound"] = number_or_null(e.quant_rel_bound, r.valid);
      list.push_back(std::move(x));
    }
    j["estimates"] = std::move(list);
    std::printf("%s\n", j.dump(1).c_str());
  }
  io::finish_stdout();
  if (overflows > 0U) {
    std::fprintf(stderr, "driftlab sf: warning: %zu estimate%s overflowed the integer accumulators; they are null\n",
                 overflows, overflows == 1U ? "" : "s");
  }
  if (beyond_count > 0U) {
    std::fprintf(stderr,
                 "driftlab sf: warning: %zu estimate%s beyond double precision (lsb %.3g, tau0 %.3g s: the values, "
                 "--lsb or the sample period are out of range); they are null\n",
                 beyond_count, beyond_count == 1U ? " is" : "s are", col.quant.lsb, o.tau0_s);
  }
  if (overflows > 0U || beyond_count > 0U) return exit_code::kWarnings;
  return exit_code::kOk;
}

}  // namespace

DRIFTWATCH_COMMAND(sf, "structure functions D^N(tau), TIE rms, Allan/Hadamard deviations of a recording", kUsage,
                   run);

}  // namespace driftwatch::host
