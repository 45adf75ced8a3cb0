#include "candump.hpp"

#include <algorithm>
#include <cstring>

namespace driftwatch::hal {

namespace {

// The fixed-layout helpers below are a few instructions each: inlined into parse_common, not called.
#if defined(__GNUC__)
#define DRIFTWATCH_CANDUMP_INLINE inline __attribute__((always_inline))
#else
#define DRIFTWATCH_CANDUMP_INLINE inline
#endif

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

// Eight decimal digits at p (SWAR, little-endian): true and their value, or false (any non-digit).
DRIFTWATCH_CANDUMP_INLINE bool eight_digits(const char* p, std::uint64_t& value) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  const std::uint64_t d = v - 0x3030303030303030ULL;
  // Every byte 0x30..0x39: the high nibble is 3 and the low nibble plus 6 does not carry.
  if ((v & 0xF0F0F0F0F0F0F0F0ULL) != 0x3030303030303030ULL || ((d + 0x0606060606060606ULL) & 0xF0F0F0F0F0F0F0F0ULL) != 0U)
    return false;
  std::uint64_t x = (d * 10U + (d >> 8)) & 0x00FF00FF00FF00FFULL;  // pairs (the first byte is the high digit)
  x = (x * 100U + (x >> 16)) & 0x0000FFFF0000FFFFULL;               // quads
  value = (x * 10000U + (x >> 32)) & 0xFFFFFFFFULL;
  return true;
#else
  std::uint64_t x = 0;
  for (int k = 0; k < 8; ++k) {
    const auto v = static_cast<unsigned>(p[k] - '0');
    if (v >= 10U) return false;
    x = x * 10U + v;
  }
  value = x;
  return true;
#endif
}

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
constexpr std::uint64_t kOnes = 0x0101010101010101ULL;
constexpr std::uint64_t kHighBits = 0x8080808080808080ULL;
// Per byte of x (every byte below 0x80): 0x80 where lo <= byte <= hi, else 0 (no carry crosses a byte).
constexpr std::uint64_t bytes_in_range(std::uint64_t x, unsigned lo, unsigned hi) {
  return (x + (0x80U - lo) * kOnes) & ~(x + (0x80U - hi - 1U) * kOnes) & kHighBits;
}
#endif

// Eight hex digits at p (either case; SWAR, little-endian): true and the nibble of each in its byte, the first
// digit's in byte 0, or false (any non-hex character).
DRIFTWATCH_CANDUMP_INLINE bool eight_hex_nibbles(const char* p, std::uint64_t& nibbles) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  if ((v & kHighBits) != 0U) return false;
  const std::uint64_t digit = bytes_in_range(v, '0', '9');
  const std::uint64_t letter = bytes_in_range(v | 0x2020202020202020ULL, 'a', 'f');  // 'A'..'F' fold onto 'a'..'f'
  if ((digit | letter) != kHighBits) return false;
  nibbles = (v & 0x0F0F0F0F0F0F0F0FULL) + (letter >> 7) * 9U;  // 'a' & 0xF = 1, + 9 = 10
  return true;
#else
  std::uint64_t x = 0;
  for (int k = 0; k < 8; ++k) {
    const int v = hex_value(p[k]);
    if (v < 0) return false;
    x |= static_cast<std::uint64_t>(v) << (8 * k);
  }
  nibbles = x;
  return true;
#endif
}

// The byte pairs of eight_hex_nibbles(): the value of digit pair k (first digit high) in bits 16k..16k+7.
constexpr std::uint64_t nibble_pairs(std::uint64_t nibbles) {
  return ((nibbles << 4) + (nibbles >> 8)) & 0x00FF00FF00FF00FFULL;
}

// Eight hex digits as a number (the first digit most significant).
DRIFTWATCH_CANDUMP_INLINE std::uint32_t hex_number(std::uint64_t nibbles) {
  const std::uint64_t pairs = nibble_pairs(nibbles);
  const std::uint64_t quads = ((pairs << 8) + (pairs >> 16)) & 0x0000FFFF0000FFFFULL;
  return static_cast<std::uint32_t>(((quads << 16) + (quads >> 32)) & 0xFFFFFFFFULL);
}

