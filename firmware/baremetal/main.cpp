// Bare-metal example: three gyro axes streamed through the fixed-point structure-function estimator, all
// state in static storage (no heap, no exceptions, no OS). It prints the state bytes per axis and, when
// run under `qemu-system-arm -M mps2-an386 -icount shift=0`, the executed instructions per sample.
//
// The deployed configuration (per axis): rate-count input, orders N = 1..4, octave ladder m = 1 .. 2^24
// (tau up to 4.7 h at 1 kHz), bounded overlap P = 16 (about 16 KiB per axis; the exact figure is printed).
//
// Instruction counting: with -icount shift=0 QEMU advances virtual time by exactly 1 ns per executed guest
// instruction, and the MPS2 timer counts that virtual time. A calibration loop of a known instruction count
// converts ticks to instructions (40 per tick at the 25 MHz timer clock); a second loop that does
// everything but push() gives the loop overhead, which is subtracted. Without -icount the figures are
// host-speed dependent and meaningless (the image says so).
#include <cstddef>
#include <cstdint>

#include "board.hpp"
#include "sf/estimator.hpp"
#include "sf/tau_ladder.hpp"

namespace sf = driftwatch::sf;
namespace board = driftwatch::board;

namespace {

constexpr std::size_t kAxes = 3;
constexpr std::uint32_t kMMax = std::uint32_t{1} << 24U;
constexpr std::size_t kLevels = sf::octave_count(kMMax);
constexpr std::size_t kStateCapacity = 20U * 1024U;  // per axis; init() refuses a configuration that needs more
constexpr std::uint32_t kStreamSamples = 20000;       // per axis, in the demonstration run

alignas(sf::Estimator::kStorageAlign) unsigned char g_state[kAxes][kStateCapacity];
sf::Estimator g_axis[kAxes];
std::uint32_t g_m[kLevels];

// Measurement: one estimator at a time, its own storage (the live-window variant needs more than 16 KiB).
constexpr std::size_t kBenchCapacity = 32U * 1024U;
alignas(sf::Estimator::kStorageAlign) unsigned char g_bench_state[kBenchCapacity];
constexpr std::uint32_t kBatch = 4096;  // pre-generated samples, replayed
std::int16_t g_batch[kBatch];

// A synthetic 16-bit MEMS rate output: bias + white noise + a slow random walk (xorshift32).
struct GyroModel {
  std::uint32_t s;
  std::int32_t bias;
  std::int32_t walk = 0;
  std::uint32_t next_u32() {
    s ^= s << 13U;
    s ^= s >> 17U;
    s ^= s << 5U;
    return s;
  }
  std::int16_t next() {
    walk += static_cast<std::int32_t>(next_u32() % 3U) - 1;
    const std::int32_t noise = static_cast<std::int32_t>(next_u32() % 4001U) - 2000;
    std::int32_t v = bias + walk / 64 + noise;
    if (v > 32767) v = 32767;
    if (v < -32768) v = -32768;
    return static_cast<std::int16_t>(v);
  }
};

sf::Config deployed_config(std::uint32_t m_max, std::uint32_t overlap_p, std::uint32_t live_points) {
  sf::Config c;
  c.kind = sf::InputKind::kRateCounts;
  c.max_order = sf::kMaxOrder;
  c.m_count = sf::octave_ladder(m_max, g_m, kLevels);
  c.m_list = g_m;
  c.overlap_p = overlap_p;
  c.live_window_points = live_points;
  return c;
}

__attribute__((noinline)) void push_none(sf::Estimator&, std::int64_t) { __asm volatile("" ::: "memory"); }
__attribute__((noinline)) void push_one(sf::Estimator& e, std::int64_t v) { e.push(v); }

// Ticks for `batches` replays of g_batch through f.
std::uint32_t run_batches(sf::Estimator& e, void (*f)(sf::Estimator&, std::int64_t), std::uint32_t batches) {
  const std::uint32_t t0 = board::ticks();
  for (std::uint32_t b = 0; b < batches; ++b) {
    for (std::uint32_t i = 0; i < kBatch; ++i) f(e, g_batch[i]);
  }
  return board::ticks() - t0;
}

// Mean instructions per push() in steady state; false if the configuration does not fit.
bool measure(const char* name, const sf::Config& c, std::uint32_t milli_per_tick) {
  sf::Estimator e;
  const std::size_t bytes = sf::Estimator::state_bytes(c);
  if (e.init(c, g_bench_state, sizeof(g_bench_state)) != sf::ConfigStatus::kOk) {
    board::Line().str("measure ").str(name).str(": configuration does not fit\n").print();
    return false;
  }
  // Warm-up: 2^16 samples fill every ring with m <= 2^14; the levels not yet warm take a point at most
  // every 2^11 samples, so they change the steady-state mean by well under 0.1 %.
  run_batches(e, push_one, 16);
  constexpr std::uint32_t kMeasureBatches = 4;  // 16384 samples
  const std::uint32_t t_push = run_batches(e, push_one, kMeasureBatches);
  const std::uint32_t t_none = run_batches(e, push_none, kMeasureBatches);
  const std::uint64_t samples = std::uint64_t{kMeasureBatches} * kBatch;
  const std::uint64_t push_milli = (static_cast<std::uint64_t>(t_push - t_none) * milli_per_tick) / samples;
  const std::uint64_t loop_milli = (static_cast<std::uint64_t>(t_none) * milli_per_tick) / samples;
  board::Line()
      .str("per-sample ")
      .str(name)
      .str(": levels ")
      .dec(c.m_count)
      .str(", state ")
      .dec(bytes)
      .str(" B, push() ")
      .dec(push_milli / 1000U)
      .str(".")
      .dec((push_milli % 1000U) / 100U)
      .str(" instructions/sample (loop and empty call ")
      .dec(loop_milli / 1000U)
      .str(".")
      .dec((loop_milli % 1000U) / 100U)
      .str(")\n")
      .print();
  return true;
}

// The same on push_block(): a controller that buffers `block` samples (block ms at 1 kHz) and hands them over
// at once. The int16 -> int64 copy into the block buffer is measured separately and subtracted.
constexpr std::uint32_t kMaxBlock = 256;
std::int64_t g_block[kMaxBlock];

std::uint32_t run_blocks(sf::Estimator& e, std::uint32_t batches, std::uint32_t block, bool push) {
  const std::uint32_t t0 = board::ticks();
  for (std::uint32_t b = 0; b < batches; ++b) {
    for (std::uint32_t i = 0; i < kBatch; i += block) {
      for (std::uint32_t k = 0; k < block; ++k) g_block[k] = g_batch[i + k];
      if (push) {
        e.push_block(g_block, block);
      } else {
        __asm volatile("" ::: "memory");
      }
    }
  }
  return board::ticks() - t0;
}

bool measure_block(const char* name, const sf::Config& c, std::uint32_t block, std::uint32_t milli_per_tick) {
  sf::Estimator e;
  if (block == 0U || block > kMaxBlock || kBatch % block != 0U ||
      e.init(c, g_bench_state, sizeof(g_bench_state)) != sf::ConfigStatus::kOk) {
    board::Line().str("measure ").str(name).str(": configuration does not fit\n").print();
    return false;
  }
  run_blocks(e, 16, block, true);  // warm-up, as in measure()
  constexpr std::uint32_t kMeasureBatches = 4;
  const std::uint32_t t_push = run_blocks(e, kMeasureBatches, block, true);
  const std::uint32_t t_copy = run_blocks(e, kMeasureBatches, block, false);
  const std::uint64_t samples = std::uint64_t{kMeasureBatches} * kBatch;
  const std::uint64_t milli = (static_cast<std::uint64_t>(t_push - t_copy) * milli_per_tick) / samples;
  board::Line()
      .str("per-sample ")
      .str(name)
      .str(": push_block(")
      .dec(block)
      .str(") ")
      .dec(milli / 1000U)
      .str(".")
      .dec((milli % 1000U) / 100U)
      .str(" instructions/sample\n")
      .print();
  return true;
}

}  // namespace

