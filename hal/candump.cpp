#include "candump.hpp"

#include <algorithm>
#include <cstdio>

namespace driftwatch::hal {

namespace {

// A table: replaying a log parses ~60 hex digits a frame, and the branchy form was a third of the parse.
struct HexTable {
  signed char v[256];
};
constexpr HexTable make_hex_table() {
  HexTable t{};
  for (int c = 0; c < 256; ++c) {
    t.v[c] = -1;
    if (c >= '0' && c <= '9') t.v[c] = static_cast<signed char>(c - '0');
    if (c >= 'A' && c <= 'F') t.v[c] = static_cast<signed char>(c - 'A' + 10);
    if (c >= 'a' && c <= 'f') t.v[c] = static_cast<signed char>(c - 'a' + 10);
  }
  return t;
}
constexpr HexTable kHexValue = make_hex_table();

int hex_value(char c) { return kHexValue.v[static_cast<unsigned char>(c)]; }

// The fields a line sets besides the interface (kept as a view into the line until the line is accepted).
struct Parsed {
  std::uint64_t sec = 0;
  std::uint32_t usec = 0;
  protocol::CanFrame frame;
  bool rtr = false;
};

bool fail(std::string& error, std::size_t pos, const std::string& what) {
  error = "candump line, column " + std::to_string(pos + 1) + ": " + what;
  return false;
}

}  // namespace

std::string format_candump(const CandumpRecord& r) {
  char head[64];
  std::snprintf(head, sizeof head, "(%010llu.%06u) ", static_cast<unsigned long long>(r.sec),
                static_cast<unsigned>(r.usec % 1000000u));
  std::string out = head;
  out += r.iface;
  out += ' ';
  char id[16];
  if (r.frame.extended) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(r.frame.id & protocol::kEffMask));
  } else {
    std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(r.frame.id & protocol::kSffMask));
  }
  out += id;
  out += '#';
  static const char kHex[] = "0123456789ABCDEF";
  const unsigned len = std::min<unsigned>(r.frame.dlc, 8u);
  if (r.rtr) {
    out += 'R';
    if (len > 0) out += kHex[len];
    return out;
  }
  for (unsigned i = 0; i < len; ++i) {
    out += kHex[r.frame.data[i] >> 4];
    out += kHex[r.frame.data[i] & 0xF];
  }
  return out;
}

CandumpRecord candump_record(std::uint64_t time_ns, const std::string& iface, const protocol::CanFrame& f) {
  CandumpRecord r;
  r.sec = time_ns / 1000000000ull;
  r.usec = static_cast<std::uint32_t>((time_ns % 1000000000ull) / 1000ull);
  r.iface = iface;
  r.frame = f;
  return r;
}

bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& error) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  std::size_t p = 0;
  const std::size_t n = line.size();
  if (n == 0 || line[0] != '(') return fail(error, 0, "expected '(' (not a frame line)");
  ++p;
  Parsed r;
  std::size_t digits = 0;
  std::uint64_t sec = 0;
  while (p < n && line[p] >= '0' && line[p] <= '9') {
    if (digits >= 19) return fail(error, p, "timestamp seconds too long");
    sec = sec * 10 + static_cast<std::uint64_t>(line[p] - '0');
    ++p;
    ++digits;
  }
  if (digits == 0) return fail(error, p, "expected timestamp seconds");
  if (p >= n || line[p] != '.') return fail(error, p, "expected '.' in timestamp");
  ++p;
  digits = 0;
  std::uint32_t usec = 0;
  while (p < n && line[p] >= '0' && line[p] <= '9') {
    if (digits >= 6) return fail(error, p, "timestamp fraction longer than 6 digits");
    usec = usec * 10 + static_cast<std::uint32_t>(line[p] - '0');
    ++p;
    ++digits;
  }
  if (digits != 6) return fail(error, p, "timestamp fraction must have 6 digits (microseconds)");
  if (p >= n || line[p] != ')') return fail(error, p, "expected ')' after timestamp");
  ++p;
  r.sec = sec;
  r.usec = usec;

  if (p >= n || line[p] != ' ') return fail(error, p, "expected ' ' before interface");
  while (p < n && line[p] == ' ') ++p;
  const std::size_t iface_start = p;
  while (p < n && line[p] != ' ') ++p;
  if (p == iface_start) return fail(error, p, "missing interface name");
  const std::string_view iface = line.substr(iface_start, p - iface_start);
  if (p >= n) return fail(error, p, "missing frame after interface");
  while (p < n && line[p] == ' ') ++p;

  const std::size_t id_start = p;
  std::uint32_t id = 0;
  while (p < n && hex_value(line[p]) >= 0) {
    if (p - id_start >= 8) return fail(error, p, "identifier longer than 8 hex digits");
    id = (id << 4) | static_cast<std::uint32_t>(hex_value(line[p]));
    ++p;
  }
  const std::size_t id_len = p - id_start;
  if (p >= n || line[p] != '#') {
    return fail(error, p, id_len == 0 ? "expected hex identifier" : "expected '#' after identifier");
  }
  if (id_len == 3) {
    r.frame.extended = false;
  } else if (id_len == 8) {
    if ((id & 0x20000000u) != 0) return fail(error, id_start, "error frame (CAN_ERR_FLAG) is not a protocol frame");
    if (id > protocol::kEffMask) return fail(error, id_start, "identifier above 0x1FFFFFFF");
    r.frame.extended = true;
  } else {
    return fail(error, id_start, "identifier must have 3 (11-bit) or 8 (29-bit) hex digits");
  }
  r.frame.id = id;
  ++p;  // '#'

  if (p < n && line[p] == '#') return fail(error, p, "CAN FD frame ('##') is not supported (classic CAN only)");
  if (p < n && line[p] == 'R') {
    r.rtr = true;
    ++p;
    if (p < n && line[p] >= '0' && line[p] <= '8') {
      r.frame.dlc = static_cast<std::uint8_t>(line[p] - '0');
      ++p;
    }
  } else {
    unsigned len = 0;
    while (p < n && line[p] != ' ' && line[p] != '_') {
      if (line[p] == '.') {
        ++p;
        continue;
      }
      const int hi = hex_value(line[p]);
      if (hi < 0) return fail(error, p, std::string("not a hex digit '") + line[p] + "' in data");
      if (p + 1 >= n || hex_value(line[p + 1]) < 0) return fail(error, p, "odd number of hex digits in data");
      if (len >= 8) return fail(error, p, "more than 8 data bytes");
      r.frame.data[len++] = static_cast<std::uint8_t>((hi << 4) | hex_value(line[p + 1]));
      p += 2;
    }
    r.frame.dlc = static_cast<std::uint8_t>(len);
    if (p < n && line[p] == '_') {  // len8_dlc (can-utils >= 2020.12): DLC 9..15 of an 8-byte frame
      if (len != 8) return fail(error, p, "'_<dlc>' suffix only allowed after 8 data bytes");
      if (p + 1 >= n || hex_value(line[p + 1]) < 9) return fail(error, p, "'_<dlc>' must be a hex digit 9..F");
      p += 2;
    }
  }
  // Optional " T" / " R" (candump -x), then nothing.
  while (p < n && line[p] == ' ') ++p;
  if (p < n && (line[p] == 'T' || line[p] == 'R')) {
    ++p;
    while (p < n && line[p] == ' ') ++p;
  }
  if (p != n) return fail(error, p, "unexpected text after frame");
  out.sec = r.sec;
  out.usec = r.usec;
  out.iface.assign(iface.data(), iface.size());  // reuses the caller's buffer line after line
  out.frame = r.frame;
  out.rtr = r.rtr;
  return true;
}

}  // namespace driftwatch::hal
