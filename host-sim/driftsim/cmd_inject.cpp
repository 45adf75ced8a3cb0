// driftsim inject: a measured record's rate column with one model component added, made by the generators
// of host-sim/sim (the same exact, seeded Synth as `driftsim generate`), sized by the parameters given or by
// an effect size z over the record's own structure functions (explain/effect_size.hpp). The hidden-effect
// suite on measured data (docs/validation-measured.md) hides its effects with it.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "explain/effect_size.hpp"
#include "explain/record_sf.hpp"
#include "explain/sensor_grid.hpp"
#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/output_file.hpp"
#include "io/recording.hpp"
#include "io/units.hpp"
#include "io/usage_error.hpp"
#include "model/components.hpp"
#include "sim/synth.hpp"

namespace driftwatch::host {
namespace {

using io::InputError;
using io::UsageError;
using model::Component;

const char kUsage[] =
    "usage: driftsim inject INPUT [--column NAME|INDEX] (--rate HZ | --tau0 S) [--unit U]\n"
    "                       --add KIND[:P=V,...] [--z Z] [--negative] [--seed K] [--grid sensor|none]\n"
    "                       [--flicker-low HZ] --out FILE|-\n"
    "Adds one model component to a measured rate column and writes it as CSV: the column (same name) and\n"
    "`sample`, the 0-based sample index (so that a missing sample stays an empty cell, never a skipped line).\n"
    "  INPUT          text file of rate samples (as driftlab explain reads it), .gz ok\n"
    "  --unit U       unit of the rate values (rad/s, mrad/s, deg/s, deg/h), else the column name's suffix\n"
    "  --add KIND     ramp, white_angle, gm_rate, bias_instability, rrw, sinusoid or bias_step, with its\n"
    "                 parameters in the RECORD's unit U (components.hpp with rad/s read as U):\n"
    "                   ramp:a2 [U/s]   white_angle:q [U*s]   gm_rate:sigma [U],beta [1/s]\n"
    "                   bias_instability:B [U]   rrw:K [U/s^0.5]   sinusoid:A [U],f [Hz]\n"
    "                   bias_step:size [U],at [s]\n"
    "                 e.g. --add sinusoid:A=0.02,f=0.3 or, with --z, only the shape: --add sinusoid:f=0.3\n"
    "  --z Z          set the amplitude (a2, q, sigma, B, K, A or size) so that the component lifts the\n"
    "                 record's own D^N by z of its standard deviations at its most visible point:\n"
    "                 z = max ln(1 + E_c / D_record) / sqrt(2 N m / count) over the half-octave taus, N = 1..3\n"
    "  --negative     with --z: a negative amplitude (a ramp down, a step down)\n"
    "  --seed K       unsigned 64-bit seed of the component's noise (default 1); same seed, same bytes\n"
    "  --grid G       sensor (default): the sum is rounded to the sensor's LSB (the gcd of the record's counts),\n"
    "                 as the sensor would have quantised it; none: the exact sum, shortest round-trip decimals\n"
    "  --flicker-low HZ  lowest flicker pole of bias_instability (default 1e-7 Hz)\n"
    "  --out FILE|-   output; written to a temporary and renamed when complete\n"
    "Missing samples stay missing. The header comments name the component, its parameters with\n"
    "units, the seed and z.\n";

// The suite's kinds: every component explain names as a cause.
bool injectable(Component c) {
  switch (c) {
    case Component::kRamp:
    case Component::kWhiteAngle:
    case Component::kGmRate:
    case Component::kBiasInstability:
    case Component::kRrw:
    case Component::kSinusoid:
    case Component::kBiasStep: return true;
    default: return false;
  }
}

std::string fmt(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

// A parameter's unit with the record's rate unit U in place of rad/s (components.hpp spells them in SI).
std::string record_unit(const std::string& si, const std::string& u) {
  if (si == "rad/s") return u;
  if (si == "rad/s^2") return "(" + u + ")/s";
  if (si == "rad") return "(" + u + ")*s";
  if (si == "rad/s^1.5") return "(" + u + ")/s^0.5";
  if (si == "rad/s^0.5") return "(" + u + ")*s^0.5";
  return si;  // 1/s, Hz, s
}

struct AddSpec {
  Component c{};
  double p[model::kMaxParams] = {};
  bool given[model::kMaxParams] = {};
};

AddSpec parse_add(const std::string& text) {
  AddSpec a;
  const std::size_t colon = text.find(':');
  const std::string name = text.substr(0, colon);
  if (!model::component_from_name(name.c_str(), a.c) || !injectable(a.c)) {
    throw UsageError("--add: '" + io::printable(name) +
                     "' is not a component to add (ramp, white_angle, gm_rate, bias_instability, rrw, sinusoid, bias_step)");
  }
  const model::ComponentInfo& ci = model::info(a.c);
  if (colon == std::string::npos) return a;
  for (const std::string& item : io::split_list(text.substr(colon + 1))) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw UsageError("--add " + name + ": '" + io::printable(item) + "' is not P=VALUE");
    const std::string key = item.substr(0, eq), val = item.substr(eq + 1);
    std::size_t k = 0;
    while (k < ci.param_count && key != ci.params[k].name) ++k;
    if (k == ci.param_count) {
      std::string names;
      for (std::size_t j = 0; j < ci.param_count; ++j) names += std::string(j ? ", " : "") + ci.params[j].name;
      throw UsageError("--add " + name + ": unknown parameter '" + io::printable(key) + "' (" + names + ")");
    }
    if (a.given[k]) throw UsageError("--add " + name + ": " + key + " given more than once");
    double v = 0.0;
    const auto r = std::from_chars(val.data(), val.data() + val.size(), v);
    if (r.ec != std::errc() || r.ptr != val.data() + val.size() || !std::isfinite(v))
      throw UsageError("--add " + name + ": " + key + " expects a finite number, got '" + io::printable(val) + "'");
    a.p[k] = v;
    a.given[k] = true;
  }
  return a;
}

// Shape parameters a record can show: at inside the record, f below Nyquist, beta at most 1/(2 tau0).
void check_shape(const AddSpec& a, double tau0_s, double duration_s, const std::string& u) {
  const model::ComponentInfo& ci = model::info(a.c);
  const std::string where = std::string("--add ") + ci.name + ": ";
  if (a.c == Component::kBiasStep && !(a.p[1] > 0.0 && a.p[1] < duration_s))
    throw UsageError(where + "at = " + fmt(a.p[1]) + " s is not inside the record (0, " + fmt(duration_s) + ") s");
  if (a.c == Component::kSinusoid && !(a.p[1] > 0.0 && a.p[1] <= 0.5 / tau0_s))
    throw UsageError(where + "f = " + fmt(a.p[1]) + " Hz is not in (0, " + fmt(0.5 / tau0_s) + "] Hz (Nyquist)");
  if (a.c == Component::kGmRate && !(a.p[1] > 0.0 && a.p[1] <= 0.5 / tau0_s))
    throw UsageError(where + "beta = " + fmt(a.p[1]) + " 1/s is not in (0, " + fmt(0.5 / tau0_s) + "] 1/s");
  for (std::size_t k = 0; k < ci.param_count; ++k) {
    const bool signed_ok = a.c == Component::kRamp || (a.c == Component::kBiasStep && k == 0);
    if (!signed_ok && a.p[k] < 0.0)
      throw UsageError(where + ci.params[k].name + " = " + fmt(a.p[k]) + " " + record_unit(ci.params[k].unit, u) +
                       ": must be >= 0");
  }
}

// value = count * 10^e as an exact decimal string (the reader's counts of a rate column, offset 0).
std::string decimal_of(std::int64_t count, int e) {
  const bool neg = count < 0;
  std::string s = std::to_string(neg ? 0U - static_cast<std::uint64_t>(count) : static_cast<std::uint64_t>(count));
  if (e >= 0) {
    if (s != "0") s.append(static_cast<std::size_t>(e), '0');
  } else {
    const auto frac = static_cast<std::size_t>(-e);
    if (s.size() <= frac) s.insert(0, frac - s.size() + 1U, '0');
    s.insert(s.size() - frac, 1, '.');
  }
  return neg ? "-" + s : s;
}

int run(int argc, char** argv) {
  std::string add_text, out_path, grid = "sensor";
  double z = 0.0;
  bool have_z = false, negative = false;
  std::uint64_t seed = 1;
  sim::SynthOptions so;
  io::InputOptionSet accepted;
  accepted.kind = accepted.orders = accepted.taus = accepted.overlap = accepted.binary = false;
  const std::vector<io::CommandOption> own = {{"--add", true},  {"--z", true},    {"--negative", false},
                                              {"--seed", true}, {"--grid", true}, {"--flicker-low", true},
                                              {"--out", true}};
  const io::InputOptions o =
      io::parse_input_options(argc, argv, accepted, own, [&](const std::string& a, const std::string& v) {
        if (a == "--add") add_text = v;
        else if (a == "--z") { z = io::parse_positive(a, v); have_z = true; }
        else if (a == "--negative") negative = true;
        else if (a == "--seed") {
          const auto r = std::from_chars(v.data(), v.data() + v.size(), seed);
          if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size())
            throw UsageError("--seed expects an unsigned 64-bit integer, got '" + io::printable(v) + "'");
        } else if (a == "--grid") {
          if (v != "sensor" && v != "none") throw UsageError("--grid expects sensor or none, got '" + io::printable(v) + "'");
          grid = v;
        } else if (a == "--flicker-low") so.flicker_low_hz = io::parse_positive(a, v);
        else if (a == "--out") out_path = v;
      });
  if (add_text.empty()) throw UsageError("missing --add KIND[:P=V,...] (the component to add)");
  if (out_path.empty()) throw UsageError("missing --out FILE (or - for standard output)");
  if (negative && !have_z) throw UsageError("--negative applies with --z only (give a signed amplitude instead)");
  AddSpec a = parse_add(add_text);
  const model::ComponentInfo& ci = model::info(a.c);
  for (std::size_t k = 0; k < ci.param_count; ++k) {
    if (k == 0 && have_z) {
      if (a.given[0]) throw UsageError(std::string("--add ") + ci.name + ": give " + ci.params[0].name + " or --z, not both");
      continue;
    }
    if (!a.given[k])
      throw UsageError(std::string("--add ") + ci.name + ": missing " + ci.params[k].name +
                       (k == 0 ? " (or --z Z to size it)" : ""));
  }
  if (negative && a.c != Component::kRamp && a.c != Component::kBiasStep)
    throw UsageError(std::string("--negative: ") + ci.name + "'s amplitude is not signed (ramp and bias_step only)");

