#include "candump.hpp"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace driftwatch::hal {

namespace {

// The fixed-layout helpers below are a few instructions each: inlined into parse_candump_repeat(), not called.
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

// "DDDDDD) " (the first digit in the low byte of `v`; SWAR): true and the 6 digits' value, or false.
DRIFTWATCH_CANDUMP_INLINE bool usec_digits(std::uint64_t v, std::uint64_t& value) {
  const std::uint64_t d = v ^ 0x2029303030303030ULL;  // ") " to zero, a digit to 0..9 (a byte 0x30..0x3F to 0..15)
  // Bytes 6 and 7 zero and no digit byte above 15; then one above 9 carries into its high nibble when 6 is added.
  if ((d & 0xFFFFF0F0F0F0F0F0ULL) != 0U || ((d + 0x0000060606060606ULL) & 0x0000F0F0F0F0F0F0ULL) != 0U) return false;
  std::uint64_t x = d << 16;                                        // "00DDDDDD": two zero digits first
  x = (x * 10U + (x >> 8)) & 0x00FF00FF00FF00FFULL;                 // pairs (the first byte is the high digit)
  x = (x * 100U + (x >> 16)) & 0x0000FFFF0000FFFFULL;               // quads
  value = (x * 10000U + (x >> 32)) & 0xFFFFFFFFULL;
  return true;
}

#if !defined(__SSE2__)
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

// Eight hex digits as four bytes in text order.
DRIFTWATCH_CANDUMP_INLINE void hex_bytes(std::uint64_t nibbles, std::uint8_t* out) {
  const std::uint64_t pairs = nibble_pairs(nibbles);
  const std::uint64_t y = (pairs | (pairs >> 8)) & 0x0000FFFF0000FFFFULL;
  const std::uint64_t z = (y | (y >> 16)) & 0xFFFFFFFFULL;
  const auto bytes = static_cast<std::uint32_t>(z);
  std::memcpy(out, &bytes, 4);  // byte 0 first (little-endian only: the caller's condition)
}

#endif  // !__SSE2__

// Sixteen hex digits (either case) at p as eight bytes: true, or false (any non-hex character).
DRIFTWATCH_CANDUMP_INLINE bool sixteen_hex(const char* p, std::uint8_t* out) {
#if defined(__SSE2__)
  // One 16-byte register, unsigned byte compares as max(x, k) == k: a digit is v - '0' <= 9, a letter (case
  // folded) (v | 0x20) - 'a' <= 5; the nibble is the smaller of v - '0' and (v | 0x20) - 'a' + 10 (the other
  // is above 15 for either class), the pairs (first digit high) are packed from the 16-bit lanes.
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  const __m128i d = _mm_sub_epi8(v, _mm_set1_epi8('0'));
  const __m128i l = _mm_sub_epi8(_mm_or_si128(v, _mm_set1_epi8(0x20)), _mm_set1_epi8('a'));
  const __m128i nine = _mm_set1_epi8(9);
  const __m128i five = _mm_set1_epi8(5);
  const __m128i ok = _mm_or_si128(_mm_cmpeq_epi8(_mm_max_epu8(d, nine), nine), _mm_cmpeq_epi8(_mm_max_epu8(l, five), five));
  if (_mm_movemask_epi8(ok) != 0xFFFF) return false;
  const __m128i nibble = _mm_min_epu8(d, _mm_add_epi8(l, _mm_set1_epi8(10)));
  const __m128i pairs = _mm_or_si128(_mm_srli_epi16(_mm_slli_epi16(nibble, 12), 8), _mm_srli_epi16(nibble, 8));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(pairs, pairs));
  return true;
#else
  std::uint64_t first = 0;
  std::uint64_t second = 0;
  if (!eight_hex_nibbles(p, first) || !eight_hex_nibbles(p + 8, second)) return false;
  hex_bytes(first, out);
  hex_bytes(second, out + 4);
  return true;
#endif
}

