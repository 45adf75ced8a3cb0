// driftlab characterise: a gyro's (and accelerometer's) noise budget in one command: per axis the Allan
// deviation with Greenhall-Riley intervals, the IEEE Std 952 parameters with standard errors and the tau range
// each rests on, the classic slope read-offs beside them, the output filter found and the verdict
// (driftlab/characterise.hpp); as a table, JSON, CSV, a report directory of gnuplot PNGs and Kalibr's
// imu.yaml (docs/characterise.md). Several INPUTs give one table; axes run on --threads threads.
// Every output is computed before the first is written, and each file appears complete or not at all.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "driftlab/characterise.hpp"
#include "driftlab/characterise_output.hpp"
#include "io/byte_source.hpp"
#include "io/gnuplot.hpp"
#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/output_file.hpp"
#include "io/progress.hpp"
#include "io/time_axis.hpp"
#include "io/units.hpp"

namespace driftwatch::host {
namespace {

const char* const kUsage =
    "usage: driftlab characterise INPUT... (--rate HZ | --tau0 S | --time-column T [--time-unit s|ms|us|ns])\n"
    "                   [--columns A,B,C | --all-gyro] [--unit U]\n"
    "                   [--accel-columns A,B,C] [--accel-unit U] [--model sensor|M] [--tone auto|always|off]\n"
    "                   [--json F] [--csv F]\n"
    "                   [--report DIR] [--imu-yaml F] [--threads N] [--quiet] [--orders 1,2,3] [--taus ...] [--overlap ...]\n"
    "  INPUT...        text recordings (as for driftlab sf; '-' for standard input), one table for all of them\n"
    "  --time-column T the rate of each INPUT from its timestamps in column T (unit from the name's suffix _s,\n"
    "                  _ms, _us, _ns or --time-unit); gaps become missing samples (counted, never\n"
    "                  interpolated), the rate, gaps and jitter are reported per axis\n"
    "  --columns L     gyro columns (names or 0-based indices); --all-gyro (the default): every column whose\n"
    "                  name carries a rate unit (_dps, _rad_s, _dph, ...) or starts with 'gyro'\n"
    "  --unit U        gyro unit (rad/s, mrad/s, deg/s, deg/h); required unless the column names carry it\n"
    "  --accel-columns L, --accel-unit U   accelerometer columns and unit (m/s^2, g, mg)\n"
    "  --model M       the fitted set (default sensor: filtered_arw, bias_instability, rrw, bias; add ramp or\n"
    "                  white_angle by listing components as for driftlab fit)\n"
    "  --tone T        auto (default): on an axis whose fit is a misfit, a spectral line of the rate (periodogram\n"
    "                  peak >= 30x its background) joins the fit as a sinusoid at the peak's f when it lowers\n"
    "                  chi2, and a band of its Welch PSD (>= 3x its baseline, wider than a line) as a resonance;\n"
    "                  always: the search on every axis; off: no search\n"
    "  --json F        one object per axis (SI values and display units; '-' for standard output)\n"
    "  --csv F         one row per axis\n"
    "  --report DIR    allan_<k>.png per axis and allan_all.png (sigma(tau), 68 % intervals, the fitted model,\n"
    "                  the -1/2, 0, +1/2 lines and the read-off points), their data and plot.gp (needs gnuplot)\n"
    "  --imu-yaml F    Kalibr's imu.yaml (SI; the largest value over the axes; one INPUT with gyro and\n"
    "                  accelerometer columns)\n"
    "  --threads N     axes analysed at once (default: the hardware's threads)\n"
    "  --quiet         no progress on stderr (shown only when stderr is a terminal; DRIFTWATCH_PROGRESS=always|never\n"
    "                  overrides that test)\n"
    "status per axis: ok | misfit | not_converged | not_separable | unresolved:<param>,... (docs/model.md)\n"
    "exit status: 0 every axis ok or unresolved; 3 an axis is a misfit (results printed, warning on stderr);\n"
    "             4 an axis did not converge; 1 input error (nothing written); 2 usage\n";

struct Options {
  io::InputOptions in;
  std::vector<std::string> columns;
  bool all_gyro = false;
  std::vector<std::string> accel_columns;
  std::string accel_unit;
  std::string model = "sensor";
  ToneSearch tone = ToneSearch::kAuto;
  std::string json, csv, report, imu_yaml;
  unsigned threads = 0;
  bool quiet = false;
};

std::vector<std::string> column_list(const std::string& opt, const std::string& v) {
  std::vector<std::string> out = io::split_list(v);
  for (const std::string& c : out) {
    if (c.empty()) throw io::UsageError(opt + " expects a comma-separated list of column names or indices, got '" + io::printable(v) + "'");
  }
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  const std::vector<io::CommandOption> own = {{"--columns", true},    {"--all-gyro", false}, {"--accel-columns", true},
                                              {"--accel-unit", true}, {"--model", true},     {"--json", true},
                                              {"--tone", true},
                                              {"--csv", true},        {"--report", true},    {"--imu-yaml", true},
                                              {"--threads", true},    {"--quiet", false}};
  io::InputOptionSet set;
  set.kind = false;
  set.binary = false;
  set.many_inputs = true;
  set.time = true;
  set.own_columns = true;
  o.in = io::parse_input_options(argc, argv, set, own, [&](const std::string& a, const std::string& v) {
    if (a == "--columns") o.columns = column_list(a, v);
    if (a == "--all-gyro") o.all_gyro = true;
    if (a == "--accel-columns") o.accel_columns = column_list(a, v);
    if (a == "--accel-unit") o.accel_unit = v;
    if (a == "--model") o.model = v;
    if (a == "--tone") {
      if (v != "auto" && v != "always" && v != "off") {
        throw io::UsageError("--tone expects auto, always or off, got '" + io::printable(v) + "'");
      }
      o.tone = v == "auto" ? ToneSearch::kAuto : (v == "always" ? ToneSearch::kAlways : ToneSearch::kOff);
    }
    if (a == "--json") o.json = v;
    if (a == "--csv") o.csv = v;
    if (a == "--report") o.report = v;
    if (a == "--imu-yaml") o.imu_yaml = v;
    if (a == "--threads") o.threads = static_cast<unsigned>(io::parse_count(a, v, 256));
    if (a == "--quiet") o.quiet = true;
  });
  if (o.all_gyro && !o.columns.empty()) throw io::UsageError("give either --columns or --all-gyro, not both");
  if (o.columns.empty()) o.all_gyro = true;
  if (!o.imu_yaml.empty() && o.in.inputs.size() != 1U) {
    throw io::UsageError("--imu-yaml describes one IMU: give one INPUT (got " + std::to_string(o.in.inputs.size()) + ")");
  }
  if (!o.imu_yaml.empty() && o.accel_columns.empty()) {
    throw io::UsageError("--imu-yaml needs the accelerometer too (--accel-columns): Kalibr's imu.yaml holds both");
  }
  const std::vector<std::string> outs = {o.json, o.csv, o.imu_yaml};
  if (std::count(outs.begin(), outs.end(), std::string("-")) > 1) throw io::UsageError("only one output can be '-' (standard output)");
  if (std::count(o.in.inputs.begin(), o.in.inputs.end(), std::string("-")) > 1) throw io::UsageError("standard input ('-') can be read once");
  if (o.in.orders.size() < 2U || o.in.orders.back() < 2U) {
    throw io::UsageError("--orders must include 2 (the Allan deviation and the flicker and random-walk terms)");
  }
  return o;
}

// The column names of a text recording's header row (its first line that is not a comment or blank), or
// none when that line is all numbers: only to choose --all-gyro columns; the reader checks them again.
std::vector<std::string> header_names(const std::string& path) {
  io::ByteSource src(path);
  std::string line;
  while (src.next_line(line)) {
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const bool comma = line.find(',') != std::string::npos;
    std::vector<std::string> names;
    std::string cell;
    std::stringstream ss(line);
    while (comma ? static_cast<bool>(std::getline(ss, cell, ',')) : static_cast<bool>(ss >> cell)) {
      const std::size_t a = cell.find_first_not_of(" \t\"");
      const std::size_t b = cell.find_last_not_of(" \t\"");
      names.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1U));
    }
    for (const std::string& n : names) {
      char* end = nullptr;
      if (!n.empty() && (std::strtod(n.c_str(), &end), end != nullptr && *end == '\0')) return {};
    }
    return names;
  }
  return {};
}

