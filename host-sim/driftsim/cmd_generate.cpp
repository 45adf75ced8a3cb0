// driftsim generate: synthetic gyro data from a model file (host-sim/sim), as CSV, raw int32 counts or a
// candump log of native sensor frames. docs/driftsim.md describes the formats.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/argv.hpp"
#include "cli/value.hpp"
#include "command.hpp"
#include "candump.hpp"
#include "feed/feeder.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/usage_error.hpp"
#include "model/components.hpp"
#include "modelio/model_file.hpp"
#include "protocol/native.hpp"
#include "sim/synth.hpp"

namespace {

using driftwatch::model::Component;
using driftwatch::model::ComponentInfo;
using driftwatch::model::Params;
namespace sim = driftwatch::sim;
namespace model = driftwatch::model;

using driftwatch::io::InputError;
using driftwatch::io::UsageError;

// The longest record generate writes: 10^10 samples (116 days at 1 kHz; ~170 GB of CSV), above what the lab
// tools can hold (io/recording.hpp: 9 bytes per sample), so a larger count is a mistake, not a record.
constexpr std::uint64_t kMaxSamples = 10'000'000'000ULL;
constexpr double kMaxParamMagnitude = 1e100;

// Every sample must be a finite rate: a model whose parameters overflow double at this rate (N = 1e308)
// is an error, never an "inf" in the output.
void check_finite(const std::vector<sim::Sample>& s, std::uint64_t k, const std::string& model_path) {
  for (const sim::Sample& x : s) {
    if (!std::isfinite(x.rate_rad_s) || !std::isfinite(x.temperature_c)) {
      throw InputError(model_path + ": sample " + std::to_string(k) +
                       " is not a finite number: the model's parameters overflow double precision at this rate");
    }
  }
}

const char kUsage[] =
    "usage: driftsim generate --model MODEL.json --rate HZ (--duration S | --samples N) [options]\n"
    "  --model FILE|-     model, SI units: {\"arw\":{\"N\":1e-4}, \"rrw\":{\"K\":2e-7}, ...} or the output of\n"
    "                     `driftlab fit --json` (its \"params\", each parameter a number or {\"value\": x})\n"
    "  --rate HZ          output sample rate\n"
    "  --duration S       record length in seconds (rounded to whole samples), or --samples N\n"
    "                     (at most 1e10 samples)\n"
    "  --seed K           unsigned 64-bit seed (default 1); same seed, same bytes\n"
    "  --axes N           1..3 independent axes with the same model (default 1)\n"
    "  --lsb VALUE        quantise the rate to VALUE rad/s per count (required for i32le; candump default 1e-6)\n"
    "  --full-scale R     saturate at +-R rad/s\n"
    "  --lowpass HZ       output low-pass corner (first-order sections at the internal rate) [--lowpass-order K]\n"
    "  --decimation D     generate at D x rate and decimate (boxcar without --lowpass)\n"
    "  --temperature SPEC temperature channel and its bias: coeff=RAD_S_PER_C[,ambient=C][,start=C][,tau=S]\n"
    "                     [,swing=C][,period=S][,ref=C]\n"
    "  --flicker-low HZ   lowest flicker pole of bias_instability (default 1e-7 Hz)\n"
    "  --out FILE|-       output (default - = standard output)\n"
    "  --format F         csv (default; columns rate or rate_x,rate_y,rate_z in rad/s [, temperature_c]),\n"
    "                     i32le (raw little-endian int32 counts, axes interleaved), candump (native rate\n"
    "                     frames of core/protocol, one per axis per sample, sensor info every 100 samples)\n"
    "  --iface NAME       interface name written in candump lines (default vcan0)\n";

std::string fmt_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

// A decimal LSB: lsb == digits * 10^exp10 exactly as its shortest decimal form says (e.g. 1e-06 -> 1, -6;
// 2.5e-07 -> 25, -8). Quantised rates are then printed as the exact decimal counts * digits * 10^exp10,
// so a reader that works in decimal (host-sim/io) recovers the counts exactly.
struct DecimalLsb {
  std::uint64_t digits = 0;
  int exp10 = 0;
  bool ok = false;
};

DecimalLsb decimal_lsb(double lsb) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, lsb, std::chars_format::scientific);
  const std::string t(buf, r.ptr);  // d[.ddd]e[+-]XX
  const std::size_t e = t.find('e');
  DecimalLsb d;
  if (e == std::string::npos) return d;
  std::string mant = t.substr(0, e);
  int exp10 = std::stoi(t.substr(e + 1));
  const std::size_t dot = mant.find('.');
  if (dot != std::string::npos) {
    exp10 -= static_cast<int>(mant.size() - dot - 1U);
    mant.erase(dot, 1);
  }
  if (mant.size() > 17U) return d;
  d.digits = std::stoull(mant);
  d.exp10 = exp10;
  d.ok = d.digits > 0U;
  return d;
}