// Eight hex digits as four bytes in text order.
DRIFTWATCH_CANDUMP_INLINE void hex_bytes(std::uint64_t nibbles, std::uint8_t* out) {
  const std::uint64_t pairs = nibble_pairs(nibbles);
  const std::uint64_t y = (pairs | (pairs >> 8)) & 0x0000FFFF0000FFFFULL;
  const std::uint64_t z = (y | (y >> 16)) & 0xFFFFFFFFULL;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  const auto bytes = static_cast<std::uint32_t>(z);
  std::memcpy(out, &bytes, 4);  // byte 0 first
#else
  for (int k = 0; k < 4; ++k) out[k] = static_cast<std::uint8_t>(z >> (8 * k));
#endif
}

// Ten bytes equal (memcmp of a constant 10 is a library call with g++ 12).
DRIFTWATCH_CANDUMP_INLINE bool same_ten(const char* a, const char* b) {
  std::uint64_t x = 0;
  std::uint64_t y = 0;
  std::uint16_t u = 0;
  std::uint16_t v = 0;
  std::memcpy(&x, a, 8);
  std::memcpy(&y, b, 8);
  std::memcpy(&u, a + 8, 2);
  std::memcpy(&v, b + 8, 2);
  return x == y && u == v;
}

// The common shape of a `candump -L` line, "(SEC.USEC) IFACE XXXXXXXX#HH..HH" (one space each, 29-bit
// identifier, 0..8 data bytes, nothing after), in one pass without bounds checks per character. Anything
// else, valid or not, returns false and goes through the general parser below, which also words the errors.
bool parse_common(std::string_view line, CandumpRecord& out) {
  const char* c = line.data();
  const char* const e = c + line.size();
  if (c == e || *c != '(') return false;
  ++c;
  // candump's 10-digit seconds: those of the previous line again, or 8 of them at once, then 2.
  if (e - c < 20) return false;
  CandumpRecord::Repeat& rep = out.repeat;
  std::uint64_t sec = rep.sec;
  if (sec == ~std::uint64_t{0} || !same_ten(c, rep.sec_digits)) {
    if (!eight_digits(c, sec)) return false;
    const auto s8 = static_cast<unsigned>(c[8] - '0');
    const auto s9 = static_cast<unsigned>(c[9] - '0');
    if (s8 >= 10U || s9 >= 10U) return false;
    sec = sec * 100U + s8 * 10U + s9;
    std::memcpy(rep.sec_digits, c, sizeof rep.sec_digits);
    rep.sec = sec;
  }
  c += 10;
  if (*c != '.' || c[7] != ')' || c[8] != ' ') return false;
  // The 6 digits and ") " as 8 bytes, the last two replaced by '0': 100 x the microseconds.
  char usec8[8];
  std::memcpy(usec8, c + 1, 8);
  usec8[6] = '0';
  usec8[7] = '0';
  std::uint64_t usec100 = 0;
  if (!eight_digits(usec8, usec100)) return false;
  const auto usec = static_cast<std::uint32_t>(usec100 / 100U);
  c += 9;
  const char* const i0 = c;
  // The interface name: most lines repeat the previous line's (then no search and no copy).
  const std::size_t known = out.iface.size();
  bool same = false;
  if (rep.iface_mask != 0U && e - c >= 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, c, 8);
    same = ((w ^ rep.iface_word) & rep.iface_mask) == 0U;
  } else {
    same = known != 0U && static_cast<std::size_t>(e - c) > known && c[known] == ' ' && std::memcmp(c, out.iface.data(), known) == 0;
  }
  const char* sp = same ? c + known : static_cast<const char*>(std::memchr(c, ' ', static_cast<std::size_t>(e - c)));
  if (sp == nullptr || sp == i0) return false;
  c = sp + 1;
  if (e - c < 9 || c[8] != '#') return false;
  // The identifier: one of the few a log repeats (the sensor's axes), or 8 hex digits at once.
  std::uint64_t id_text = 0;
  std::memcpy(&id_text, c, 8);
  std::size_t slot = 0;
  while (slot < rep.id_count && rep.id_text[slot] != id_text) ++slot;
  std::uint32_t id = 0;
  if (slot < rep.id_count) {
    id = rep.id_value[slot];
  } else {
    std::uint64_t nibbles = 0;
    if (!eight_hex_nibbles(c, nibbles)) return false;
    id = hex_number(nibbles);
    if (id > protocol::kEffMask) return false;  // (an error frame's flag, bit 29, is beyond the mask)
    rep.id_text[rep.id_next] = id_text;
    rep.id_value[rep.id_next] = id;
    rep.id_next = (rep.id_next + 1U) % CandumpRecord::Repeat::kIds;
    if (rep.id_count < CandumpRecord::Repeat::kIds) ++rep.id_count;
  }
  c += 9;
  protocol::CanFrame f;
  f.extended = true;
  f.id = id;
  const auto digits = static_cast<std::size_t>(e - c);
  if (digits % 2U != 0U || digits > 16U) return false;
  const std::size_t len = digits / 2U;
  int bad = 0;
  if (len == 8U) {  // the protocol's frames: 16 digits as two groups of 8
    std::uint64_t first = 0;
    std::uint64_t second = 0;
    if (!eight_hex_nibbles(c, first) || !eight_hex_nibbles(c + 8, second)) return false;
    hex_bytes(first, f.data);
    hex_bytes(second, f.data + 4);
  } else {
    for (std::size_t k = 0; k < len; ++k) {
      const int hi = hex_value(c[2 * k]);
      const int lo = hex_value(c[2 * k + 1]);
      bad |= hi | lo;
      f.data[k] = static_cast<std::uint8_t>((static_cast<unsigned>(hi & 0xF) << 4) | static_cast<unsigned>(lo & 0xF));
    }
  }
  if (bad < 0) return false;
  f.dlc = static_cast<std::uint8_t>(len);
  out.sec = sec;
  out.usec = usec;
  if (!same) {
    out.iface.assign(i0, static_cast<std::size_t>(sp - i0));
    rep.iface_mask = 0;
  }
  if (rep.iface_mask == 0U) {
    // "IFACE " as one word when it fits 8 bytes (the line holds at least 25 more after it).
    const auto n = static_cast<std::size_t>(sp - i0);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    if (n + 1U <= 8U) {
      rep.iface_word = 0;
      std::memcpy(&rep.iface_word, i0, n + 1U);
      rep.iface_mask = n + 1U == 8U ? ~std::uint64_t{0} : (std::uint64_t{1} << (8U * (n + 1U))) - 1U;
    }
#endif
  }
  out.frame = f;
  out.rtr = false;
  return true;
}

}  // namespace

