// The health output line: one digital output that says "healthy" only while the daemon runs and says so.
//
// Fail-safe wiring: "healthy" is the DRIVEN state (line active); an external
// pull resistor holds the line at "unhealthy" when the daemon is dead (line released) . A stuck daemon is
// covered two ways: systemd's WatchdogSec kills it (the line is released), and in `toggle` mode the line
// is a heartbeat, toggled on every health tick while healthy and held inactive otherwise, for an external
// retriggerable watchdog. The daemon's logic sees only this interface; tests use a fake.
#pragma once

#include <cstddef>

namespace driftwatch::hal {

class HealthLine {
 public:
  virtual ~HealthLine() = default;
  // Drives the line: active = healthy. false: the write failed (the backend says why in describe()).
  virtual bool set_active(bool active) = 0;
  // "gpiochip0 line 17 (active-high)", "none", or the reason it is unavailable.
  virtual const char* describe() const = 0;
  virtual bool available() const = 0;
};

// A line that is not there (no chip configured, or the chip/line was missing): writes succeed and do nothing.
class NullHealthLine final : public HealthLine {
 public:
  explicit NullHealthLine(const char* why = "no health line configured") : why_(why) {}
  bool set_active(bool) override { return true; }
  const char* describe() const override { return why_; }
  bool available() const override { return false; }

 private:
  const char* why_;
};

// How the daemon drives the line from its health state; pure logic, unit-tested with a fake line.
enum class HealthLineMode : unsigned char { kLevel = 0, kToggle = 1 };

class HealthLineDriver {
 public:
  HealthLineDriver(HealthLine& line, HealthLineMode mode) : line_(line), mode_(mode) {}
  // Called on every health tick with the overall verdict; returns the level written.
  bool tick(bool healthy) {
    bool level = false;
    if (healthy) level = mode_ == HealthLineMode::kLevel ? true : !last_;
    last_ = level;
    if (!line_.set_active(level)) ++write_failures_;
    return level;
  }
  // Before exit: drive unhealthy (then the backend releases the line to the external pull).
  void shutdown() {
    last_ = false;
    if (!line_.set_active(false)) ++write_failures_;
  }
  std::size_t write_failures() const { return write_failures_; }

 private:
  HealthLine& line_;
  HealthLineMode mode_;
  bool last_ = false;
  std::size_t write_failures_ = 0;
};

struct GpioLineConfig {
  const char* chip = nullptr;    // "gpiochip0", "/dev/gpiochip0", a label or a number (libgpiod lookup)
  const char* line = nullptr;    // a line name ("HEALTH") or an offset ("17")
  bool active_low = false;
  const char* consumer = "driftwatch";
};

// Opens the libgpiod 1.6 backend. Never throws. On failure (no libgpiod in this build, missing chip,
// unknown line, line busy) returns nullptr and writes one sentence naming the chip, the line and the
// error into `why` (so the daemon can say it and run on without the line).
// The returned object owns the chip; delete it to release the line.
HealthLine* open_gpio_health_line(const GpioLineConfig& config, char* why, std::size_t why_bytes);

}  // namespace driftwatch::hal