// counts * digits * 10^exp10 as an exact decimal string (decimal long multiplication: no 128-bit type,
// which 32-bit targets lack).
std::string exact_decimal(std::int64_t counts, const DecimalLsb& d) {
  const bool neg = counts < 0;
  const std::uint64_t mag = neg ? 0U - static_cast<std::uint64_t>(counts) : static_cast<std::uint64_t>(counts);
  const std::string a = std::to_string(mag);
  const std::string b = std::to_string(d.digits);
  std::vector<unsigned> acc(a.size() + b.size(), 0U);  // little-endian decimal digits
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      acc[i + j] += static_cast<unsigned>(a[a.size() - 1U - i] - '0') * static_cast<unsigned>(b[b.size() - 1U - j] - '0');
    }
  }
  for (std::size_t k = 0; k + 1U < acc.size(); ++k) {
    acc[k + 1U] += acc[k] / 10U;
    acc[k] %= 10U;
  }
  std::string s;
  for (std::size_t k = acc.size(); k-- > 0U;) {
    if (s.empty() && acc[k] == 0U) continue;
    s += static_cast<char>('0' + static_cast<char>(acc[k]));
  }
  if (s.empty()) s = "0";
  if (d.exp10 >= 0) {
    if (s != "0") s.append(static_cast<std::size_t>(d.exp10), '0');
  } else {
    const auto frac = static_cast<std::size_t>(-d.exp10);
    if (s.size() <= frac) s.insert(0, frac - s.size() + 1U, '0');
    s.insert(s.size() - frac, 1, '.');
  }
  if (neg && mag != 0U) s.insert(s.begin(), '-');
  return s;
}

double parse_double(const std::string& opt, const std::string& s) { return driftwatch::cli::parse_finite(opt, s); }
std::uint64_t parse_u64(const std::string& opt, const std::string& s) { return driftwatch::cli::parse_unsigned(opt, s); }

// ---------------------------------------------------------------------------------------------------------------
// Model file: host-sim/modelio reads both shapes (plain and `driftlab fit --json`) with what-and-where errors.
Params load_model(const std::string& path, std::string& summary) {
  const driftwatch::modelio::ModelFile mf = driftwatch::modelio::read_model_file(path);
  for (const ComponentInfo& ci : model::kComponents) {
    if (!mf.params.has(ci.id)) continue;
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      summary += (summary.empty() ? "" : " ") + std::string(ci.name) + "." + ci.params[k].name + "=" +
                 fmt_double(mf.params.get(ci.id, k)) + " " + ci.params[k].unit;
    }
  }
  if (summary.empty()) throw InputError(path + ": the model has no components");
  // Up front: a parameter this large (SI units) overflows double in the synthesis (variances are squares
  // of amplitudes times rates); no gyro is within orders of magnitude of it.
  for (const ComponentInfo& ci : model::kComponents) {
    if (!mf.params.has(ci.id)) continue;
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      const double v = mf.params.get(ci.id, k);
      if (!(std::fabs(v) <= kMaxParamMagnitude)) {
        throw InputError(path + ": " + ci.name + "." + ci.params[k].name + " = " + fmt_double(v) +
                         " is out of range (|value| <= " + fmt_double(kMaxParamMagnitude) + " " + ci.params[k].unit + ")");
      }
    }
  }
  return mf.params;
}

