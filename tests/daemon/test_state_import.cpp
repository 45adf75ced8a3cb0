// The monitor's import of persisted state: the estimator bytes are checked field by field
// (sf::Estimator::check_state) and a refusal names the broken invariant; nothing is taken.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "monitor.hpp"
#include "protocol/native.hpp"

using namespace driftwatch;

namespace {
firmware::DaemonConfig import_config() {
  firmware::DaemonConfig c;
  c.axes = 2;
  c.model_file = "(in memory)";
  c.max_m = 256;
  c.live_window_points = 1024;
  c.bias_instability_m = 64;
  c.rrw_m = 256;
  c.ramp_m = 256;
  return c;
}
model::Params model_of() {
  model::Params p;
  p.set(model::Component::kArw, 1e-4);
  return p;
}
void feed(firmware::Monitor& m, unsigned axes, std::uint32_t n) {
  for (std::uint32_t i = 0; i < n; ++i) {
    for (unsigned ax = 0; ax < axes; ++ax) {
      protocol::NativeSample s;
      s.axis = static_cast<std::uint8_t>(ax);
      s.rate_counts = static_cast<std::int32_t>((i * 7919U + ax * 13U) % 2001U) - 1000;
      s.sequence = i;
      protocol::CanFrame f;
      REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
      m.on_frame(f, static_cast<std::int64_t>(i) * 1'000'000);
    }
  }
}
}  // namespace

TEST_CASE("a persisted estimator with an angle point past the fast path's bound is refused, nothing taken", "[monitor][state]") {
  firmware::Monitor src;
  REQUIRE(src.init(import_config(), model_of(), nullptr).empty());
  feed(src, 2, 3000);
  std::vector<firmware::AxisState> st = src.export_state();
  REQUIRE(st.size() == 2U);
  // One history point of axis 1 set to 2^60; the estimator's header still says no point reached 2^58 (a state
  // file's CRC is recomputed by whoever wrote it). The history is the tail of the estimator bytes
  // (estimator.hpp, "State bytes"): its last slot.
  std::vector<unsigned char>& e = st[1].estimator;
  const std::int64_t huge = std::int64_t{1} << 60;
  std::memcpy(e.data() + e.size() - 8U, &huge, 8);
  firmware::Monitor dst;
  REQUIRE(dst.init(import_config(), model_of(), nullptr).empty());
  feed(dst, 2, 10);
  const std::string why = dst.import_state(st);
  INFO(why);
  CHECK(why.find("estimator state of axis 1") != std::string::npos);
  CHECK(why.find("2^58") != std::string::npos);
  CHECK(dst.axis_samples(0) == 10U);  // axis 0's valid state was not taken either
  CHECK(dst.axis_next_index(0) == 10);
  // The unchanged state is taken.
  CHECK(dst.import_state(src.export_state()).empty());
  CHECK(dst.axis_samples(1) == 3000U);
}
