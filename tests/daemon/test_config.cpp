// Daemon configuration: the example parses, and each kind of mistake is an error naming the key.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "config.hpp"
#include "reference_model.hpp"

using driftwatch::firmware::DaemonConfig;
using driftwatch::firmware::parse_config;

namespace {
const char* kMinimal = "[model]\nfile = /tmp/m.json\n";

std::string err_of(const std::string& text) {
  DaemonConfig c;
  return parse_config(text, "t.ini", c);
}
}  // namespace

TEST_CASE("the shipped example configuration parses", "[config]") {
  std::ifstream f(std::string(DRIFTWATCH_SOURCE_DIR) + "/firmware/driftwatch.ini");
  REQUIRE(f);
  std::stringstream ss;
  ss << f.rdbuf();
  DaemonConfig c;
  const std::string e = parse_config(ss.str(), "driftwatch.ini", c);
  INFO(e);
  CHECK(e.empty());
  CHECK(c.iface == "can0");
  CHECK(c.axes == 3U);
  CHECK(c.telemetry.period_s == 10.0);
  CHECK(c.telemetry.order_mask == 0x3U);
}

TEST_CASE("values are read into the configuration", "[config]") {
  DaemonConfig c;
  const std::string text = std::string(kMinimal) +
                           "[can]\niface = vcan7\nsensor_address = 226\n[sensor]\naxes = 2\nrate_hz = 500\n"
                           "[health]\nraise_after = 4\nsilent_timeout_s = 0.5\n[gpio]\nchip = gpiochip1\nline = HEALTH\nmode = toggle\n";
  REQUIRE(parse_config(text, "t.ini", c).empty());
  CHECK(c.iface == "vcan7");
  CHECK(c.sensor_address == 0xE2);
  CHECK(c.axes == 2U);
  CHECK(c.rate_hz == 500.0);
  CHECK(c.monitor.hysteresis[3].raise_after == 4U);
  CHECK(c.monitor.silent_timeout_ns == 500'000'000);
  CHECK(c.gpio_mode == driftwatch::hal::HealthLineMode::kToggle);
}

TEST_CASE("config errors name the key and the problem", "[config]") {
  struct Case {
    const char* text;
    const char* must_contain;
  } cases[] = {
      {"[sensor]\naxes = 4\n", "[sensor] axes: 4 is outside 1..3"},
      {"[sensor]\naxes = two\n", "[sensor] axes: 'two' is not an integer"},
      {"[sensor]\nrate_hz = -5\n", "[sensor] rate_hz: must be > 0"},
      {"[sensor]\nrat_hz = 5\n", "[sensor] rat_hz: unknown key"},
      {"[sensr]\nrate_hz = 5\n", "[sensr] rate_hz: unknown key"},
      {"[sensor]\ninput = can\n", "[sensor] input: 'can' is not one of native, ari"},
      {"[estimator]\nmax_m = 1000\n", "[estimator] max_m: 1000 is not a power of two"},
      {"[health]\nrrw_m = 8192\n", "[health] rrw_m: 8192 is above [estimator] max_m"},
      {"[health]\narw_degraded_ratio = 5\narw_fault_ratio = 3\n", "arw_fault_ratio: must be >= arw_degraded_ratio"},
      {"[gpio]\nchip = gpiochip0\n", "[gpio] chip and line"},
      {"[can]\niface = a_very_long_interface_name\n", "[can] iface: interface name must be 1..15 characters"},
      {"[sensor]\naxes = 1\naxes = 2\n", "[sensor] axes: expected one value, got 2 (the key given twice"},
      {"[sensor]\naxes = 1 # one axis\n", "[sensor] axes: expected one value"},
      {"[gpio]\nactive_low = maybe\n", "[gpio] active_low: 'maybe' is not a boolean"},
  };
  for (const Case& k : cases) {
    const std::string e = err_of(std::string(kMinimal) + k.text);
    INFO("input: " << k.text << "\nerror: " << e);
    CHECK(e.find(k.must_contain) != std::string::npos);
    CHECK(e.find("t.ini") != std::string::npos);
  }
}

