// driftlab fit: fits drift-model components (core/model) to the multi-order structure functions of a
// recording (weighted Levenberg-Marquardt, core/fit), and identifies the polynomial order (Eq. 16-17).
// Input reading and SF estimation are io/recording.hpp and io/sf_batch.hpp (the same as `driftlab sf`).
// Output: a model file (common/modelio, SI units) with --json, or a table in IEEE Std 952 units.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.hpp"
#include "driftlab/fit_run.hpp"
#include "driftlab/time_axis_json.hpp"
#include "fit/fit.hpp"
#include "fit/verdict.hpp"
#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/output_file.hpp"
#include "io/recording.hpp"
#include "io/sf_batch.hpp"
#include "io/time_axis.hpp"
#include "io/units.hpp"
#include "model/components.hpp"
#include "model/poly_order.hpp"
#include "modelio/model_file.hpp"

namespace driftwatch::host {
namespace {

const char* const kUsage =
    "usage: driftlab fit INPUT [--column NAME|INDEX] [--kind rate|angle]\n"
    "                   (--rate HZ | --tau0 S | --time-column NAME [--time-unit s|ms|us|ns]) [--unit U]\n"
    "                   [--orders 1,2,3] [--taus octave|decade|all|M1,M2,...] [--overlap full|P]\n"
    "                   [--binary i32le --lsb VALUE] [--model paper|all|sensor|c1,c2,...] [--json]\n"
    "  INPUT          text recording (as for driftlab sf), '-' for standard input, or --binary i32le counts\n"
    "  --unit U       what the input is in: rad/s, mrad/s, deg/s, deg/h (rate), rad, mrad, deg (angle); required\n"
    "                 unless the column name ends in a unit suffix (_rad_s, _dps, _dph, _deg, ...; io/units.hpp)\n"
    "  --model M      paper (bias + arw + gm_angle, Eq. 14, default), all (white_angle, arw, bias_instability,\n"
    "                 rrw, bias, ramp), sensor (filtered_arw, bias_instability, rrw, bias: the white rate through\n"
    "                 the sensor's output filter) or a comma-separated list of components (bias, ramp, poly,\n"
    "                 white_angle, arw, gm_angle, gm_rate, bias_instability, rrw, sinusoid, filtered_arw)\n"
    "  --time-column T  the rate from the timestamps of column T (unit from its name's suffix _s, _ms, _us, _ns\n"
    "                 or --time-unit); gaps become missing samples (counted, never interpolated), jitter reported\n"
    "  --json         print the model file (SI units; valid input for driftsim and driftlab loop)\n"
    "  other options as for driftlab sf (--orders default 1,2,3; octave taus; full overlap)\n"
    "status: ok | misfit | not_converged | not_separable | unresolved:<param>,... (docs/model.md, Verdict)\n"
    "exit status: 0 ok or unresolved (a parameter the data cannot tell from 0, reported as 0); 3 misfit (the\n"
    "             model does not describe the data: results printed with a warning); 4 not_converged or\n"
    "             not_separable; 1 input error; 2 usage\n";

struct Options {
  io::InputOptions in;
  std::string model = "paper";
  bool json = false;
};

Options parse(int argc, char** argv) {
  Options o;
  const std::vector<io::CommandOption> own = {{"--model", true}, {"--json", false}};
  io::InputOptionSet accepted;
  accepted.time = true;
  o.in = io::parse_input_options(argc, argv, accepted, own, [&](const std::string& a, const std::string& v) {
    if (a == "--model") o.model = v;
    if (a == "--json") o.json = true;
  });
  return o;
}

io::Quantity quantity_of(const io::InputOptions& o) { return o.rate_kind ? io::Quantity::kRate : io::Quantity::kAngle; }

// Mean N-th increment per window at one tau, for the polynomial-order test (Eq. 16-17).
void poly_order_json(const io::InputOptions& o, const io::Column& col, double factor, unsigned max_order, nlohmann::ordered_json& out) {
  constexpr std::size_t kWindows = 4;
  const std::size_t n = col.counts.size() / kWindows;
  std::uint32_t m = 1;
  while (static_cast<std::size_t>(m) * 2U * max_order * 8U <= n) m *= 2U;
  if (n < 16U * max_order) {
    out = "record too short for the window test";
    return;
  }
  double values[4 * kWindows] = {};
  double vars[4 * kWindows] = {};
  for (std::size_t w = 0; w < kWindows; ++w) {
    const std::vector<std::int64_t> counts(col.counts.begin() + static_cast<std::ptrdiff_t>(w * n),
                                           col.counts.begin() + static_cast<std::ptrdiff_t>((w + 1) * n));
    const std::vector<sf::SampleStatus> status(col.status.begin() + static_cast<std::ptrdiff_t>(w * n),
                                               col.status.begin() + static_cast<std::ptrdiff_t>((w + 1) * n));
    io::SfRequest req;
    req.kind = o.rate_kind ? sf::InputKind::kRateCounts : sf::InputKind::kAngleCounts;
    req.orders.clear();
    for (unsigned k = 1; k <= max_order; ++k) req.orders.push_back(k);
    req.ladder = io::TauLadder::kList;
    req.m_list = {m};
    req.tau0_s = o.tau0_s;
    req.lsb = col.quant.lsb;
    const io::SfResult r = io::run_sf(counts, status, req);
    for (const io::SfEstimate& e : r.estimates) {
      const sf::Readout& ro = e.readout;
      if (ro.order < 1U || ro.order > max_order) continue;
      const std::size_t idx = (ro.order - 1U) * kWindows + w;
      values[idx] = ro.mean * factor;
      // Variance of a mean of overlapping increments: about var * (N m) / count (one independent term per span).
      vars[idx] = ro.valid && ro.count > 0U
                      ? ro.var * factor * factor * static_cast<double>(ro.order) * m / static_cast<double>(ro.count)
                      : 0.0;
    }
  }
  const model::PolyOrderResult pr = model::identify_poly_order(values, vars, kWindows, max_order);
  if (!pr.valid) {
    out = "not available (a window had no usable estimate)";
    return;
  }
  out["windows"] = kWindows;
  out["tau_s"] = m * o.tau0_s;
  out["lowest_constant_order"] = pr.lowest_constant_order;
  if (pr.lowest_constant_order > 0U) {
    out["max_rate_degree"] = pr.max_rate_degree;
    out["meaning"] = pr.lowest_constant_order == 1U
                         ? std::string("rate polynomial of degree 0: only the bias a1 of Eq. 1 can be non-zero")
                         : "rate polynomial of degree <= " + std::to_string(pr.max_rate_degree) + ": only a1..a" +
                               std::to_string(pr.lowest_constant_order) + " of Eq. 1 can be non-zero";
  } else {
    out["meaning"] = "no order up to " + std::to_string(max_order) + " is time-independent: degree >= " + std::to_string(max_order);
  }
  nlohmann::ordered_json c = nlohmann::ordered_json::array();
  for (unsigned k = 0; k < max_order; ++k) c.push_back(pr.chi2[k]);
  out["chi2"] = c;
  out["chi2_limit"] = pr.chi2_limit;
}

nlohmann::ordered_json json_number(double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); }

int run(int argc, char** argv) {
  Options opts = parse(argc, argv);
  const io::InputOptions& o = opts.in;
  const bool timed = !o.time_column.empty();
  std::string unit_from;
  // A wrong --unit, or a named column without one, is reported before the record is read.
  if (!o.unit.empty() || (!o.column.empty() && o.column.find_first_not_of("0123456789") != std::string::npos)) {
    (void)io::resolve_unit(o.unit, o.column, quantity_of(o), unit_from);
  }
  const fit::ComponentSet set = parse_model(opts.model);
  const unsigned max_order = o.orders.back();
  io::TimeAxis axis;
  const io::Recording rec = io::read_input(o, max_order, &axis);
  if (timed) {
    opts.in.tau0_s = axis.tau0_s;  // o is opts.in
    if (axis.gaps > 0U) std::fprintf(stderr, "driftlab fit: note: %s\n", io::gap_note(axis).c_str());
  }
  const io::Column& col = rec.columns.front();
  if (io::noise_free(col, o.rate_kind)) {
    // Zero-variance increments: any fitted noise amplitude would be made up from the fit's floor.
    throw io::InputError(rec.source + ": no noise: " +
                         (o.rate_kind ? std::string("every sample is the same rate") : std::string("the angle is a straight line")) +
                         " (the increments have zero variance); there is no noise component to fit");
  }
  const io::Unit& unit = io::resolve_unit(o.unit, col.name, quantity_of(o), unit_from);
  const double factor = unit.to_si;  // input unit -> SI
  const io::SfRequest req = io::sf_request(o, col);
  const io::SfResult res = io::run_sf(col.counts, col.status, req);

  std::size_t dropped = 0;
  const std::vector<model::SfPoint> pts = fit_points(res, factor, rec.source, dropped);
  fit::FitResult fr;
  const fit::FitStatus st = fit_or_throw(pts, set, rec.source, fr);

  nlohmann::ordered_json poly;
  poly_order_json(o, col, factor, max_order, poly);
  const FitVerdict verdict = verdict_of(fr);

  modelio::ModelFile mf;
  mf.params = fr.params;
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    for (std::size_t k = 0; k < model::kMaxParams; ++k) {
      mf.has_stderr[i][k] = fr.params.present[i] && k < model::kComponents[i].param_count;
      mf.stderr_si[i][k] = fr.stderr_si[i][k];
      mf.unresolved[i][k] = fr.unresolved[i][k];
    }
  }
  mf.has_chi2_dof = true;
  mf.chi2_dof = fr.chi2_dof;
  nlohmann::ordered_json extra;
  extra["fit"] = {{"status", verdict.text},
                  {"fit_status", fit::to_string(st)},
                  {"chi2_dof_limit", json_number(verdict.limit)},
                  {"chi2_effective_dof", fr.chi2_edof},
                  {"chi2_scale", fr.chi2_scale},
                  {"hint", verdict.hint},
                  {"converged", fr.converged},
                  {"iterations", fr.iterations},
                  {"chi2", fr.chi2},
                  {"dof", fr.dof},
                  {"points_used", fr.points_used},
                  {"points_skipped", fr.points_skipped},
                  {"stderr_method", fr.correlated_covariance ? "sandwich with the estimates' model correlations"
                                                              : "(J^T W J)^-1, estimates taken as independent"},
                  {"bias_from_mean", fr.bias_from_mean},
                  {"poly_from_mean", fr.poly_from_mean},
                  {"note", fr.poly_from_mean
                               ? "the fitted a1..a4 (signed) from the mean increments by generalised least squares "
                                 "(core/fit/poly_means.hpp); the random part from the centred second moments"
                               : (fr.bias_from_mean ? "a1 (signed) from the mean first increments; a2..a4 are magnitudes"
                                                    : "a1..a4 are magnitudes: D^N carries a_N squared")}};
  if (fr.poly_from_mean) {
    extra["fit"]["mean_rows"] = fr.mean_rows;
    extra["fit"]["mean_chi2"] = fr.mean_chi2;
    extra["fit"]["mean_dof"] = fr.mean_dof;
  }
  extra["input"] = {{"source", rec.source}, {"column", col.name}, {"kind", o.rate_kind ? "rate" : "angle"},
                    {"unit", unit.name}, {"unit_from", unit_from}, {"tau0_s", o.tau0_s}, {"samples", rec.rows}};
  if (timed) extra["input"]["time_axis"] = time_axis_json(axis);
  extra["poly_order"] = poly;
  const std::string body = extra.dump();
  mf.extra_json = body.substr(1, body.size() - 2);

