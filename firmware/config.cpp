#include "config.hpp"

#include "monitor/period.hpp"
#include "regular_file.hpp"

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace driftwatch::firmware {
namespace {

struct KeyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Numbers are decimal only: C's readers would take 0100 as octal 64 (strtoll base 0) and 0x1p3 as a hex float.
bool decimal_number_chars(const std::string& v) {
  for (const char ch : v)
    if (!((ch >= '0' && ch <= '9') || ch == '.' || ch == 'e' || ch == 'E' || ch == '+' || ch == '-')) return false;
  return true;
}

double to_double(const std::string& v) {
  if (v.empty()) throw KeyError("empty value, expected a number");
  if (!decimal_number_chars(v)) throw KeyError("'" + v + "' is not a finite decimal number");
  const char* s = v.c_str();
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(s, &end);
  if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(d)) throw KeyError("'" + v + "' is not a finite number");
  return d;
}

// Optional sign, then decimal digits only (leading zeros are decimal: 0100 is 100); the value is compared with
// lo..hi before any narrowing, and a value beyond int64 is out of range, not wrapped.
long long to_integer(const std::string& v, long long lo, long long hi) {
  if (v.empty()) throw KeyError("empty value, expected an integer");
  std::size_t i = v[0] == '-' || v[0] == '+' ? 1U : 0U;
  const bool negative = v[0] == '-';
  if (i == v.size()) throw KeyError("'" + v + "' is not an integer");
  if (v.size() > i + 1U && v[i] == '0' && (v[i + 1U] == 'x' || v[i + 1U] == 'X'))
    throw KeyError("'" + v + "' is not a decimal integer (hexadecimal is not read; write it in decimal)");
  const std::string range = " is outside " + std::to_string(lo) + ".." + std::to_string(hi);
  constexpr unsigned long long kLimit = 1ULL << 63;  // |INT64_MIN|
  unsigned long long mag = 0;
  for (; i < v.size(); ++i) {
    const char ch = v[i];
    if (ch < '0' || ch > '9') throw KeyError("'" + v + "' is not an integer");
    const auto digit = static_cast<unsigned>(ch - '0');
    if (mag > (kLimit - digit) / 10U) throw KeyError(v + range);  // before the product could pass 2^63
    mag = mag * 10U + digit;
  }
  if (!negative && mag == kLimit) throw KeyError(v + range);
  const long long x = !negative ? static_cast<long long>(mag)
                                : (mag == kLimit ? INT64_MIN : -static_cast<long long>(mag));
  if (x < lo || x > hi) throw KeyError(v + range);
  return x;
}

bool to_bool(const std::string& v) {
  if (v == "true" || v == "1" || v == "yes" || v == "on") return true;
  if (v == "false" || v == "0" || v == "no" || v == "off") return false;
  throw KeyError("'" + v + "' is not a boolean (true/false)");
}

double positive(const std::string& v) {
  const double d = to_double(v);
  if (!(d > 0.0)) throw KeyError("must be > 0, got " + v);
  return d;
}

// A period in seconds within lo..hi (hi <= kMaxPeriodS), checked before any conversion to nanoseconds.
double seconds(const std::string& v, double lo, double hi) {
  const double d = to_double(v);
  if (!(d >= lo && d <= hi)) {
    char range[96];
    std::snprintf(range, sizeof(range), "must be %g..%g s, got ", lo, hi);
    throw KeyError(range + v);
  }
  return d;
}

double non_negative(const std::string& v) {
  const double d = to_double(v);
  if (!(d >= 0.0)) throw KeyError("must be >= 0 (0: no check), got " + v);
  return d;
}

std::uint32_t power_of_two(const std::string& v) {
  const auto x = static_cast<std::uint32_t>(to_integer(v, 1, 1LL << 24));
  if ((x & (x - 1U)) != 0U) throw KeyError(v + " is not a power of two (the m ladder is octave)");
  return x;
}

using Setter = std::function<void(const std::string&, DaemonConfig&)>;
struct Key {
  const char* name;  // "section.key"
  Setter set;
  bool list = false;  // takes several values (CLI11 splits "1,2,3" and "1 2 3"); the setter gets them joined by ','
};

// "1,2,4" -> order bits; each 1..4, no repeats.
std::uint8_t order_list(const std::string& v) {
  std::uint8_t mask = 0;
  std::size_t pos = 0;
  while (pos <= v.size()) {
    const std::size_t comma = v.find(',', pos);
    const std::string item = v.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    const auto n = static_cast<unsigned>(to_integer(item, 1, 4));
    const auto bit = static_cast<std::uint8_t>(1U << (n - 1U));
    if ((mask & bit) != 0U) throw KeyError("order " + item + " given twice");
    mask = static_cast<std::uint8_t>(mask | bit);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return mask;
}

std::vector<Key> keys() {
  using C = DaemonConfig;
  auto hyst_all = [](C& c, auto f) {
    for (auto& h : c.monitor.hysteresis) f(h);
  };
  return {
      {"can.iface", [](const std::string& v, C& c) {
         if (v.empty() || v.size() >= 16) throw KeyError("interface name must be 1..15 characters");
         c.iface = v;
       }},
      {"can.sensor_address", [](const std::string& v, C& c) {
         c.sensor_address = v == "any" ? -1 : static_cast<int>(to_integer(v, 0, 253));
       }},
      {"can.monitor_address", [](const std::string& v, C& c) { c.monitor_address = static_cast<std::uint8_t>(to_integer(v, 0, 253)); }},
      {"can.rcvbuf_bytes", [](const std::string& v, C& c) { c.rcvbuf_bytes = static_cast<int>(to_integer(v, 0, 1 << 28)); }},
      {"can.rx_coalesce_s", [](const std::string& v, C& c) {
         c.rx_coalesce_s = to_double(v);
         if (!(c.rx_coalesce_s >= 0.0 && c.rx_coalesce_s <= 0.02)) throw KeyError("must be 0..0.02 s");
       }},
      {"sensor.input", [](const std::string& v, C& c) {
         if (v == "native")
           c.input = InputFormat::kNativeRate;
         else if (v == "ari")
           c.input = InputFormat::kAri;
         else
           throw KeyError("'" + v + "' is not one of native, ari");
       }},
      {"sensor.axes", [](const std::string& v, C& c) { c.axes = static_cast<unsigned>(to_integer(v, 1, 3)); }},
      {"sensor.rate_hz", [](const std::string& v, C& c) {
         c.rate_hz = positive(v);
         if (c.rate_hz > 100000.0) throw KeyError("must be <= 100000 Hz");
       }},
      {"sensor.rate_lsb_rad_s", [](const std::string& v, C& c) { c.rate_lsb_rad_s = positive(v); }},
      {"sensor.full_scale_rad_s", [](const std::string& v, C& c) { c.full_scale_rad_s = non_negative(v); }},
      {"sensor.max_step_rad_s", [](const std::string& v, C& c) { c.max_step_rad_s = non_negative(v); }},
      {"model.file", [](const std::string& v, C& c) {
         if (v.empty()) throw KeyError("empty path");
         c.model_file = v;
       }},
      {"estimator.max_m", [](const std::string& v, C& c) { c.max_m = power_of_two(v); }},
      {"estimator.overlap_p", [](const std::string& v, C& c) { c.overlap_p = static_cast<std::uint32_t>(to_integer(v, 0, 1 << 16)); }},
      {"estimator.live_window_points", [](const std::string& v, C& c) {
         c.live_window_points = static_cast<std::uint32_t>(to_integer(v, 16, 1LL << 26));
       }},
      {"health.publish_period_s", [](const std::string& v, C& c) { c.publish_period_s = seconds(v, 0.001, 3600.0); }},
      {"health.tick_period_s", [](const std::string& v, C& c) { c.tick_period_s = seconds(v, 0.001, 10.0); }},
      {"health.block_samples", [](const std::string& v, C& c) { c.monitor.block_samples = static_cast<std::uint32_t>(to_integer(v, 16, 1 << 24)); }},
      {"health.raise_after", [](const std::string& v, C& c) {
         const auto n = static_cast<std::uint16_t>(to_integer(v, 1, 1000));
         for (std::size_t i = 0; i < health::kFirstDataFlag; ++i) c.monitor.hysteresis[i].raise_after = n;
       }},
      {"health.data_raise_after", [](const std::string& v, C& c) {
         const auto n = static_cast<std::uint16_t>(to_integer(v, 1, 1000));
         for (std::size_t i = health::kFirstDataFlag; i < health::kFlagCount; ++i) c.monitor.hysteresis[i].raise_after = n;
       }},
      {"health.clear_after", [hyst_all](const std::string& v, C& c) {
         const auto n = static_cast<std::uint16_t>(to_integer(v, 1, 1000));
         hyst_all(c, [n](health::HysteresisConfig& h) { h.clear_after = n; });
       }},
      {"health.arw_m", [](const std::string& v, C& c) { c.arw_m = power_of_two(v); }},
      {"health.bias_instability_m", [](const std::string& v, C& c) { c.bias_instability_m = power_of_two(v); }},
      {"health.rrw_m", [](const std::string& v, C& c) { c.rrw_m = power_of_two(v); }},
      {"health.ramp_m", [](const std::string& v, C& c) { c.ramp_m = power_of_two(v); }},
      {"health.bias_m", [](const std::string& v, C& c) { c.bias_m = power_of_two(v); }},
      {"health.confidence", [](const std::string& v, C& c) {
         c.confidence = to_double(v);
         if (!(c.confidence > 0.5 && c.confidence < 1.0)) throw KeyError("must be between 0.5 and 1 (exclusive)");
       }},
      {"health.arw_degraded_ratio", [](const std::string& v, C& c) { c.monitor.arw.degraded_ratio = positive(v); }},
      {"health.arw_fault_ratio", [](const std::string& v, C& c) { c.monitor.arw.fault_ratio = positive(v); }},
      {"health.bias_instability_degraded_ratio", [](const std::string& v, C& c) { c.monitor.bias_instability.degraded_ratio = positive(v); }},
      {"health.bias_instability_fault_ratio", [](const std::string& v, C& c) { c.monitor.bias_instability.fault_ratio = positive(v); }},
      {"health.rrw_degraded_ratio", [](const std::string& v, C& c) { c.monitor.rrw.degraded_ratio = positive(v); }},
      {"health.rrw_fault_ratio", [](const std::string& v, C& c) { c.monitor.rrw.fault_ratio = positive(v); }},
      {"health.ramp_degraded_rad_s2", [](const std::string& v, C& c) { c.monitor.ramp_rad_s2.degraded = positive(v); }},
      {"health.ramp_fault_rad_s2", [](const std::string& v, C& c) { c.monitor.ramp_rad_s2.fault = positive(v); }},
      {"health.bias_degraded_rad_s", [](const std::string& v, C& c) { c.monitor.bias_rad_s.degraded = positive(v); }},
      {"health.bias_fault_rad_s", [](const std::string& v, C& c) { c.monitor.bias_rad_s.fault = positive(v); }},
      {"health.lost_fault_fraction", [](const std::string& v, C& c) {
         c.monitor.lost_fault_fraction = to_double(v);
         if (!(c.monitor.lost_fault_fraction >= 0.0 && c.monitor.lost_fault_fraction <= 1.0)) throw KeyError("must be 0..1");
       }},
      {"health.saturation_fault_fraction", [](const std::string& v, C& c) {
         c.monitor.saturation_fault_fraction = to_double(v);
         if (!(c.monitor.saturation_fault_fraction >= 0.0 && c.monitor.saturation_fault_fraction <= 1.0)) throw KeyError("must be 0..1");
       }},
      {"health.stuck_samples", [](const std::string& v, C& c) { c.monitor.stuck_samples = static_cast<std::uint32_t>(to_integer(v, 2, 1 << 24)); }},
      {"health.silent_timeout_s", [](const std::string& v, C& c) {
         const double s = positive(v);
         if (s > 3600.0) throw KeyError("must be <= 3600 s");
         c.monitor.silent_timeout_ns = period_ns(s);
       }},
      {"telemetry.period_s", [](const std::string& v, C& c) {
         const double p = to_double(v);
         if (!(p == 0.0 || (p >= 1.0 && p <= 86400.0))) throw KeyError("must be 0 (off) or 1..86400 s, got " + v);
         c.telemetry.period_s = p;
       }},
      {"telemetry.orders", [](const std::string& v, C& c) { c.telemetry.order_mask = order_list(v); }, true},
      {"telemetry.windows", [](const std::string& v, C& c) {
         if (v == "live" || v == "cumulative" || v == "both") {
           c.telemetry.live = v != "cumulative";
           c.telemetry.cumulative = v != "live";
         } else {
           throw KeyError("'" + v + "' is not one of live, cumulative, both");
         }
       }},
      {"telemetry.model_params", [](const std::string& v, C& c) { c.telemetry.model_params = to_bool(v); }},
      {"telemetry.max_frames_per_s", [](const std::string& v, C& c) {
         c.telemetry.max_frames_per_s = positive(v);
         if (c.telemetry.max_frames_per_s > 1000.0) throw KeyError("must be <= 1000 frames/s");
       }},
      {"state.file", [](const std::string& v, C& c) { c.state_file = v; }},
      {"state.period_s", [](const std::string& v, C& c) { c.state_period_s = seconds(v, 1.0, kMaxPeriodS); }},
      {"state.reset_cumulative", [](const std::string& v, C& c) { c.reset_cumulative = to_bool(v); }},
      {"gpio.chip", [](const std::string& v, C& c) { c.gpio_chip = v; }},
      {"gpio.line", [](const std::string& v, C& c) { c.gpio_line = v; }},
      {"gpio.active_low", [](const std::string& v, C& c) { c.gpio_active_low = to_bool(v); }},
      {"gpio.mode", [](const std::string& v, C& c) {
         if (v == "level")
           c.gpio_mode = hal::HealthLineMode::kLevel;
         else if (v == "toggle")
           c.gpio_mode = hal::HealthLineMode::kToggle;
         else
           throw KeyError("'" + v + "' is not one of level, toggle");
       }},
      {"log.status_file", [](const std::string& v, C& c) { c.status_file = v; }},
      {"log.status_period_s", [](const std::string& v, C& c) { c.status_period_s = seconds(v, 0.01, 86400.0); }},
      {"log.verbose", [](const std::string& v, C& c) { c.verbose = to_bool(v); }},
  };
}

// Cross-key checks once every key is read.
std::string check_whole(const DaemonConfig& c) {
  auto ratio = [](const char* name, const health::RatioBand& b) -> std::string {
    if (!(b.degraded_ratio > 1.0)) return std::string("[health] ") + name + "_degraded_ratio: must be > 1";
    if (b.fault_ratio < b.degraded_ratio) return std::string("[health] ") + name + "_fault_ratio: must be >= " + name + "_degraded_ratio";
    return "";
  };
  for (const std::string& e : {ratio("arw", c.monitor.arw), ratio("bias_instability", c.monitor.bias_instability), ratio("rrw", c.monitor.rrw)})
    if (!e.empty()) return e;
  if (c.monitor.ramp_rad_s2.fault < c.monitor.ramp_rad_s2.degraded) return "[health] ramp_fault_rad_s2: must be >= ramp_degraded_rad_s2";
  if (c.monitor.bias_rad_s.fault < c.monitor.bias_rad_s.degraded) return "[health] bias_fault_rad_s: must be >= bias_degraded_rad_s";
  const struct {
    const char* key;
    std::uint32_t m;
    unsigned order;
  } taus[] = {{"arw_m", c.arw_m, 2}, {"bias_instability_m", c.bias_instability_m, 2}, {"rrw_m", c.rrw_m, 2}, {"ramp_m", c.ramp_m, 2}, {"bias_m", c.bias_m, 1}};
  for (const auto& t : taus) {
    if (t.m > c.max_m) return std::string("[health] ") + t.key + ": " + std::to_string(t.m) + " is above [estimator] max_m = " + std::to_string(c.max_m);
    // The window must span the increment twice over, so the live estimate always has W - N m >= N m terms.
    if (static_cast<std::uint64_t>(t.order) * t.m * 2U > c.live_window_points)
      return std::string("[health] ") + t.key + ": the live window ([estimator] live_window_points = " + std::to_string(c.live_window_points) +
             ") must be at least 2 x order " + std::to_string(t.order) + " x m = " + std::to_string(2U * t.order * t.m) + " points";
  }
  for (const auto& [key, rad_s] : {std::pair<const char*, double>{"full_scale_rad_s", c.full_scale_rad_s}, {"max_step_rad_s", c.max_step_rad_s}})
    if (rad_s > 0.0 && c.input == InputFormat::kNativeRate && rad_s < c.rate_lsb_rad_s)
      return std::string("[sensor] ") + key + ": below one count (rate_lsb_rad_s = " + std::to_string(c.rate_lsb_rad_s) + "); 0 turns the check off";
  if (c.model_file.empty()) return "[model] file: missing (the reference model is required)";
  if (c.gpio_chip.empty() != c.gpio_line.empty()) return "[gpio] chip and line: set both or neither";
  return "";
}

}  // namespace

std::string parse_config(const std::string& text, const std::string& where, DaemonConfig& out) {
  DaemonConfig c;
  std::vector<CLI::ConfigItem> items;
  // A UTF-8 byte-order mark (as some editors write) is not part of the first key.
  const std::size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3U : 0U;
  try {
    std::istringstream in(text.substr(bom));
    CLI::ConfigINI reader;
    items = reader.from_config(in);
  } catch (const std::exception& e) {
    return "config " + where + ": cannot parse: " + e.what();
  }
  const std::vector<Key> table = keys();
  std::vector<std::string> seen;
  for (const CLI::ConfigItem& it : items) {
    if (it.name == "++" || it.name == "--") continue;  // section markers of the reader
    std::string section;
    for (const std::string& p : it.parents) section += (section.empty() ? "" : ".") + p;
    const std::string full = section.empty() ? it.name : section + "." + it.name;
    const std::string label = section.empty() ? it.name : "[" + section + "] " + it.name;
    const Key* key = nullptr;
    for (const Key& k : table)
      if (full == k.name) key = &k;
    if (key == nullptr) return "config " + where + ": " + label + ": unknown key";
    for (const std::string& s : seen)
      if (s == full) return "config " + where + ": " + label + ": given twice";
    seen.push_back(full);
    if (it.inputs.empty() || (!key->list && it.inputs.size() != 1))
      return "config " + where + ": " + label + ": expected one value, got " + std::to_string(it.inputs.size()) +
             " (the key given twice, a list, or a comment on the value's line; comments go on their own line)";
    std::string value = it.inputs[0];
    for (std::size_t i = 1; i < it.inputs.size(); ++i) value += "," + it.inputs[i];
    try {
      key->set(value, c);
    } catch (const KeyError& e) {
      return "config " + where + ": " + label + ": " + e.what();
    }
  }
  const std::string whole = check_whole(c);
  if (!whole.empty()) return "config " + where + ": " + whole;
  out = c;
  return "";
}

std::string load_config(const std::string& path, DaemonConfig& out) {
  std::string text;
  const std::string why = read_regular_file(path, kMaxConfigBytes, text);
  if (!why.empty()) return "config " + path + ": " + why;
  return parse_config(text, path, out);
}

}  // namespace driftwatch::firmware