std::size_t format_candump(std::uint64_t sec, std::uint32_t usec, std::string_view iface, const protocol::CanFrame& f, bool rtr,
                           char* out, std::size_t capacity) {
  // "(%010llu.%06u) IFACE %08X#" (%03X for an 11-bit ID) and the data, by hand: the replay writes every
  // frame the daemon sends this way, and snprintf cost more than the rest of the line.
  static const char kHex[] = "0123456789ABCDEF";
  char line[32];
  char* p = line + 21;  // the seconds are written backwards from here (at most 20 digits)
  int digits = 0;
  do {
    *--p = static_cast<char>('0' + sec % 10U);
    sec /= 10U;
    ++digits;
  } while (sec != 0U || digits < 10);
  *--p = '(';
  char* q = line + 21;
  *q++ = '.';
  usec %= 1000000U;
  for (int k = 5; k >= 0; --k) {
    q[k] = static_cast<char>('0' + usec % 10U);
    usec /= 10U;
  }
  q += 6;
  *q++ = ')';
  *q++ = ' ';
  const std::size_t head = static_cast<std::size_t>(q - p);
  char tail[32];
  char* t = tail;
  *t++ = ' ';
  const std::uint32_t id = f.extended ? (f.id & protocol::kEffMask) : (f.id & protocol::kSffMask);
  for (int k = f.extended ? 7 : 2; k >= 0; --k) *t++ = kHex[(id >> (4 * k)) & 0xFU];
  *t++ = '#';
  const unsigned len = std::min<unsigned>(f.dlc, 8u);
  if (rtr) {
    *t++ = 'R';
    if (len > 0) *t++ = kHex[len];
  } else {
    for (unsigned i = 0; i < len; ++i) {
      *t++ = kHex[f.data[i] >> 4];
      *t++ = kHex[f.data[i] & 0xF];
    }
  }
  const std::size_t tail_n = static_cast<std::size_t>(t - tail);
  const std::size_t n = head + iface.size() + tail_n;
  if (n > capacity) return 0;
  std::memcpy(out, p, head);
  std::memcpy(out + head, iface.data(), iface.size());
  std::memcpy(out + head + iface.size(), tail, tail_n);
  return n;
}

std::string format_candump(const CandumpRecord& r) {
  std::string out(kCandumpLineMax + r.iface.size(), '\0');
  out.resize(format_candump(r.sec, r.usec, r.iface, r.frame, r.rtr, &out[0], out.size()));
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
  if (parse_common(line, out)) return true;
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
  out.repeat.iface_mask = 0;                      // the fixed-layout path compares with out.iface again
  out.frame = r.frame;
  out.rtr = r.rtr;
  return true;
}

}  // namespace driftwatch::hal