  io::Recording rec = io::read_input(o, explain::kOrders);
  const io::Column& col = rec.columns.at(0);
  std::string unit_from;
  const io::Unit& unit = io::resolve_unit(o.unit, col.name, io::Quantity::kRate, unit_from);
  const std::string u = unit.name;
  const std::string source = rec.source + " column '" + col.name + "'";
  if (col.missing == col.counts.size()) throw InputError(source + ": every sample is missing");
  const double tau0 = o.tau0_s;
  const double duration = static_cast<double>(col.counts.size()) * tau0;
  a.p[0] = have_z ? 1.0 : a.p[0];
  check_shape(a, tau0, duration, u);

  std::string sizing = "parameters given";
  if (have_z) {
    // The record's own D^N in (U s)^2: the base over which the component's lift is measured.
    const explain::RecordSf base = explain::record_sf(col.counts, col.status, col.quant.lsb, tau0);
    a.p[0] = explain::amplitude_for_effect(a.c, a.p[1], z, base);
    const double lift = explain::effect_size(a.c, a.p, base);
    // The bisection's bracket (amplitudes e^-40..e^10 U) holds every effect a record of this kind can show;
    // outside it (an absurd z, a unit like deg/h with huge values) say so rather than write another size.
    if (!(std::fabs(lift - z) <= 1e-6 * z))
      throw UsageError("--z " + fmt(z) + ": no " + ci.name + " amplitude in e^-40..e^10 " +
                       record_unit(ci.params[0].unit, u) + " gives it (reached " + fmt(lift) + ")");
    if (negative) a.p[0] = -a.p[0];
    sizing = "z " + fmt(z) + " over the record's own D^N (lift " + fmt(lift) + ")";
  }
  model::Params params;
  params.set(a.c, a.p[0], a.p[1], a.p[2]);
  const double rate_hz = 1.0 / tau0;
  const std::string err = sim::validate(params, rate_hz, {}, so);
  if (!err.empty()) throw UsageError("--add: " + err);
  // The generators are linear in the amplitude, so they run in U: their rad/s is read as U throughout.
  sim::Synth syn(params, rate_hz, seed, {}, so);

