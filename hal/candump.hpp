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
  // Kept by parse_candump_line() for parse_candump_repeats(), not part of the record's value: the last line's
  // "(SEC.USEC) " text with its values, and "IFACE XXXXXXXX#" of the identifiers met on that interface, so that a
  // line repeating them (most lines of a log) is read by compares. A caller that changes the record between two
  // parses resets it (`repeat = {}`).
  struct Repeat {
    static constexpr std::size_t kIfaceMax = 6;  // longer names are read by parse_candump_line() only
    static constexpr std::size_t kKeys = 16;     // by the low 4 bits of the identifier's 6th digit
    char time_text[20] = {};                     // "(" 10 digits "." 6 digits ") "; zeros: none
    std::uint64_t sec = 0;
    std::uint32_t usec = 0;
    std::size_t iface_len = 0;                   // 1..kIfaceMax: the keys' interface (record's `iface`); 0: none
    // Key k: bytes 6 - iface_len .. 15 are "IFACE XXXXXXXX#" (the bytes before it are zero and not compared:
    // `key_mask` clears them in the first 8 bytes read little-endian); all zeros: empty (never equal to a line).
    char key[kKeys][16] = {};
    std::uint32_t id_value[kKeys] = {};
    std::uint64_t key_mask = 0;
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

// A frame read by parse_candump_repeats() and its time (sec * 10^9 + usec * 1000; 10-digit seconds always fit).
struct CandumpFrame {
  std::uint64_t time_ns = 0;
  protocol::CanFrame frame;
};

// The lines from `p` on (in a buffer of lines ending at `end`) while each repeats the shape and the fields kept
// from the lines `rec` took before: "(SEC.USEC) IFACE XXXXXXXX#HHHHHHHHHHHHHHHH\n" with the seconds (10 digits)
// of the kept time, its interface and an identifier already met, one space each, 8 data bytes, the newline right
// after them. At most `max` of them: their frames into `out`, `p` moved past them, `rec` set as
// parse_candump_line() would have left it after the last; returns how many. It stops before the first other line,
// valid or not (the caller then splits it off and hands it to parse_candump_line(), which also words the errors),
// and before a line that does not end in the buffer. Per line a few compares and one 16-digit hex decode.
std::size_t parse_candump_repeats(const char*& p, const char* end, CandumpRecord& rec, CandumpFrame* out, std::size_t max);

}  // namespace driftwatch::hal