// After parse_candump_line() took `line`: what parse_candump_repeat() needs to read the lines that repeat it.
// `iface_start`/`id_start`/`id_len` are where the line held them; `iface_changed`: the record's interface is
// another than before the line.
void remember(std::string_view line, std::size_t iface_start, std::size_t id_start, std::size_t id_len, bool iface_changed,
              CandumpRecord& out) {
  CandumpRecord::Repeat& rep = out.repeat;
  auto digits = [&line](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to; ++k)
      if (line[k] < '0' || line[k] > '9') return false;
    return true;
  };
  // "(" 10 digits "." 6 digits ") ": then these were the seconds and microseconds the line set.
  if (line.size() >= 20 && line[11] == '.' && line[18] == ')' && line[19] == ' ' && digits(1, 11) && digits(12, 18)) {
    std::memcpy(rep.time_text, line.data(), sizeof rep.time_text);
    rep.sec = out.sec;
    rep.usec = out.usec;
  }
  const std::size_t len = out.iface.size();
  if (iface_changed || rep.iface_len != len) {
    std::memset(rep.key, 0, sizeof rep.key);
    rep.iface_len = 0;
    // A name with a newline is never on a line the reader split (and parse_candump_repeat() reads up to one).
    if (len <= CandumpRecord::Repeat::kIfaceMax && std::memchr(out.iface.data(), '\n', len) == nullptr) {
      rep.iface_len = len;
      rep.key_mask = ~std::uint64_t{0} << (8U * (CandumpRecord::Repeat::kIfaceMax - len));
    }
  }
  // "IFACE XXXXXXXX#" at byte 20 (one space each): the key of this identifier.
  if (rep.iface_len != 0U && iface_start == 20U && id_len == 8U && id_start == 21U + len) {
    const auto slot = static_cast<unsigned char>(line[id_start + 5]) % CandumpRecord::Repeat::kKeys;
    char* key = rep.key[slot];
    const std::size_t skip = CandumpRecord::Repeat::kIfaceMax - len;
    std::memset(key, 0, skip);
    std::memcpy(key + skip, line.data() + 20, len + 10U);
    rep.id_value[slot] = out.frame.id;
  }
}

std::uint32_t load_u32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
std::uint64_t load_u64(const char* p) {
  std::uint64_t v = 0;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

std::size_t parse_candump_repeats(const char*& p, const char* end, CandumpRecord& rec, CandumpFrame* out, std::size_t max) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  CandumpRecord::Repeat& rep = rec.repeat;
  const std::size_t len = rep.iface_len;  // 0: no key can match (all zeros)
  const std::size_t n = len + 47U;        // "(SSSSSSSSSS.UUUUUU) " IFACE " XXXXXXXX#" 16 digits "\n"
  const std::uint64_t key_mask = rep.key_mask;
  const std::uint64_t sec_ns = rep.sec * 1'000'000'000U;
  std::uint64_t time_ns = sec_ns + rep.usec * std::uint64_t{1000};
  // The kept time text in registers through the batch: its seconds (bytes 0..11, read as 0..7 and 8..11) and its
  // microseconds (bytes 12..19), the latter written back at the batch's end.
  const std::uint64_t k0 = load_u64(rep.time_text);
  const std::uint32_t k1 = load_u32(rep.time_text + 8);
  std::uint64_t k2 = load_u64(rep.time_text + 12);
  const char* q = p;
  const std::size_t whole = static_cast<std::size_t>(end - p) / n;  // lines of this length that fit
  CandumpFrame* const out_end = out + (whole < max ? whole : max);
  CandumpFrame* f = out;
  for (; f != out_end && q[n - 1U] == '\n'; ++f, q += n) {
    // The time: the kept seconds, and the kept microseconds again (most lines: a log stamps several frames
    // alike) or others.
    if (((load_u64(q) ^ k0) | (load_u32(q + 8) ^ k1)) != 0U) break;  // another second (or no kept time)
    const std::uint64_t u = load_u64(q + 12);
    std::uint64_t usec = 0;
    const bool new_usec = u != k2;
    if (new_usec && !usec_digits(u, usec)) break;
    // "IFACE XXXXXXXX#": one of the keys (bytes 20 .. len + 29, read as the 16 bytes that end there).
    const std::size_t slot = static_cast<unsigned char>(q[len + 26U]) % CandumpRecord::Repeat::kKeys;
    const char* const key = rep.key[slot];
    const char* const k = q + len + 14U;
    if ((((load_u64(k) ^ load_u64(key)) & key_mask) | (load_u64(k + 8) ^ load_u64(key + 8))) != 0U) break;
    if (!sixteen_hex(q + len + 30U, f->frame.data)) break;
    if (new_usec) {
      k2 = u;
      time_ns = sec_ns + usec * 1000U;
    }
    f->time_ns = time_ns;
    f->frame.id = rep.id_value[slot];
    f->frame.extended = true;
    f->frame.dlc = 8;
  }
  const auto count = static_cast<std::size_t>(f - out);
  if (count != 0U) {
    p = q;
    std::memcpy(rep.time_text + 12, &k2, 8);
    rep.usec = static_cast<std::uint32_t>((time_ns - sec_ns) / 1000U);
    rec.sec = rep.sec;
    rec.usec = rep.usec;
    rec.frame = f[-1].frame;
    rec.rtr = false;
  }
  return count;
#else
  (void)p;
  (void)end;
  (void)rec;
  (void)out;
  (void)max;
  return 0;
#endif
}