bool is_gyro_name(const std::string& n) {
  const io::Unit* u = io::unit_from_column(n);
  if (u != nullptr) return u->quantity == io::Quantity::kRate;
  std::string l;
  for (const char c : n) l += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return l.rfind("gyro", 0) == 0;
}

std::vector<std::string> gyro_columns(const std::string& path) {
  if (path == "-") throw io::UsageError("--all-gyro cannot look ahead in standard input: give --columns");
  const std::vector<std::string> names = header_names(path);
  std::vector<std::string> out;
  for (const std::string& n : names) {
    if (is_gyro_name(n)) out.push_back(n);
  }
  if (out.empty()) {
    std::string all;
    for (const std::string& n : names) all += (all.empty() ? "" : ", ") + n;
    throw io::InputError(path + ": no gyro columns (none carries a rate unit or starts with 'gyro'" +
                         (names.empty() ? std::string("; the file has no header row") : "; the header names " + all) +
                         "): give --columns");
  }
  return out;
}

// Runs fn(i) for i in [0, n) on up to `threads` threads; the first exception (by index) is rethrown.
template <typename Fn>
void parallel_for(std::size_t n, unsigned threads, Fn fn) {
  std::vector<std::exception_ptr> errors(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const unsigned t = static_cast<unsigned>(std::min<std::size_t>(n, std::max(1U, threads)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

int run(int argc, char** argv) {
  const Options o = parse(argc, argv);
  const fit::ComponentSet set = parse_model(o.model);
  // A unit that is not a unit, or of the wrong quantity, stops before any record is read.
  std::string from;
  if (!o.in.unit.empty()) (void)io::resolve_unit(o.in.unit, "", io::Quantity::kRate, from);
  if (!o.accel_unit.empty()) {
    try {
      (void)io::resolve_unit(o.accel_unit, "", io::Quantity::kAcceleration, from);
    } catch (const io::UsageError& e) {
      std::string m = e.what();  // the unit table names the option --unit
      if (m.compare(0, 6, "--unit") == 0) m = "--accel-unit" + m.substr(6);
      throw io::UsageError(m);
    }
  }
  if (!o.report.empty()) {
    if (!io::have_gnuplot()) throw io::InputError("--report needs gnuplot on PATH (Debian: gnuplot-nox); nothing was written");
  }
  const unsigned threads = o.threads > 0U ? o.threads : std::max(1U, std::thread::hardware_concurrency());

  // Progress on stderr (io/progress.hpp): the inputs read, then the axes done.
  io::Progress progress("driftlab characterise", o.quiet);
  std::atomic<std::size_t> done{0};

  // Read every INPUT (in parallel), each with its gyro and accelerometer columns.
  const std::size_t n_in = o.in.inputs.size();
  progress.update("reading inputs", 0.0);
  std::vector<io::Recording> recs(n_in);
  std::vector<io::TimeAxis> time_axes(n_in);
  std::vector<io::InputOptions> in_opts(n_in, o.in);  // each INPUT's tau0 (its own with --time-column)
  const bool timed = !o.in.time_column.empty();
  std::vector<std::size_t> n_gyro(n_in);
  parallel_for(n_in, threads, [&](std::size_t i) {
    const std::string& path = o.in.inputs[i];
    io::TextOptions t;
    t.columns = o.all_gyro ? gyro_columns(path) : o.columns;
    if (o.all_gyro) {
      t.columns.erase(std::remove(t.columns.begin(), t.columns.end(), o.in.time_column), t.columns.end());
      if (t.columns.empty()) throw io::InputError(path + ": no gyro columns besides the time column '" + o.in.time_column + "': give --columns");
    }
    n_gyro[i] = t.columns.size();
    for (const std::string& a : o.accel_columns) {
      if (std::find(t.columns.begin(), t.columns.end(), a) != t.columns.end()) {
        throw io::UsageError("column '" + io::printable(a) + "' is given as both a gyro and an accelerometer column");
      }
      t.columns.push_back(a);
    }
    if (timed && std::find(t.columns.begin(), t.columns.end(), o.in.time_column) != t.columns.end()) {
      throw io::UsageError("column '" + io::printable(o.in.time_column) +
                           "' is the time column (--time-column): it cannot be a gyro or accelerometer column too");
    }
    t.integrate = true;
    t.max_order = o.in.orders.back();
    t.time_column = o.in.time_column;
    recs[i] = io::read_text(path, t);
    if (timed) {
      time_axes[i] = io::apply_time_axis(recs[i], o.in.time_unit, o.in.time_unit_from);
      in_opts[i].tau0_s = time_axes[i].tau0_s;
    }
    progress.update("reading inputs", static_cast<double>(++done) / static_cast<double>(n_in));
  });
  progress.finish();  // the line is cleared before any warning is printed
  std::vector<AxisJob> jobs;
  for (std::size_t i = 0; i < n_in; ++i) {
    for (const std::string& w : recs[i].warnings) std::fprintf(stderr, "driftlab characterise: %s: %s\n", recs[i].source.c_str(), w.c_str());
    if (timed && time_axes[i].gaps > 0U) {
      std::fprintf(stderr, "driftlab characterise: note: %s: %s\n", recs[i].source.c_str(), io::gap_note(time_axes[i]).c_str());
    }
    for (std::size_t c = 0; c < recs[i].columns.size(); ++c) {
      AxisJob j;
      j.recording = &recs[i];
      j.column = c;
      j.kind = c < n_gyro[i] ? SensorKind::kGyro : SensorKind::kAccelerometer;
      j.unit_option = j.kind == SensorKind::kGyro ? o.in.unit : o.accel_unit;
      j.input = i;
      if (timed) j.time_axis = &time_axes[i];
      jobs.push_back(j);
    }
  }
  // Units are resolved for every axis before the slow fits start.
  for (const AxisJob& j : jobs) {
    const io::Quantity q = j.kind == SensorKind::kGyro ? io::Quantity::kRate : io::Quantity::kAcceleration;
    (void)io::resolve_unit(j.unit_option, j.recording->columns[j.column].name, q, from);
  }
  std::vector<AxisResult> axes(jobs.size());
  done = 0;
  progress.update("fitting axes", 0.0);
  parallel_for(jobs.size(), threads, [&](std::size_t i) {
    axes[i] = characterise_axis(jobs[i], in_opts[jobs[i].input], set, o.tone);
    progress.update("fitting axes", static_cast<double>(++done) / static_cast<double>(jobs.size()));
  });
  progress.finish();

  // Every output is made in memory first: a failure here leaves no file behind.
  OutputContext ctx;
  ctx.rate_hz = 1.0 / in_opts.front().tau0_s;  // imu.yaml: one INPUT
  const std::string table = text_table(axes);
  const std::string json = o.json.empty() ? std::string() : json_text(axes);
  const std::string csv = o.csv.empty() ? std::string() : csv_text(axes);
  const std::string yaml = o.imu_yaml.empty() ? std::string() : imu_yaml_text(axes, ctx);
  if (!o.report.empty()) {
    progress.update("plotting", 0.0);  // gnuplot, one PNG per axis and the all-axes figure
    write_report(axes, o.report);
    progress.finish();
  }
  if (!o.json.empty()) io::write_file(o.json, json);
  if (!o.csv.empty()) io::write_file(o.csv, csv);
  if (!o.imu_yaml.empty()) io::write_file(o.imu_yaml, yaml);
  const bool stdout_taken = o.json == "-" || o.csv == "-" || o.imu_yaml == "-";
  if (!stdout_taken) std::fputs(table.c_str(), stdout);
  io::finish_stdout();

  int code = exit_code::kOk;
  for (const AxisResult& a : axes) {
    if (a.verdict.verdict == fit::Verdict::kMisfit) {
      std::fprintf(stderr, "driftlab characterise: warning: %s %s: %s\n", a.source.c_str(), a.column.c_str(), a.verdict.hint.c_str());
      code = std::max(code, exit_code::kWarnings);
    } else if (a.verdict.verdict == fit::Verdict::kNotConverged || a.verdict.verdict == fit::Verdict::kNotSeparable) {
      std::fprintf(stderr, "driftlab characterise: warning: %s %s: %s, its values are flagged\n", a.source.c_str(),
                   a.column.c_str(), a.verdict.text.c_str());
      code = exit_code::kNotConverged;
    }
  }
  return code;
}

}  // namespace

DRIFTWATCH_COMMAND(characterise, "noise budget per axis: Allan deviation, IEEE 952 parameters, plots, imu.yaml",
                   kUsage, run);

}  // namespace driftwatch::host
