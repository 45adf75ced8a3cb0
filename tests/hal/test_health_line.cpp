// hal/health_line: the GPIO line driver against an in-memory line, and the libgpiod backend's error path.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "health_line.hpp"

namespace {

struct FakeLine final : driftwatch::hal::HealthLine {
  std::vector<bool> writes;
  bool fail = false;
  bool set_active(bool a) override {
    writes.push_back(a);
    return !fail;
  }
  const char* describe() const override { return "fake"; }
  bool available() const override { return true; }
};

}  // namespace

TEST_CASE("health line driver: level mode holds, toggle mode beats only while healthy", "[health][gpio]") {
  FakeLine line;
  driftwatch::hal::HealthLineDriver level(line, driftwatch::hal::HealthLineMode::kLevel);
  level.tick(true);
  level.tick(true);
  level.tick(false);
  level.shutdown();
  CHECK(line.writes == std::vector<bool>{true, true, false, false});

  FakeLine beat;
  driftwatch::hal::HealthLineDriver toggle(beat, driftwatch::hal::HealthLineMode::kToggle);
  for (int i = 0; i < 4; ++i) toggle.tick(true);
  toggle.tick(false);
  toggle.tick(false);
  toggle.tick(true);
  CHECK(beat.writes == std::vector<bool>{true, false, true, false, false, false, true});
  beat.fail = true;
  toggle.tick(true);
  CHECK(toggle.write_failures() == 1U);
}

TEST_CASE("real GPIO backend reports a missing chip and returns no line", "[health][gpio]") {
  char why[160] = {};
  driftwatch::hal::GpioLineConfig c;
  c.chip = "driftwatch-no-such-chip";
  c.line = "HEALTH";
  driftwatch::hal::HealthLine* l = driftwatch::hal::open_gpio_health_line(c, why, sizeof(why));
  CHECK(l == nullptr);
  INFO(why);
  CHECK(std::string(why).find("driftwatch-no-such-chip") != std::string::npos);
  delete l;
}