// ---------------------------------------------------------------------------------------------------------------
sim::Temperature parse_temperature(const std::string& spec) {
  sim::Temperature t;
  t.enabled = true;
  bool have_coeff = false;
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', pos), spec.size());
    const std::string item = spec.substr(pos, comma - pos);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw UsageError("--temperature: item '" + driftwatch::io::printable(item) + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq);
    const double v = parse_double("--temperature " + key, item.substr(eq + 1));
    if (key == "coeff") {
      t.bias_coeff_rad_s_per_c = v;
      have_coeff = true;
    } else if (key == "ambient") {
      t.ambient_c = v;
    } else if (key == "start") {
      t.start_c = v;
    } else if (key == "tau") {
      t.warmup_tau_s = v;
    } else if (key == "swing") {
      t.swing_c = v;
    } else if (key == "period") {
      t.swing_period_s = v;
    } else if (key == "ref") {
      t.reference_c = v;
    } else {
      throw UsageError("--temperature: unknown key '" + driftwatch::io::printable(key) + "' (coeff, ambient, start, tau, swing, period, ref)");
    }
    pos = comma + 1;
  }
  if (!have_coeff) throw UsageError("--temperature needs coeff=RAD_S_PER_C");
  return t;
}

struct Options {
  std::string model_path;
  double rate_hz = 0.0;
  bool have_rate = false;
  double duration_s = 0.0;
  bool have_duration = false;
  std::uint64_t samples = 0;
  bool have_samples = false;
  std::uint64_t seed = 1;
  unsigned axes = 1;
  bool have_lsb = false;
  std::string out = "-";
  std::string format = "csv";
  std::string iface = "vcan0";
  sim::SensorEffects fx;
  sim::SynthOptions so;
};

Options parse_args(int argc, char** argv) {
  Options o;
  auto opt = [](const char* name, driftwatch::cli::ValueHandler h) { return driftwatch::cli::value_option(name, std::move(h)); };
  driftwatch::cli::parse(argc, argv, {
      opt("--model", [&](const std::string& v) { o.model_path = v; }),
      opt("--rate", [&](const std::string& v) {
        o.rate_hz = parse_double("--rate", v);
        if (!(o.rate_hz > 0.0)) throw UsageError("--rate must be > 0 Hz, got " + v);
        o.have_rate = true;
      }),
      opt("--duration", [&](const std::string& v) {
        o.duration_s = parse_double("--duration", v);
        if (!(o.duration_s > 0.0)) throw UsageError("--duration must be > 0 s, got " + v);
        o.have_duration = true;
      }),
      opt("--samples", [&](const std::string& v) {
        o.samples = parse_u64("--samples", v);
        if (o.samples == 0U || o.samples > kMaxSamples)
          throw UsageError("--samples must be 1.." + std::to_string(kMaxSamples) + " (the documented cap), got " + v);
        o.have_samples = true;
      }),
      opt("--seed", [&](const std::string& v) { o.seed = parse_u64("--seed", v); }),
      opt("--axes", [&](const std::string& v) {
        const std::uint64_t n = parse_u64("--axes", v);
        if (n < 1U || n > 3U) throw UsageError("--axes must be 1, 2 or 3, got " + v);
        o.axes = static_cast<unsigned>(n);
      }),
      opt("--lsb", [&](const std::string& v) {
        o.fx.lsb_rad_s = parse_double("--lsb", v);
        if (!(o.fx.lsb_rad_s > 0.0)) throw UsageError("--lsb must be > 0 rad/s, got " + v);
        o.have_lsb = true;
      }),
      opt("--full-scale", [&](const std::string& v) {
        o.fx.full_scale_rad_s = parse_double("--full-scale", v);
        if (!(o.fx.full_scale_rad_s > 0.0)) throw UsageError("--full-scale must be > 0 rad/s, got " + v);
      }),
      opt("--lowpass", [&](const std::string& v) {
        o.fx.lowpass_hz = parse_double("--lowpass", v);
        if (!(o.fx.lowpass_hz > 0.0)) throw UsageError("--lowpass must be > 0 Hz, got " + v);
      }),
      opt("--lowpass-order", [&](const std::string& v) {
        const std::uint64_t n = parse_u64("--lowpass-order", v);
        if (n < 1U || n > 8U) throw UsageError("--lowpass-order must be 1..8, got " + v);
        o.fx.lowpass_order = static_cast<unsigned>(n);
      }),
      opt("--decimation", [&](const std::string& v) {
        const std::uint64_t n = parse_u64("--decimation", v);
        if (n < 1U || n > 1000000U) throw UsageError("--decimation must be 1..1000000, got " + v);
        o.fx.decimation = static_cast<unsigned>(n);
      }),
      opt("--temperature", [&](const std::string& v) { o.fx.temperature = parse_temperature(v); }),
      opt("--flicker-low", [&](const std::string& v) {
        o.so.flicker_low_hz = parse_double("--flicker-low", v);
        if (!(o.so.flicker_low_hz > 0.0)) throw UsageError("--flicker-low must be > 0 Hz, got " + v);
      }),
      opt("--out", [&](const std::string& v) { o.out = v; }),
      opt("--format", [&](const std::string& v) { o.format = driftwatch::cli::parse_choice("--format", v, {"csv", "i32le", "candump"}); }),
      opt("--iface", [&](const std::string& v) {
        if (v.empty()) throw UsageError("--iface expects a name");
        o.iface = v;
      }),
  });
  if (o.model_path.empty()) throw UsageError("missing --model MODEL.json");
  if (!o.have_rate) throw UsageError("missing --rate HZ");
  if (o.have_duration == o.have_samples) throw UsageError("give exactly one of --duration S and --samples N");
  if (o.have_duration) {
    const double n = std::round(o.duration_s * o.rate_hz);
    if (!(n >= 1.0) || n > static_cast<double>(kMaxSamples))
      throw UsageError("--duration " + fmt_double(o.duration_s) + " s at " + fmt_double(o.rate_hz) + " Hz is not 1.." +
                       std::to_string(kMaxSamples) + " samples (the documented cap)");
    o.samples = static_cast<std::uint64_t>(n);
  }
  if (o.format == "i32le" && !o.have_lsb) throw UsageError("--format i32le needs --lsb VALUE (rad/s per count)");
  if (o.format == "candump" && !o.have_lsb) o.fx.lsb_rad_s = driftwatch::protocol::kDefaultNativeRateLsbRadS;
  // The count range of the binary formats is a full scale of its own.
  double count_max = 0.0;
  if (o.format == "i32le") count_max = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  if (o.format == "candump") count_max = static_cast<double>(driftwatch::protocol::kNativeRateMax);
  if (count_max > 0.0) {
    const double fs = count_max * o.fx.lsb_rad_s;
    if (o.fx.full_scale_rad_s == 0.0 || o.fx.full_scale_rad_s > fs) o.fx.full_scale_rad_s = fs;
  }
  return o;
}