namespace {
std::uint32_t bswap32(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xFF00U) | ((v << 8) & 0xFF0000U) | (v << 24);
}

// The 8 upper-case hex digits of v, most significant first (printf's %08X), by 64-bit SWAR: each nibble into a
// byte of its own, then '0' + d, + 7 more for d >= 10 ('A' - '9' - 1).
void store_hex8(char* out, std::uint32_t v) {
  std::uint64_t x = v;
  x = ((x & 0xFFFF0000U) << 16) | (x & 0xFFFFU);
  x = ((x & 0x0000FF000000FF00U) << 8) | (x & 0x000000FF000000FFU);
  x = ((x & 0x00F000F000F000F0U) << 4) | (x & 0x000F000F000F000FU);
  // byte k holds nibble k (least significant first); the letters: bit 4 of d + 6 is set iff d >= 10
  const std::uint64_t letters = ((x + 0x0606060606060606U) >> 4) & 0x0101010101010101U;
  x += 0x3030303030303030U + letters * 7U;
  char digits[8];
  for (int k = 0; k < 8; ++k) digits[7 - k] = static_cast<char>((x >> (8 * k)) & 0xFFU);
  std::memcpy(out, digits, sizeof digits);
}
}  // namespace

std::size_t format_candump(std::uint64_t sec, std::uint32_t usec, std::string_view iface, const protocol::CanFrame& f, bool rtr,
                           char* out, std::size_t capacity) {
  // "(%010llu.%06u) IFACE %08X#" (%03X for an 11-bit ID) and the data, by hand: the replay writes every
  // frame the daemon sends this way, and snprintf cost more than the rest of the line.
  static const char kHex[] = "0123456789ABCDEF";
  char line[32];
  char* p = line + 21;  // the seconds are written backwards from here (at most 20 digits)
  if (sec < 10'000'000'000U) {  // the 10 digits as two 5-digit halves in 32-bit arithmetic (cheaper divisions)
    std::uint32_t half[2] = {static_cast<std::uint32_t>(sec % 100'000U), static_cast<std::uint32_t>(sec / 100'000U)};
    for (std::uint32_t h : half)
      for (int k = 0; k < 5; ++k) {
        *--p = static_cast<char>('0' + h % 10U);
        h /= 10U;
      }
  } else {
    do {
      *--p = static_cast<char>('0' + sec % 10U);
      sec /= 10U;
    } while (sec != 0U);
  }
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
  if (f.extended) {
    store_hex8(t, id);
    t += 8;
  } else {
    for (int k = 2; k >= 0; --k) *t++ = kHex[(id >> (4 * k)) & 0xFU];
  }
  *t++ = '#';
  const unsigned len = std::min<unsigned>(f.dlc, 8u);
  if (rtr) {
    *t++ = 'R';
    if (len > 0) *t++ = kHex[len];
  } else if (len == 8U) {  // every frame the monitor sends
    std::uint32_t half[2];
    std::memcpy(half, f.data, sizeof half);
    for (const std::uint32_t h : half) {
      store_hex8(t, bswap32(h));  // data bytes in order, each high digit first
      t += 8;
    }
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
  const bool iface_changed = out.iface != iface;
  if (iface_changed) out.iface.assign(iface.data(), iface.size());  // reuses the caller's buffer line after line
  out.frame = r.frame;
  out.rtr = r.rtr;
  remember(line, iface_start, id_start, id_len, iface_changed, out);
  return true;
}

}  // namespace driftwatch::hal
