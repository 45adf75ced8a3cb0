// The whole core monitor on the Cortex-M4, fed from a recorded stream: the golden frame stream of
// tests/cross/monitor_scenario.hpp (3 axes x 1 kHz with an ARW increase, a dropout, a forged frame, a duplicate
// and a bias step) written as a candump -L log and converted at build time into an array linked into the image
// (recorded_stream.hpp; the conversion reads the log with the host's candump parser). The image replays it as
// `driftwatch --replay` replays the log (the same tick grid, monitor/replay_ticks.hpp), every health, heartbeat
// and telemetry frame the monitor sends goes into a digest, and the digest must be the one recorded on x86-64
// (tests/cross/golden_monitor_digest.hpp), which the daemon's replay of the same log also sends
// (tests/daemon/test_replay.cpp): byte-identical output frames. All state is static: the monitor object and
// its caller-owned storage.
//
// Figures (under qemu-system-arm -icount shift=0, where the timer counts executed instructions): the state
// bytes for 3 axes, the instructions per sample of the whole pipeline (frame decoding, sequence policy,
// estimator, evaluations, ticks, telemetry; reading the recorded stream measured alone and subtracted),
// and the CPU share that means at 168 MHz for 3 axes x 1 kHz, at one instruction per cycle (flash wait
// states and the soft-float double routines' multi-cycle instructions make the real share higher).
#include <cstddef>
#include <cstdint>

#include "board.hpp"
#include "golden_monitor_digest.hpp"
#include "monitor/monitor.hpp"
#include "monitor/period.hpp"
#include "monitor/replay_ticks.hpp"
#include "monitor_scenario.hpp"
#include "recorded_stream.hpp"

namespace board = driftwatch::board;
namespace gm = driftwatch::golden_monitor;
namespace monitor = driftwatch::monitor;
namespace protocol = driftwatch::protocol;

namespace {

constexpr std::size_t kStorageCapacity = 20U * 1024U;
alignas(monitor::Monitor::kStorageAlign) unsigned char g_storage[kStorageCapacity];
monitor::Monitor g_monitor;
gm::Digest g_digest;
volatile std::uint32_t g_sink;  // keeps the stream-only run from being optimised away

// The recorded stream with its ticks: frame(f, t_ns) and tick(t_ns) in the order the daemon's replay calls them.
template <typename OnFrame, typename OnTick>
void replay(std::int64_t tick_period_ns, OnFrame&& frame, OnTick&& tick) {
  monitor::ReplayTicks ticks(tick_period_ns);
  driftwatch::recorded::for_each_frame(driftwatch::recorded::kStream, [&](const protocol::CanFrame& f, std::int64_t t_ns) {
    ticks.before_frame(t_ns, tick);
    frame(f, t_ns);
  });
  ticks.finish(tick);
}

void print_milli(board::Line& l, std::uint64_t milli) {
  l.dec(milli / 1000U).str(".");
  const std::uint64_t frac = milli % 1000U;
  l.dec(frac / 100U).dec((frac / 10U) % 10U);
}

}  // namespace

int main() {
  const monitor::Config c = gm::config();
  const driftwatch::model::Params ref = gm::reference();
  const std::size_t need = monitor::Monitor::storage_bytes(c, ref);
  board::Line().str("monitor on cortex-m4: recorded stream of ").dec(driftwatch::recorded::kStream.frames).str(" frames, ").dec(c.axes).str(" axes, storage ").dec(need).str(" B + monitor object ")
      .dec(sizeof(monitor::Monitor)).str(" B = ").dec(need + sizeof(monitor::Monitor)).str(" B of state\n").print();
  const monitor::InitResult r = g_monitor.init(c, ref, nullptr, g_storage, sizeof(g_storage), &gm::Digest::take, &g_digest);
  if (!r.ok()) {
    board::Line().str("monitor init FAILED: status ").dec(static_cast<unsigned>(r.status)).str("\n").print();
    return 1;
  }
  const std::uint32_t milli_per_tick = board::calibrate_milli();
  if (milli_per_tick == 0U) {
    board::write("no timer ticks: not under -icount, no figures\n");
    return 1;
  }
  // The golden run, timed; then reading the recorded stream alone.
  const std::int64_t tick_ns = monitor::period_ns(c.tick_period_s);
  const std::uint32_t t0 = board::ticks();
  replay(tick_ns, [](const protocol::CanFrame& f, std::int64_t t_ns) { g_monitor.on_frame(f, t_ns); },
         [](std::int64_t t_ns) { g_monitor.tick(t_ns); });
  const std::uint32_t t_monitor = board::ticks() - t0;
  const std::uint32_t t1 = board::ticks();
  replay(tick_ns, [](const protocol::CanFrame& f, std::int64_t) { g_sink = g_sink + f.data[0]; },
         [](std::int64_t t) { g_sink = g_sink + static_cast<std::uint32_t>(t); });
  const std::uint32_t t_generator = board::ticks() - t1;

  const bool match = g_digest.frames == gm::kGoldenFrames && g_digest.fnv == gm::kGoldenDigest;
  board::Line().str(match ? "  match  " : "  DIFFER ").dec(g_digest.frames).str(" frames, digest ").hex(g_digest.fnv)
      .str(", expected ").dec(gm::kGoldenFrames).str(" frames, digest ").hex(gm::kGoldenDigest).str("\n").print();
  const std::uint64_t samples = g_monitor.counters().samples;
  const std::uint64_t instr_milli = t_monitor > t_generator && samples > 0U
                                        ? static_cast<std::uint64_t>(t_monitor - t_generator) * milli_per_tick / samples
                                        : 0U;
  board::Line l;
  l.str("whole pipeline: ");
  print_milli(l, instr_milli);
  l.str(" instructions/sample over ").dec(samples).str(" samples (reading the stream alone ");
  print_milli(l, samples > 0U ? static_cast<std::uint64_t>(t_generator) * milli_per_tick / samples : 0U);
  l.str(")\n").print();
  // 3 axes x 1000 samples/s x instructions/sample / 168e6 cycles/s, in 1/1000 %.
  const std::uint64_t share_milli_pct = instr_milli * 3000U * 100U / 168'000'000U;
  board::Line l2;
  l2.str("CPU at 168 MHz, 3 axes x 1 kHz, 1 instruction/cycle: ");
  print_milli(l2, share_milli_pct);
  l2.str(" %\n").print();
  board::write(match ? "monitor golden: output frames match the host\n" : "monitor golden: FAILED\n");
  return match ? 0 : 1;
}