TEST_CASE("telemetry keys: defaults, values, lists of orders", "[config]") {
  DaemonConfig d;
  REQUIRE(parse_config(kMinimal, "t.ini", d).empty());
  CHECK(d.telemetry.period_s == 10.0);
  CHECK(d.telemetry.order_mask == 0x3U);
  CHECK(d.telemetry.live);
  CHECK(d.telemetry.cumulative);
  CHECK(d.telemetry.model_params);
  CHECK(d.telemetry.max_frames_per_s == 25.0);
  for (const char* orders : {"1,3,4", "1 3 4", "[1,3,4]"}) {
    DaemonConfig c;
    const std::string text = std::string(kMinimal) + "[telemetry]\nperiod_s = 2.5\norders = " + orders +
                             "\nwindows = live\nmodel_params = false\nmax_frames_per_s = 40\n";
    const std::string e = parse_config(text, "t.ini", c);
    INFO(orders << ": " << e);
    REQUIRE(e.empty());
    CHECK(c.telemetry.period_s == 2.5);
    CHECK(c.telemetry.order_mask == 0xDU);
    CHECK(c.telemetry.live);
    CHECK_FALSE(c.telemetry.cumulative);
    CHECK_FALSE(c.telemetry.model_params);
    CHECK(c.telemetry.max_frames_per_s == 40.0);
  }
  DaemonConfig off;
  REQUIRE(parse_config(std::string(kMinimal) + "[telemetry]\nperiod_s = 0\nwindows = cumulative\n", "t.ini", off).empty());
  CHECK(off.telemetry.period_s == 0.0);
  CHECK_FALSE(off.telemetry.live);
  CHECK(off.telemetry.cumulative);
}

TEST_CASE("telemetry config errors name the key", "[config]") {
  struct Case {
    const char* text;
    const char* must_contain;
  } cases[] = {
      {"[telemetry]\nperiod_s = 0.5\n", "[telemetry] period_s: must be 0 (off) or 1..86400 s"},
      {"[telemetry]\nperiod_s = -1\n", "[telemetry] period_s: must be 0 (off) or 1..86400 s"},
      {"[telemetry]\norders = 1,5\n", "[telemetry] orders: 5 is outside 1..4"},
      {"[telemetry]\norders = 2,2\n", "[telemetry] orders: order 2 given twice"},
      {"[telemetry]\norders = one\n", "[telemetry] orders: 'one' is not an integer"},
      {"[telemetry]\nwindows = sliding\n", "[telemetry] windows: 'sliding' is not one of live, cumulative, both"},
      {"[telemetry]\nmax_frames_per_s = 0\n", "[telemetry] max_frames_per_s: must be > 0"},
      {"[telemetry]\nmax_frames_per_s = 5000\n", "[telemetry] max_frames_per_s: must be <= 1000"},
      {"[telemetry]\nmodel_params = sometimes\n", "[telemetry] model_params: 'sometimes' is not a boolean"},
      {"[telemetry]\nperiod_s = 1 2\n", "[telemetry] period_s: expected one value, got 2"},
      {"[telemetry]\nperiod = 10\n", "[telemetry] period: unknown key"},
  };
  for (const Case& k : cases) {
    const std::string e = err_of(std::string(kMinimal) + k.text);
    INFO("input: " << k.text << "\nerror: " << e);
    CHECK(e.find(k.must_contain) != std::string::npos);
  }
}

TEST_CASE("a configuration without a reference model is rejected", "[config]") {
  CHECK(err_of("[sensor]\naxes = 1\n").find("[model] file: missing") != std::string::npos);
}

TEST_CASE("a missing configuration file is an error naming the path", "[config]") {
  DaemonConfig c;
  const std::string e = driftwatch::firmware::load_config("/nonexistent/driftwatch.ini", c);
  CHECK(e.find("/nonexistent/driftwatch.ini") != std::string::npos);
}

TEST_CASE("reference model quality: unresolved or stderr >= |value| is poorly constrained", "[config]") {
  using driftwatch::model::Component;
  const std::string json = R"({"params": {
      "arw": {"N": {"value": 1e-4, "stderr": 2e-6}},
      "rrw": {"K": {"value": 1e-7, "stderr": 3e-7}},
      "gm_rate": {"sigma": {"value": 2e-4, "stderr": 1e-5}, "beta": {"value": 0.5, "stderr": null, "unresolved": true}},
      "bias": {"a1": 1e-3}}})";
  driftwatch::model::Params p;
  driftwatch::firmware::ReferenceQuality q;
  const std::string e = driftwatch::firmware::parse_reference_model(json, "m.json", p, &q);
  INFO(e);
  REQUIRE(e.empty());
  auto weak = [&q](Component c, std::size_t k) { return q.poorly_constrained[static_cast<std::size_t>(c)][k]; };
  CHECK_FALSE(weak(Component::kArw, 0));
  CHECK(weak(Component::kRrw, 0));
  CHECK_FALSE(weak(Component::kGmRate, 0));
  CHECK(weak(Component::kGmRate, 1));
  CHECK_FALSE(weak(Component::kBias, 0));  // a plain number: no uncertainty given
  CHECK(p.get(Component::kArw) == 1e-4);
}