  std::string added = ci.name;
  for (std::size_t k = 0; k < ci.param_count; ++k)
    added += std::string(" ") + ci.params[k].name + "=" + fmt(a.p[k]) + " " + record_unit(ci.params[k].unit, u);
  const std::int64_t g = explain::sensor_lsb_counts(col);
  const double sensor_lsb = col.quant.lsb * static_cast<double>(g);
  const bool on_grid = grid == "sensor";
  const bool exact_decimal = col.offset == 0.0;  // rate columns: value = count * 10^lsb_exp10 exactly
  io::OutputFile out(out_path);
  out.write("# driftsim inject: " + source + ", unit " + u + " (from the " + unit_from + "), rate_hz " + fmt(rate_hz) +
            ", samples " + std::to_string(col.counts.size()) + "\n# added: " + added + "\n# seed " + std::to_string(seed) +
            ", sized by " + sizing + "\n# grid: " +
            (on_grid ? "sensor LSB " + fmt(sensor_lsb) + " " + u + " (the sum rounded to it, half to even)"
                     : std::string("none (the exact sum)")) +
            "\n" + col.name + ",sample\n");
  std::string line;
  for (std::size_t k = 0; k < col.counts.size(); ++k) {
    const double add = syn.next_rate_rad_s();
    if (!std::isfinite(add)) throw InputError("--add " + added + ": sample " + std::to_string(k) + " is not a finite number");
    line.clear();
    if (col.status[k] == sf::SampleStatus::kValid) {
      if (on_grid) {
        const double steps = std::nearbyint(add / sensor_lsb);
        if (!(std::fabs(steps) < 1e15)) throw InputError("--add " + added + ": sample " + std::to_string(k) + " is out of range");
        const std::int64_t c = col.counts[k] + g * static_cast<std::int64_t>(steps);
        line = exact_decimal ? decimal_of(c, col.quant.lsb_exp10) : fmt(col.offset + static_cast<double>(c) * col.quant.lsb);
      } else {
        line = fmt(col.value(k) + add);
      }
    }
    line += ',';
    line += std::to_string(k);
    line += '\n';
    out.write(line);
  }
  out.commit();
  std::fprintf(stderr, "driftsim inject: added %s (seed %llu, %s)\n", added.c_str(), static_cast<unsigned long long>(seed),
               sizing.c_str());
  return exit_code::kOk;
}

DRIFTWATCH_COMMAND(inject, "a measured record with one model component added (csv)", kUsage, run);

}  // namespace
}  // namespace driftwatch::host