int main() {
  // The deployment: three axes, static storage, one configuration.
  const sf::Config c = deployed_config(kMMax, 16, 0);
  const std::size_t bytes = sf::Estimator::state_bytes(c);
  for (sf::Estimator& axis : g_axis) {
    const sf::ConfigStatus st = axis.init(c, g_state[&axis - g_axis], kStateCapacity);
    if (st != sf::ConfigStatus::kOk) {
      board::Line().str("init failed: ").str(sf::to_string(st)).str("\n").print();
      return 1;
    }
  }
  board::Line().str("state bytes per axis: ").dec(bytes).str(" (capacity ").dec(kStateCapacity).str(")\n").print();
  board::Line().str("levels ").dec(c.m_count).str(", orders 1..").dec(c.max_order).str(", overlap P 16\n").print();

  GyroModel gyro[kAxes] = {{0x12345678U, 120}, {0x9ABCDEF1U, -45}, {0x0F1E2D3CU, 7}};
  for (std::uint32_t i = 0; i < kStreamSamples; ++i) {
    for (std::size_t a = 0; a < kAxes; ++a) g_axis[a].push(gyro[a].next());
  }
  for (std::size_t a = 0; a < kAxes; ++a) {
    const sf::RawEstimate e = g_axis[a].cumulative(1, 2);  // N = 2, m = 2
    board::Line()
        .str("axis ")
        .dec(a)
        .str(": points ")
        .dec(g_axis[a].counters().points)
        .str(", N=2 m=2 count ")
        .dec(e.count)
        .str(" sumsq ")
        .hex(e.sumsq.hi)
        .str(":")
        .hex(e.sumsq.lo)
        .str(" counts^2\n")
        .print();
    if (e.count == 0U || e.overflowed) return 1;
  }

  // Per-sample cost on this core.
  for (std::int16_t& v : g_batch) v = gyro[0].next();
  const std::uint32_t milli = board::calibrate_milli();
  board::Line().str("calibration: ").dec(milli / 1000U).str(".").dec((milli % 1000U) / 100U)
      .str(" instructions per timer tick (40.0 expected under -icount shift=0)\n").print();
  bool ok = measure("deployed (m to 2^24, P=16)", c, milli);
  ok = measure("deployed + live window 2^16", deployed_config(kMMax, 16, 1U << 16U), milli) && ok;
  ok = measure("full overlap (m to 2^8, P=0)", deployed_config(1U << 8U, 0, 0), milli) && ok;
  ok = measure_block("deployed (m to 2^24, P=16)", c, 64, milli) && ok;
  ok = measure_block("deployed (m to 2^24, P=16)", c, 256, milli) && ok;
  board::write(ok ? "baremetal example: ok\n" : "baremetal example: FAILED\n");
  return ok ? 0 : 1;
}