TEST_CASE("every period is range-checked before it becomes nanoseconds", "[config][periods]") {
  struct Case {
    const char* text;
    const char* must_contain;
  } cases[] = {
      {"[state]\nperiod_s = 1e10\n", "[state] period_s: must be 1..604800 s, got 1e10"},
      {"[health]\npublish_period_s = 1e300\n", "[health] publish_period_s: must be 0.001..3600 s, got 1e300"},
      {"[log]\nstatus_period_s = 1e300\n", "[log] status_period_s: must be 0.01..86400 s"},
      {"[health]\ntick_period_s = 1e300\n", "[health] tick_period_s: must be 0.001..10 s"},
      {"[health]\nsilent_timeout_s = 1e300\n", "[health] silent_timeout_s: must be <= 3600 s"},
      {"[telemetry]\nperiod_s = 1e300\n", "[telemetry] period_s: must be 0 (off) or 1..86400 s"},
      {"[can]\nrx_coalesce_s = 1e300\n", "[can] rx_coalesce_s: must be 0..0.02 s"},
      {"[state]\nperiod_s = 0\n", "[state] period_s: must be 1..604800 s"},
      {"[health]\npublish_period_s = nan\n", "[health] publish_period_s: 'nan' is not a finite decimal number"},
  };
  for (const Case& k : cases) {
    const std::string e = err_of(std::string(kMinimal) + k.text);
    INFO("input: " << k.text << "\nerror: " << e);
    CHECK(e.find(k.must_contain) != std::string::npos);
  }
  // The bounds themselves are accepted.
  CHECK(err_of(std::string(kMinimal) + "[state]\nperiod_s = 604800\n[health]\npublish_period_s = 3600\n").empty());
}

TEST_CASE("numbers are decimal: leading zeros are not octal, hexadecimal is refused, overflow is out of range", "[config][numbers]") {
  DaemonConfig c;
  REQUIRE(parse_config(std::string(kMinimal) + "[can]\nrcvbuf_bytes = 0100\nmonitor_address = 010\n", "t.ini", c).empty());
  CHECK(c.rcvbuf_bytes == 100);  // strtoll base 0 read 64
  CHECK(c.monitor_address == 10U);
  REQUIRE(parse_config(std::string(kMinimal) + "[sensor]\nrate_hz = 0100\n", "t.ini", c).empty());
  CHECK(c.rate_hz == 100.0);
  struct Case {
    const char* text;
    const char* must_contain;
  } cases[] = {
      {"[can]\nmonitor_address = 0x80\n", "[can] monitor_address: '0x80' is not a decimal integer"},
      {"[sensor]\nrate_hz = 0x1p10\n", "[sensor] rate_hz: '0x1p10' is not a finite decimal number"},
      {"[sensor]\nrate_hz = inf\n", "[sensor] rate_hz: 'inf' is not a finite decimal number"},
      {"[can]\nrcvbuf_bytes = 99999999999999999999999\n", "[can] rcvbuf_bytes: 99999999999999999999999 is outside 0..268435456"},
      {"[can]\nrcvbuf_bytes = 9223372036854775808\n", "is outside 0..268435456"},
      {"[can]\nrcvbuf_bytes = -9223372036854775809\n", "is outside 0..268435456"},
      {"[can]\nrcvbuf_bytes = 1e3\n", "[can] rcvbuf_bytes: '1e3' is not an integer"},
      {"[can]\nrcvbuf_bytes = -\n", "'-' is not an integer"},
      {"[sensor]\naxes = -1\n", "[sensor] axes: -1 is outside 1..3"},
  };
  for (const Case& k : cases) {
    const std::string e = err_of(std::string(kMinimal) + k.text);
    INFO("input: " << k.text << "\nerror: " << e);
    CHECK(e.find(k.must_contain) != std::string::npos);
  }
}

TEST_CASE("a UTF-8 byte-order mark at the start of the file is accepted", "[config]") {
  DaemonConfig c;
  const std::string e = parse_config("\xEF\xBB\xBF[sensor]\naxes = 2\n[model]\nfile = /tmp/m.json\n", "bom.ini", c);
  INFO(e);
  CHECK(e.empty());
  CHECK(c.axes == 2U);
  // Only at the start: elsewhere it is part of a key, and an unknown key.
  CHECK(err_of(std::string(kMinimal) + "[sensor]\n\xEF\xBB\xBF" "axes = 2\n").find("unknown key") != std::string::npos);
}
