// core/monitor without the daemon: it runs in the caller's storage (storage_bytes() is the exact need), sends
// through a function pointer and its context, and refuses what it cannot hold before touching anything.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "monitor/monitor.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"

using namespace driftwatch;

namespace {

monitor::Config small_config() {
  monitor::Config c;
  c.axes = 2;
  c.max_m = 256;
  c.live_window_points = 1024;
  c.arw_m = 4;
  c.bias_instability_m = 32;
  c.rrw_m = 128;
  c.ramp_m = 128;
  c.monitor.block_samples = 200;
  return c;
}

model::Params white_model() {
  model::Params p;
  p.set(model::Component::kArw, 1e-4);
  return p;
}

struct Sink {
  std::vector<protocol::CanFrame> frames;
  static void take(void* self, const protocol::CanFrame& f) { static_cast<Sink*>(self)->frames.push_back(f); }
};

// Storage the test owns, aligned like the monitor wants, with `offset` bytes skipped at its start.
struct Storage {
  explicit Storage(std::size_t bytes) : words(bytes / 64U + 2U) {}
  unsigned char* at(std::size_t offset) { return reinterpret_cast<unsigned char*>(words.data()) + offset; }
  struct alignas(64) Word {
    unsigned char b[64];
  };
  std::vector<Word> words;
};

}  // namespace

TEST_CASE("storage_bytes() is exactly what init() needs: one byte less or a misaligned buffer is refused", "[monitor][core]") {
  const monitor::Config c = small_config();
  const model::Params ref = white_model();
  const std::size_t need = monitor::Monitor::storage_bytes(c, ref);
  REQUIRE(need > 0U);
  Storage st(need + 64U);
  {
    monitor::Monitor m;
    Sink sink;
    const monitor::InitResult r = m.init(c, ref, nullptr, st.at(0), need - 1U, &Sink::take, &sink);
    CHECK(r.status == monitor::InitStatus::kStorage);
    CHECK(r.report_frames == need);
    CHECK(m.axes() == 0U);
    m.tick(50'000'000);  // a refused monitor publishes nothing
    CHECK(sink.frames.empty());
  }
  {
    monitor::Monitor m;
    const monitor::InitResult r = m.init(c, ref, nullptr, st.at(8), need, nullptr, nullptr);
    CHECK(r.status == monitor::InitStatus::kStorage);
  }
  monitor::Monitor m;
  Sink sink;
  REQUIRE(m.init(c, ref, nullptr, st.at(0), need, &Sink::take, &sink).ok());
  CHECK(m.axes() == 2U);
  // Frames in: one sample per axis; frames out only from tick(), through the sink with its context.
  for (std::uint8_t ax = 0; ax < 2; ++ax) {
    protocol::NativeSample s;
    s.axis = ax;
    s.rate_counts = 5;
    protocol::CanFrame f;
    REQUIRE(protocol::encode(s, f) == protocol::EncodeStatus::kOk);
    m.on_frame(f, 1'000'000);
  }
  CHECK(sink.frames.empty());
  m.tick(50'000'000);
  // The first tick: one health frame per axis, then the heartbeat.
  REQUIRE(sink.frames.size() == 3U);
  CHECK(protocol::identify(sink.frames[0]) == protocol::MessageKind::kHealth);
  CHECK(protocol::identify(sink.frames[1]) == protocol::MessageKind::kHealth);
  CHECK(protocol::identify(sink.frames[2]) == protocol::MessageKind::kHeartbeat);
  CHECK(m.counters().samples == 2U);
  // init() is once per object: a second one is refused and leaves the running monitor as it was.
  CHECK(m.init(c, ref, nullptr, st.at(0), need, &Sink::take, &sink).status == monitor::InitStatus::kAlreadyInitialised);
  CHECK(m.axes() == 2U);
  CHECK(m.counters().samples == 2U);
}

TEST_CASE("an axis count outside 1..3 is refused at init, before any axis is touched", "[monitor][core]") {
  const model::Params ref = white_model();
  for (const unsigned axes : {0U, 4U, 200U}) {
    CAPTURE(axes);
    monitor::Config c = small_config();
    c.axes = axes;
    CHECK(monitor::Monitor::storage_bytes(c, ref) == 0U);
    Storage st(1U << 20);
    monitor::Monitor m;
    const monitor::InitResult r = m.init(c, ref, nullptr, st.at(0), 1U << 20, nullptr, nullptr);
    CHECK(r.status == monitor::InitStatus::kAxes);
    CHECK(m.axes() == 0U);
  }
}
