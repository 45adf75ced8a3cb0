// The core monitor on a fixed frame stream (monitor_scenario.hpp) sends exactly the frames recorded in
// golden_monitor_digest.hpp, here and (firmware/baremetal/monitor_cm4.cpp) on the Cortex-M4; and the stream
// does what it is meant to exercise.
#include <catch2/catch.hpp>

#include <cstdio>
#include <vector>

#include "golden_monitor_digest.hpp"
#include "monitor_scenario.hpp"

using namespace driftwatch;
namespace gm = driftwatch::golden_monitor;

TEST_CASE("the monitor's output frames for the golden stream match the recorded digest", "[cross][monitor]") {
  const monitor::Config c = gm::config();
  const model::Params ref = gm::reference();
  const std::size_t bytes = monitor::Monitor::storage_bytes(c, ref);
  REQUIRE(bytes > 0U);
  struct alignas(64) Block {
    unsigned char b[64];
  };
  std::vector<Block> storage(bytes / sizeof(Block) + 1U);
  monitor::Monitor m;
  gm::Digest d;
  REQUIRE(m.init(c, ref, nullptr, storage.data(), storage.size() * sizeof(Block), &gm::Digest::take, &d).ok());
  gm::feed(m);
  std::printf("golden monitor: %llu frames, digest 0x%016llx (state %zu + %zu bytes)\n", static_cast<unsigned long long>(d.frames),
              static_cast<unsigned long long>(d.fnv), bytes, sizeof(monitor::Monitor));
  // What the stream exercises (independent of the digest): the outlier, the gap, the duplicate, reports.
  const monitor::Counters& n = m.counters();
  CHECK(n.outliers == 1U);
  CHECK(n.gaps == 1U);
  CHECK(n.missing == gm::kDropout);
  CHECK(n.duplicates == 1U);
  CHECK(n.reports == 6U);
  CHECK(n.samples == 3U * gm::kSamples - gm::kDropout);
  CHECK(n.health_frames > 3U * 110U);  // 10 Hz per axis over 12 s, plus changes
  // The faults raise what they should by the end of the stream.
  CHECK(m.flags(0).level[static_cast<std::size_t>(health::Flag::kArw)] != health::Level::kNominal);
  CHECK(m.flags(2).level[static_cast<std::size_t>(health::Flag::kBiasRange)] != health::Level::kNominal);
  CHECK(d.frames == gm::kGoldenFrames);
  CHECK(d.fnv == gm::kGoldenDigest);
}