// ---------------------------------------------------------------------------------------------------------------
int run(int argc, char** argv) {
  const Options o = parse_args(argc, argv);
  std::string summary;
  const Params params = load_model(o.model_path, summary);
  const std::string err = sim::validate(params, o.rate_hz, o.fx, o.so);
  if (!err.empty()) throw InputError(o.model_path + ": " + err);
  sim::MultiSynth synth(params, o.axes, o.rate_hz, o.seed, o.fx, o.so);
  driftwatch::io::OutputFile out(o.out);
  std::vector<sim::Sample> s(o.axes);
  const bool temp = o.fx.temperature.enabled;

  if (o.format == "csv") {
    std::string head = "# driftsim generate: rate_hz " + fmt_double(o.rate_hz) + ", tau0_s " + fmt_double(1.0 / o.rate_hz) +
                       ", unit rad/s, seed " + std::to_string(o.seed) + ", axes " + std::to_string(o.axes) + ", samples " +
                       std::to_string(o.samples) + "\n# model " + o.model_path + ": " + summary + "\n# effects: lsb_rad_s " +
                       (o.fx.lsb_rad_s > 0.0 ? fmt_double(o.fx.lsb_rad_s) : std::string("none")) + ", full_scale_rad_s " +
                       (o.fx.full_scale_rad_s > 0.0 ? fmt_double(o.fx.full_scale_rad_s) : std::string("none")) +
                       ", lowpass_hz " + (o.fx.lowpass_hz > 0.0 ? fmt_double(o.fx.lowpass_hz) : std::string("none")) +
                       ", decimation " + std::to_string(o.fx.decimation) +
                       (temp ? ", temperature coeff_rad_s_per_c " + fmt_double(o.fx.temperature.bias_coeff_rad_s_per_c) : "") +
                       "\n# sample k covers ((k-1) tau0, k tau0]; rates are interval averages (docs/driftsim.md)\n";
    static const char* const kAxis[3] = {"rate_x", "rate_y", "rate_z"};
    if (o.axes == 1U) {
      head += "rate";
    } else {
      for (unsigned a = 0; a < o.axes; ++a) head += std::string(a ? "," : "") + kAxis[a];
    }
    head += temp ? ",temperature_c\n" : "\n";
    out.write(head);
    char line[256];
    const DecimalLsb dl = o.fx.lsb_rad_s > 0.0 ? decimal_lsb(o.fx.lsb_rad_s) : DecimalLsb{};
    for (std::uint64_t k = 0; k < o.samples; ++k) {
      synth.next(s.data());
      check_finite(s, k, o.model_path);
      char* p = line;
      char* const end = line + sizeof line;
      for (unsigned a = 0; a < o.axes; ++a) {
        if (a) *p++ = ',';
        if (dl.ok) {
          const std::string v = exact_decimal(s[a].counts, dl);
          std::memcpy(p, v.data(), v.size());
          p += v.size();
        } else {
          p = std::to_chars(p, end, s[a].rate_rad_s).ptr;
        }
      }
      if (temp) {
        *p++ = ',';
        p = std::to_chars(p, end, s[0].temperature_c).ptr;
      }
      *p++ = '\n';
      out.write(line, static_cast<std::size_t>(p - line));
    }
  } else if (o.format == "i32le") {
    for (std::uint64_t k = 0; k < o.samples; ++k) {
      synth.next(s.data());
      check_finite(s, k, o.model_path);
      unsigned char b[12];
      for (unsigned a = 0; a < o.axes; ++a) {
        const auto v = static_cast<std::uint32_t>(static_cast<std::int32_t>(s[a].counts));  // within int32: full scale
        for (unsigned i = 0; i < 4U; ++i) b[4U * a + i] = static_cast<unsigned char>(v >> (8U * i));
      }
      out.write(reinterpret_cast<const char*>(b), 4U * o.axes);
    }
  } else {  // candump
    driftwatch::feed::FeedConfig fc;
    fc.format = driftwatch::feed::FrameFormat::kNativeRate;
    fc.axes = o.axes;
    fc.rate_hz = o.rate_hz;
    fc.rate_lsb_rad_s = o.fx.lsb_rad_s;
    driftwatch::feed::Feeder feeder(fc);
    std::vector<driftwatch::feed::TimedFrame> frames;
    auto write_frames = [&]() {
      for (const auto& tf : frames) out.write(driftwatch::hal::format_candump(driftwatch::hal::candump_record(tf.time_ns, o.iface, tf.frame)) + "\n");
      frames.clear();
    };
    for (std::uint64_t k = 0; k < o.samples; ++k) {
      synth.next(s.data());
      check_finite(s, k, o.model_path);
      driftwatch::feed::Sample fs;
      fs.index = k;
      for (unsigned a = 0; a < o.axes; ++a) {
        fs.rate_counts[a] = static_cast<std::int32_t>(s[a].counts);
        fs.saturated[a] = s[a].saturated;
      }
      if (temp) {
        const double t128 = std::nearbyint(s[0].temperature_c * 128.0);
        fs.temperature = static_cast<std::int16_t>(std::clamp(t128, -32767.0, 32767.0));
      }
      feeder.push(fs, frames);
      write_frames();
    }
    feeder.finish(frames);
    write_frames();
  }
  out.commit();
  std::uint64_t clipped = 0;
  for (unsigned a = 0; a < o.axes; ++a) clipped += synth.axis(a).counters().saturated;
  if (clipped > 0U) {
    std::fprintf(stderr, "driftsim generate: %llu of %llu samples saturated at full scale %s rad/s\n",
                 static_cast<unsigned long long>(clipped), static_cast<unsigned long long>(o.samples * o.axes),
                 fmt_double(o.fx.full_scale_rad_s).c_str());
  }
  return 0;
}

}  // namespace

DRIFTWATCH_COMMAND(generate, "synthetic gyro data from a model (csv, i32le, candump)", kUsage, run);
