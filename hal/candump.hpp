// can-utils `candump -L` / `candump -l` log lines: the text form of SocketCAN frames, read by the daemon's
// offline replay (firmware/replay.hpp) and written and read by the host tools (driftsim generate). No OS calls;
// it lives in hal/ because it is the frames-in / frames-out edge that both firmware/ and host-sim/ may use.
//
//   (0000001234.567890) vcan0 0CF02AE2#007D007D007D0005
// Written in the can-utils 2020.11 subset (10-digit seconds, 6-digit microseconds, 3-digit SFF or 8-digit EFF
// ID, data as hex). Read: also '.' separators in data, a trailing " T" / " R" (-x), the `_<len8_dlc>` suffix
// (DLC 9..15, ignored: data length 8), RTR `#R` / `#R<len>`. CAN FD (`##`), CAN XL and error frames are not
// protocol frames and are rejected with a reason, as are lines not starting with '(' (e.g. DROPCOUNT).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "protocol/can_frame.hpp"

namespace driftwatch::hal {

struct CandumpRecord {
  std::uint64_t sec = 0;
  std::uint32_t usec = 0;   // 0..999999
  std::string iface = "vcan0";
  protocol::CanFrame frame;
  bool rtr = false;
  // Kept by parse_candump_line() for the next line of the same log, not part of the record's value: the
  // seconds digits of the last line, the first bytes of "IFACE " with their mask and the last identifiers, so
  // that a line of the same second on the same interface with a known identifier (most lines of a log) skips
  // their parse and their search. A caller that changes `iface` between two parses resets it (`repeat = {}`).
  struct Repeat {
    char sec_digits[10] = {};
    std::uint64_t sec = ~std::uint64_t{0};  // ~0: none yet
    std::uint64_t iface_word = 0;           // "IFACE " little-endian, when it has at most 8 bytes
    std::uint64_t iface_mask = 0;           // 0: not kept (a longer name is compared with memcmp)
    // The last kIds distinct 29-bit identifiers' 8 hex digits (as read, either case) and their values.
    static constexpr std::size_t kIds = 4;
    std::uint64_t id_text[kIds] = {};
    std::uint32_t id_value[kIds] = {};
    std::size_t id_count = 0;  // slots filled
    std::size_t id_next = 0;   // the slot the next new identifier takes
  } repeat;
};

std::string format_candump(const CandumpRecord& r);
// The same line into `out` without allocating: its length, or 0 when it needs more than `capacity` bytes
// (kCandumpLineMax + iface.size() always suffice). No newline.
// At most 30 bytes of "(SEC.USEC) " (20-digit seconds) and 26 of " ID#DATA": 56 without the interface name.
inline constexpr std::size_t kCandumpLineMax = 56;
std::size_t format_candump(std::uint64_t sec, std::uint32_t usec, std::string_view iface, const protocol::CanFrame& f, bool rtr,
                           char* out, std::size_t capacity);
// A record from a time in ns (sec, usec truncated).
CandumpRecord candump_record(std::uint64_t time_ns, const std::string& iface, const protocol::CanFrame& f);

// true and `out` set, or false and `error` saying what is wrong and at which column (1-based).
bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& error);

}  // namespace driftwatch::hal
