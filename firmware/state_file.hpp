// The daemon's persisted state: the estimator state of every axis (Estimator::export_state bytes) plus the
// per-axis sample index, in one file with its own header, version and CRC-32:
//   offset 0   "DWSTATE\0"              8 bytes magic
//          8   u32 format version        (kStateVersion)
//         12   u32 section count          (one per axis)
//         16   u64 payload bytes          (everything after the 32-byte header)
//         24   u32 CRC-32 (IEEE 802.3, reflected, as zlib) of the payload
//         28   u32 reserved (0)
//   payload: per section  u32 axis, u32 reserved, i64 next sample index, u64 samples, u64 estimator bytes,
//                         then the estimator bytes
// All little-endian. Written to "<path>.tmp", fsync'ed, renamed over <path>, then the directory is fsync'ed,
// so a crash leaves either the old or the new file. A file that is short, long, of another version, or whose
// CRC does not match is rejected with a reason and never partly used; so is one whose fields are out of range
// (section i for axis i, next index -1 .. kMaxStateSamples, samples 0 .. kMaxStateSamples). The estimator
// bytes are checked field by field by their own configuration (sf::Estimator::check_state) at import.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace driftwatch::firmware {

inline constexpr std::uint32_t kStateVersion = 1;
// Largest sample index and sample count a state may carry: 2^53 (285 000 years at 1 kHz); a larger value is
// corruption, not history.
inline constexpr std::int64_t kMaxStateSamples = std::int64_t{1} << 53;

struct AxisState {
  std::uint32_t axis = 0;
  std::int64_t next_index = -1;   // sample index expected next (-1: none seen)
  std::uint64_t samples = 0;      // samples pushed into the estimator so far
  std::vector<unsigned char> estimator;  // Estimator::export_state bytes
};

std::uint32_t crc32_ieee(const unsigned char* data, std::size_t n, std::uint32_t crc = 0);

// Serialises (no I/O; used by the writer and the fuzz target).
std::vector<unsigned char> encode_state(const std::vector<AxisState>& axes);
// "" on success; else the reason ("truncated: 100 of 4160 bytes", "CRC mismatch", ...).
std::string decode_state(const unsigned char* data, std::size_t n, std::vector<AxisState>& out);

// Whether `path` may receive the state: "" when it does not exist, is empty, or is a regular file starting with
// the state magic; else the reason (a FIFO, device, directory, symbolic link or socket; a regular file of
// something else, which is never overwritten). The daemon checks it at start-up and write_state_file() at every
// write.
std::string check_state_target(const std::string& path);
// check_state_target + write + fsync + close + rename + fsync(dir). "" on success, else what failed and errno
// text. The temporary "<path>.tmp" must be a regular file or absent (a symbolic link or FIFO there is refused).
std::string write_state_file(const std::string& path, const std::vector<AxisState>& axes);
// "" on success; a missing file gives "absent" in `missing` = true and "" (nothing to resume). Only a regular
// file (not through a symbolic link) of at most 2 GiB is read; opening never blocks.
std::string read_state_file(const std::string& path, std::vector<AxisState>& out, bool& missing);

}  // namespace driftwatch::firmware
