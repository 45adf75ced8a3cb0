// A fixed frame stream through the whole core monitor (core/monitor/monitor.hpp) and a digest of every frame
// it sends, so that the host build and the Cortex-M4 image (firmware/baremetal/monitor_cm4.cpp) can prove that
// they send byte-identical health, heartbeat and telemetry frames for the same input.
//
// The stream: 3 axes x 1 kHz native rate frames (PGN 0xFF10 + axis, CRC-8) for kSamples samples per axis,
// sample i of axis a stamped i ms + 10 a us, a wall-clock tick every 50 ms on its own grid; seeded white rate
// noise (splitmix64, sum of four uniforms: integers only, so both targets generate the same bytes) on a bias,
// with the faults an operator must see:
//   x: the white noise x3 from sample kArwStep (arw), and one forged frame with a far sequence (an outlier)
//   y: kDropout samples missing from kDropStart (a confirmed gap: frames_lost), one duplicate frame
//   z: a bias step of kBiasStepCounts from kBiasStep (bias_range)
// The monitor's configuration fits the M4's 128 KiB RAM with its 3 axes (bounded overlap, a short ladder).
// The digest is FNV-1a 64 over each sent frame's id (4 bytes, little-endian), dlc and data bytes, in send
// order. Freestanding: no heap, no library calls in the generator; the monitor's own doubles are IEEE
// binary64 on both targets (soft-float on the M4).
#pragma once

#include <cstddef>
#include <cstdint>

#include "golden_scenario.hpp"
#include "monitor/monitor.hpp"
#include "protocol/native.hpp"

namespace driftwatch::golden_monitor {

inline constexpr unsigned kAxes = 3;
inline constexpr std::uint32_t kSamples = 12000;  // per axis: 12 s at 1 kHz
inline constexpr std::int64_t kTickNs = 50'000'000;
inline constexpr std::uint32_t kArwStep = 5000;
inline constexpr std::uint32_t kOutlierAt = 3000;
inline constexpr std::uint32_t kDropStart = 4000;
inline constexpr std::uint32_t kDropout = 300;
inline constexpr std::uint32_t kDuplicateAt = 2000;
inline constexpr std::uint32_t kBiasStep = 8000;
inline constexpr std::int32_t kBiasStepCounts = 20000;  // 0.02 rad/s at 1e-6 rad/s per count

inline monitor::Config config() {
  monitor::Config c;
  c.axes = kAxes;
  c.rate_hz = 1000.0;
  c.rate_lsb_rad_s = 1e-6;
  c.max_m = 512;
  c.overlap_p = 16;
  c.live_window_points = 2048;
  c.arw_m = 4;
  c.bias_instability_m = 64;
  c.rrw_m = 256;
  c.ramp_m = 256;
  c.bias_m = 1;
  c.monitor.block_samples = 500;
  c.telemetry.period_s = 2.0;
  c.telemetry.max_frames_per_s = 200.0;
  return c;
}

// White rate noise of N = 1e-4 rad/sqrt(s) (3.2e-3 rad/s per sample at 1 kHz) on a bias of 1e-3 rad/s.
inline model::Params reference() {
  model::Params p;
  p.set(model::Component::kBias, 1e-3);
  p.set(model::Component::kArw, 1e-4);
  return p;
}

struct Digest {
  std::uint64_t fnv = 0xCBF29CE484222325ULL;
  std::uint64_t frames = 0;
  void add(std::uint8_t b) {
    fnv ^= b;
    fnv *= 0x100000001B3ULL;
  }
  static void take(void* self, const protocol::CanFrame& f) {
    auto* d = static_cast<Digest*>(self);
    for (unsigned k = 0; k < 4; ++k) d->add(static_cast<std::uint8_t>(f.id >> (8U * k)));
    d->add(f.dlc);
    for (unsigned k = 0; k < f.dlc && k < 8U; ++k) d->add(f.data[k]);
    ++d->frames;
  }
};

// The frames of the stream in time order, and the ticks between them.
class Stream {
 public:
  // Calls frame(f, t_ns) for every frame and tick(t_ns) for every tick, in time order (a tick before the
  // frames stamped at or after it; one more after the last frame).
  template <typename OnFrame, typename OnTick>
  void run(OnFrame&& frame, OnTick&& tick) {
    golden::SplitMix64 rng{0x5EEDF00DULL};
    std::uint32_t seq[kAxes] = {0, 0, 0};
    std::int64_t next_tick = 0;
    for (std::uint32_t i = 0; i < kSamples; ++i) {
      for (unsigned ax = 0; ax < kAxes; ++ax) {
        const std::int64_t t = static_cast<std::int64_t>(i) * 1'000'000 + static_cast<std::int64_t>(ax) * 10'000;
        while (next_tick <= t) {
          tick(next_tick);
          next_tick += kTickNs;
        }
        std::int64_t noise = 0;
        for (int k = 0; k < 4; ++k) noise += rng.symmetric(2048);
        noise = noise * 4 / 3;  // sigma ~3 150 counts
        if (ax == 0 && i >= kArwStep) noise *= 3;
        std::int64_t counts = 1000 + noise;
        if (ax == 2 && i >= kBiasStep) counts += kBiasStepCounts;
        if (ax == 1 && i >= kDropStart && i < kDropStart + kDropout) {
          ++seq[ax];  // the sample is lost on the bus: no frame
          continue;
        }
        protocol::CanFrame f;
        if (ax == 0 && i == kOutlierAt) {
          // A forged frame whose sequence lands 100 000 ahead: held, then dropped as an outlier.
          if (encode(ax, static_cast<std::int32_t>(counts), seq[ax] + 100000U, f)) frame(f, t);
        }
        if (!encode(ax, static_cast<std::int32_t>(counts), seq[ax], f)) continue;
        frame(f, t);
        if (ax == 1 && i == kDuplicateAt) frame(f, t);
        ++seq[ax];
      }
    }
    tick(next_tick);
  }

 private:
  static bool encode(unsigned axis, std::int32_t counts, std::uint32_t sequence, protocol::CanFrame& f) {
    protocol::NativeSample s;
    s.axis = static_cast<std::uint8_t>(axis);
    s.rate_counts = counts;
    s.sequence = sequence & protocol::kSequenceMask;
    return protocol::encode(s, f) == protocol::EncodeStatus::kOk;
  }
};

// Runs the stream through `m` (initialised with config() and reference(), its sink a Digest).
inline void feed(monitor::Monitor& m) {
  Stream().run([&m](const protocol::CanFrame& f, std::int64_t t) { m.on_frame(f, t); }, [&m](std::int64_t t) { m.tick(t); });
}

}  // namespace driftwatch::golden_monitor
