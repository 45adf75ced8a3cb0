// Output of explain: the JSON (docs/explain.md, "Output") and a Markdown report with gnuplot PNG plots.
//
// JSON (top-level keys exactly these five; parameters SI, named as in model/components.hpp, units listed):
//   {"baseline":{"components":[..],"params":{comp:{param:value}},"stderr":{..},"units":{..},"chi2_dof":x,
//                "record":{..}},
//    "misfit":[{"order":N,"tau_s":[lo,hi],"direction":"above|below","factor":f,"points":k,"max_abs_z":z}],
//    "causes":[{"component":NAME,"params":{..},"stderr":{..},"evidence":"..","delta_bic":x}],
//    "extended":{"components":..,"params":..,"stderr":..,"units":..,"chi2_dof":x,"misfit":[..]},
//    "gain":{"holdout_error_baseline":x,"holdout_error_extended":x,"aic_delta":x,"bic_delta":x,
//            "holdout_first_to_second":{"baseline":x,"extended":x},"candidates":[..],
//            "loop":{"h":"..","natural_hz":f,"zeta":z,"measured_rms_rad":..,"baseline_rms_rad":..,
//                    "extended_rms_rad":..,...}}}
//   factor = D_measured / D_band_center at the most extreme point of the run (> 1 above, < 1 below).
// Report: DIR/README.md, DIR/sf_order{1,2,3}.png (log-log D^N with the measurement and its 68 % interval,
// the baseline band center +- z sd, the extended model; lower panel: ratio to the baseline center),
// DIR/loop.png, and the data files and gnuplot script that made them (DIR/plot.gp). gnuplot must be on PATH
// (Debian gnuplot-nox); without it the Markdown is written and says the plots are missing.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "explain/explain.hpp"

namespace driftwatch::explain {

struct ReportContext {
  std::string input;        // path
  std::string column;       // column name
  std::string input_unit;   // e.g. deg/s
  double unit_to_si = 1.0;  // rad/s per input unit
  std::string command;      // the command line that produced it
};

nlohmann::json to_json(const ExplainResult& r, const ExplainOptions& o, const ReportContext& ctx);

// Writes the report into `dir` (created if needed), each file complete or not at all (io/output_file.hpp).
// Returns "" or an error message; a failed write throws io::OutputError naming the file.
std::string write_report(const ExplainResult& r, const ExplainOptions& o, const ReportContext& ctx,
                         const std::string& dir);

}  // namespace driftwatch::explain