  if (opts.json) {
    std::printf("%s\n", modelio::write_model(mf, 1).c_str());
  } else {
    std::printf("driftlab fit %s (column '%s', %zu samples, tau0 %.6g s, input in %s from the %s): status %s\n",
                rec.source.c_str(), col.name.c_str(), rec.rows, o.tau0_s, unit.name, unit_from.c_str(),
                verdict.text.c_str());
    std::printf("  %zu estimates used, %zu skipped (not stationary for the model), chi2/dof %.4g (dof %u; misfit above "
                "%.3g)\n",
                fr.points_used, fr.points_skipped, fr.chi2_dof, fr.dof, verdict.limit);
    if (timed) std::printf("  %s\n", io::time_axis_line(axis).c_str());
    if (!verdict.hint.empty()) std::printf("  %s\n", verdict.hint.c_str());
    std::printf("  %-17s %-6s %14s %12s %-10s %14s %12s %s\n", "component", "param", "value", "stderr", "SI unit",
                "IEEE 952", "stderr", "unit");
    for (std::size_t i = 0; i < model::kComponentCount; ++i) {
      if (!fr.params.present[i]) continue;
      const model::ComponentInfo& ci = model::kComponents[i];
      for (std::size_t k = 0; k < ci.param_count; ++k) {
        const Display d = ieee_unit(ci.id, k);
        const double v = fr.params.value[i][k];
        const double se = fr.stderr_si[i][k];
        std::printf("  %-17s %-6s %14.6g %12.3g %-10s %14.6g %12.3g %s%s\n", ci.name, ci.params[k].name, v, se,
                    ci.params[k].unit, v * d.scale, se * d.scale, d.unit,
                    fr.unresolved[i][k] ? "  (unresolved: indistinguishable from 0)" : "");
      }
    }
    if (poly.is_object()) {
      std::printf("  polynomial order (Eq. 16-17, %zu windows at tau %.6g s): %s\n", static_cast<std::size_t>(4),
                  poly["tau_s"].get<double>(), poly["meaning"].get<std::string>().c_str());
    }
  }
  io::finish_stdout();
  if (verdict.verdict == fit::Verdict::kMisfit) {
    std::fprintf(stderr, "driftlab fit: warning: %s\n", verdict.hint.c_str());
    return exit_code::kWarnings;
  }
  if (verdict.verdict == fit::Verdict::kNotConverged || verdict.verdict == fit::Verdict::kNotSeparable) {
    std::fprintf(stderr, "driftlab fit: warning: %s — the values above are flagged, not a converged fit\n", fit::to_string(st));
    return exit_code::kNotConverged;
  }
  return 0;
}

}  // namespace

DRIFTWATCH_COMMAND(fit, "fit drift-model components to the structure functions of a recording", kUsage, run);

}  // namespace driftwatch::host
