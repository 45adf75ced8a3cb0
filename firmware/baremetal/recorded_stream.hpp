// A recorded frame stream linked into the image: a `candump -L` log converted at build time by
// stream_to_cpp (firmware/baremetal/host/, which reads the log with the host's hal::parse_candump_line) into
// a byte array, read here frame by frame. Freestanding (no heap, no library calls).
//
// Layout: kRecordBytes per frame, in log order.
//   bytes 0..1  little-endian u16: bits 0..13 the time since the previous frame in us (the first frame: since
//               start_us), bits 14..15 the frame's index into `ids` (at most kMaxIds identifiers per stream)
//   bytes 2..9  the 8 data bytes
// Every frame is a 29-bit data frame with 8 bytes (the sensor's frames); the converter refuses anything else,
// a step of kMaxStepUs or more between frames, or a log out of time order, naming the line.
// 10 bytes a frame: the golden stream (35 702 frames, 12 s of 3 axes x 1 kHz) takes 357 020 B of flash.
#pragma once

#include <cstddef>
#include <cstdint>

#include "protocol/can_frame.hpp"

namespace driftwatch::recorded {

inline constexpr std::size_t kRecordBytes = 10;
inline constexpr std::size_t kMaxIds = 4;
inline constexpr std::uint32_t kMaxStepUs = 1U << 14;

struct Stream {
  const std::uint8_t* records;
  std::size_t frames;
  std::uint64_t start_us;
  const std::uint32_t* ids;  // kMaxIds
};

// The stream in the image (the converter's generated source defines it).
extern const Stream kStream;

// Calls frame(f, t_ns) for every frame, in order; t_ns = start_us * 1000 + the steps, as the replay of the
// log computes it from the timestamps (sec * 1e9 + usec * 1000).
template <typename OnFrame>
void for_each_frame(const Stream& s, OnFrame&& frame) {
  std::uint64_t t_us = s.start_us;
  protocol::CanFrame f;
  f.extended = true;
  f.dlc = 8;
  for (std::size_t i = 0; i < s.frames; ++i) {
    const std::uint8_t* r = s.records + i * kRecordBytes;
    const auto head = static_cast<std::uint32_t>(r[0] | (static_cast<std::uint32_t>(r[1]) << 8));
    t_us += head & (kMaxStepUs - 1U);
    f.id = s.ids[head >> 14];
    for (std::size_t k = 0; k < 8; ++k) f.data[k] = r[2 + k];
    frame(static_cast<const protocol::CanFrame&>(f), static_cast<std::int64_t>(t_us * 1000U));
  }
}

}  // namespace driftwatch::recorded
