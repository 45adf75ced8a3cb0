#include <cctype>
#include <cstdio>
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include "candump.hpp"
#include "reference.hpp"

using namespace driftwatch::hal;
using driftwatch::protocol::CanFrame;

TEST_CASE("feed.candump: writes the can-utils 2020.11 line format", "[feed][candump]") {
  // Example line of ecosystem.md §1.8 (candump -L output).
  CandumpRecord r;
  r.sec = 1797126720;
  r.usec = 598244;
  r.iface = "vcan0";
  r.frame.id = 0x0CF02AE2;
  r.frame.extended = true;
  r.frame.dlc = 8;
  const std::uint8_t d[8] = {0x00, 0x7D, 0x00, 0x7D, 0x00, 0x7D, 0x00, 0x05};
  for (int i = 0; i < 8; ++i) r.frame.data[i] = d[i];
  CHECK(format_candump(r) == "(1797126720.598244) vcan0 0CF02AE2#007D007D007D0005");
  CandumpRecord s;
  s.sec = 5;
  s.usec = 7;
  s.frame.id = 0x123;
  s.frame.dlc = 0;
  CHECK(format_candump(s) == "(0000000005.000007) vcan0 123#");
  s.rtr = true;
  s.frame.dlc = 3;
  CHECK(format_candump(s) == "(0000000005.000007) vcan0 123#R3");
  const CandumpRecord t = candump_record(12345678901234567ull, "can1", r.frame);
  CHECK(t.sec == 12345678u);
  CHECK(t.usec == 901234u);
  CHECK(format_candump(t) == "(0012345678.901234) can1 0CF02AE2#007D007D007D0005");
}

TEST_CASE("feed.candump: reads the later forms too", "[feed][candump]") {
  CandumpRecord r;
  std::string err;
  REQUIRE(parse_candump_line("(1797126720.598244) vcan0 0CF02AE2#007D007D007D0005\n", r, err));
  CHECK(r.sec == 1797126720u);
  CHECK(r.usec == 598244u);
  CHECK(r.iface == "vcan0");
  CHECK(r.frame.extended);
  CHECK(r.frame.id == 0x0CF02AE2u);
  CHECK(r.frame.dlc == 8);
  CHECK(r.frame.data[1] == 0x7D);
  CHECK(r.frame.data[7] == 0x05);
  REQUIRE(parse_candump_line("(0.000001) can0 0CF02AE2#00.7d.00 T", r, err));
  CHECK(r.frame.dlc == 3);
  CHECK(r.frame.data[1] == 0x7D);
  REQUIRE(parse_candump_line("(1.000000) can0 123#1122334455667788_E R\r\n", r, err));
  CHECK(!r.frame.extended);
  CHECK(r.frame.id == 0x123u);
  CHECK(r.frame.dlc == 8);
  REQUIRE(parse_candump_line("(1.000000) can0 7FF#R", r, err));
  CHECK(r.rtr);
  CHECK(r.frame.dlc == 0);
  REQUIRE(parse_candump_line("(1.000000) can0 7FF#R5", r, err));
  CHECK(r.frame.dlc == 5);
}

TEST_CASE("feed.candump: malformed lines are rejected with what and where", "[feed][candump]") {
  struct Case {
    const char* line;
    const char* must_contain;
  };
  const Case cases[] = {
      {"DROPCOUNT: 3", "column 1: expected '('"},
      {"", "expected '('"},
      {"(12.5) vcan0 123#00", "6 digits"},
      {"(12.500000 vcan0 123#00", "expected ')'"},
      {"(12.500000) vcan0", "missing frame"},
      {"(12.500000) vcan0 12345#00", "3 (11-bit) or 8 (29-bit)"},
      {"(12.500000) vcan0 123 00", "expected '#'"},
      {"(12.500000) vcan0 123##0112233", "CAN FD"},
      {"(12.500000) vcan0 20000080#0000000000000000", "error frame"},
      {"(12.500000) vcan0 123#0G", "odd number of hex digits"},
      {"(12.500000) vcan0 123#ZZ", "not a hex digit 'Z'"},
      {"(12.500000) vcan0 123#001", "odd number"},
      {"(12.500000) vcan0 123#001122334455667788", "more than 8 data bytes"},
      {"(12.500000) vcan0 123#0011_E", "only allowed after 8 data bytes"},
      {"(12.500000) vcan0 123#1122334455667788_3", "9..F"},
      {"(12.500000) vcan0 123#00 junk", "column 26: unexpected text"},
      {"(12.500000) vcan0 4FFFFFFF#00", "above 0x1FFFFFFF"},
  };
  for (const Case& c : cases) {
    CandumpRecord r;
    std::string err;
    CAPTURE(c.line);
    CHECK_FALSE(parse_candump_line(c.line, r, err));
    CAPTURE(err);
    CHECK(err.find("candump line, column ") == 0);
    CHECK(err.find(c.must_contain) != std::string::npos);
  }
}

TEST_CASE("feed.candump: format then parse is the identity on random frames", "[feed][candump][property]") {
  const std::uint64_t seed = driftwatch::test::test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  for (int i = 0; i < 2000; ++i) {
    CandumpRecord r;
    r.sec = g() % 10000000000ull;
    r.usec = static_cast<std::uint32_t>(g() % 1000000);
    r.iface = (g() & 1) ? "vcan0" : "can12";
    r.frame.extended = (g() & 1) != 0;
    r.frame.id = static_cast<std::uint32_t>(g()) & (r.frame.extended ? 0x1FFFFFFFu : 0x7FFu);
    r.frame.dlc = static_cast<std::uint8_t>(g() % 9);
    for (unsigned k = 0; k < r.frame.dlc; ++k) r.frame.data[k] = static_cast<std::uint8_t>(g());
    const std::string line = format_candump(r);
    CandumpRecord back;
    std::string err;
    CAPTURE(i, line, err);
    REQUIRE(parse_candump_line(line, back, err));
    CHECK(back.sec == r.sec);
    CHECK(back.usec == r.usec);
    CHECK(back.iface == r.iface);
    CHECK(back.frame == r.frame);
    CHECK(format_candump(back) == line);
  }
}

TEST_CASE("feed.candump: every byte value at every digit of the common line shape", "[feed][candump]") {
  // The line shape the parser reads 8 characters at a time (10-digit seconds, 29-bit ID, 8 data bytes): any
  // byte 0..255 put at any digit position must parse exactly when it is a digit of that field (std::isxdigit /
  // '0'..'9'), to the value the substitution gives by positional arithmetic.
  const std::string base = "(0123456789.012345) vcan0 0CFF10E2#BE0200000000F819";
  const std::size_t id_at = base.find(' ', 20) + 1;
  const std::size_t data_at = id_at + 9;
  auto digit_value = [](int c) { return c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10; };
  for (std::size_t pos = 1; pos < base.size(); ++pos) {
    const bool decimal = (pos >= 1 && pos <= 10) || (pos >= 12 && pos <= 17);
    const bool hex = (pos >= id_at && pos < id_at + 8) || pos >= data_at;
    if (!decimal && !hex) continue;
    for (int c = 0; c < 256; ++c) {
      std::string line = base;
      line[pos] = static_cast<char>(c);
      const bool ok = decimal ? (c >= '0' && c <= '9') : std::isxdigit(c) != 0;
      CandumpRecord r;
      std::string error;
      CAPTURE(pos, c);
      const bool parsed = parse_candump_line(line, r, error);
      if (pos >= id_at && pos == id_at && ok && digit_value(c) >= 2) {
        REQUIRE_FALSE(parsed);  // identifier above 0x1FFFFFFF
        continue;
      }
      REQUIRE(parsed == ok);
      if (!ok) {
        CHECK(error.find("column") != std::string::npos);
        continue;
      }
      const int v = digit_value(c);
      if (pos <= 10) {
        std::uint64_t p10 = 1;
        for (std::size_t k = pos; k < 10; ++k) p10 *= 10;
        CHECK(r.sec == 123456789ULL - static_cast<std::uint64_t>(digit_value(base[pos])) * p10 + static_cast<std::uint64_t>(v) * p10);
        CHECK(r.usec == 12345U);
      } else if (pos <= 17) {
        std::uint32_t p10 = 1;
        for (std::size_t k = pos; k < 17; ++k) p10 *= 10;
        CHECK(r.usec == 12345U - static_cast<std::uint32_t>(digit_value(base[pos])) * p10 + static_cast<std::uint32_t>(v) * p10);
      } else if (pos < data_at) {
        const unsigned shift = 4U * static_cast<unsigned>(id_at + 7 - pos);
        CHECK(r.frame.id == ((0x0CFF10E2U & ~(0xFU << shift)) | (static_cast<std::uint32_t>(v) << shift)));
      } else {
        const std::size_t byte = (pos - data_at) / 2;
        const unsigned shift = (pos - data_at) % 2 == 0 ? 4U : 0U;
        const std::uint8_t expect_data[8] = {0xBE, 0x02, 0x00, 0x00, 0x00, 0x00, 0xF8, 0x19};
        for (std::size_t k = 0; k < 8; ++k) {
          const unsigned want = k == byte ? ((expect_data[k] & ~(0xFU << shift)) | (static_cast<unsigned>(v) << shift)) & 0xFFU
                                          : expect_data[k];
          CHECK(r.frame.data[k] == want);
        }
      }
    }
  }
}

TEST_CASE("feed.candump: the written line is printf's \"(%010llu.%06u) %s %08X#...\"", "[feed][candump][property]") {
  // Reference: the C library's formatting of the documented pattern, over seconds of any width (more than
  // 10 digits too), out-of-range microseconds (taken modulo 10^6), both ID widths, RTR and 0..8 bytes.
  const std::uint64_t seed = driftwatch::test::test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  const std::uint64_t secs[] = {0, 9, 1797126720, 9999999999ull, 10000000000ull, 18446744073709551615ull};
  for (int i = 0; i < 3000; ++i) {
    CandumpRecord r;
    r.sec = i < 6 ? secs[i] : g() >> (g() % 64);
    r.usec = static_cast<std::uint32_t>(g() % 3000000);
    r.iface = (g() & 1) ? "vcan0" : "can_long_name1";
    r.frame.extended = (g() & 1) != 0;
    r.frame.id = static_cast<std::uint32_t>(g());
    r.frame.dlc = static_cast<std::uint8_t>(g() % 10);
    r.rtr = g() % 8 == 0;
    for (auto& b : r.frame.data) b = static_cast<std::uint8_t>(g());
    std::string want;
    char buf[64];
    std::snprintf(buf, sizeof buf, "(%010llu.%06u) ", static_cast<unsigned long long>(r.sec), static_cast<unsigned>(r.usec % 1000000u));
    want += buf;
    want += r.iface;
    if (r.frame.extended)
      std::snprintf(buf, sizeof buf, " %08X#", static_cast<unsigned>(r.frame.id & 0x1FFFFFFFu));
    else
      std::snprintf(buf, sizeof buf, " %03X#", static_cast<unsigned>(r.frame.id & 0x7FFu));
    want += buf;
    const unsigned len = r.frame.dlc < 8 ? r.frame.dlc : 8;
    if (r.rtr) {
      want += 'R';
      if (len > 0) {
        std::snprintf(buf, sizeof buf, "%X", len);
        want += buf;
      }
    } else {
      for (unsigned k = 0; k < len; ++k) {
        std::snprintf(buf, sizeof buf, "%02X", static_cast<unsigned>(r.frame.data[k]));
        want += buf;
      }
    }
    CAPTURE(i, r.sec, r.usec);
    REQUIRE(format_candump(r) == want);
  }
}

TEST_CASE("feed.candump: one record through a log whose seconds and interfaces change", "[feed][candump]") {
  // The fixed-layout path keeps the previous line's seconds and interface; lines through the general path
  // (here the " T" suffix) and lines of another second or interface must still read as written.
  const struct {
    const char* line;
    std::uint64_t sec;
    std::uint32_t usec;
    const char* iface;
    std::uint8_t first_byte;
  } lines[] = {
      {"(0000000007.000001) vcan0 0CFF10E2#0102030405060708", 7, 1, "vcan0", 0x01},
      {"(0000000007.000002) vcan0 0CFF10E2#1102030405060708", 7, 2, "vcan0", 0x11},
      {"(0000000007.000003) vcan1 0CFF10E2#2102030405060708 T", 7, 3, "vcan1", 0x21},
      {"(0000000007.000004) vcan0 0CFF10E2#3102030405060708", 7, 4, "vcan0", 0x31},
      {"(0000000008.000004) vcan0 0CFF10E2#4102030405060708", 8, 4, "vcan0", 0x41},
      {"(0000000008.000005) vcan1 0CFF10E2#5102030405060708", 8, 5, "vcan1", 0x51},
      {"(0000000018.000005) vcan1 0CFF10E2#6102030405060708", 18, 5, "vcan1", 0x61},
      {"(0000000018.000006) a_long_iface0 0CFF10E2#7102030405060708", 18, 6, "a_long_iface0", 0x71},
      {"(0000000018.000007) a_long_iface0 0CFF10E2#8102030405060708", 18, 7, "a_long_iface0", 0x81},
      {"(0000000018.000008) vcan0 0CFF10E2#9102030405060708", 18, 8, "vcan0", 0x91},
  };
  CandumpRecord r;
  std::string why;
  for (const auto& l : lines) {
    INFO(l.line);
    REQUIRE(parse_candump_line(l.line, r, why));
    CHECK(r.sec == l.sec);
    CHECK(r.usec == l.usec);
    CHECK(r.iface == l.iface);
    CHECK(r.frame.data[0] == l.first_byte);
  }
}

TEST_CASE("feed.candump: one record through more identifiers than it keeps, in both cases", "[feed][candump]") {
  // The fixed-layout path keeps the last few identifiers' digits: six of them (upper and lower case) in a random
  // order, so that some lines find theirs kept and some do not, and invalid ones between, must each read as
  // written.
  const char* const ids[] = {"0CFF10E2", "0CFF11E2", "0cff12e2", "18FF3F80", "0CFF12E2", "1FFFFFFF"};
  const std::uint32_t values[] = {0x0CFF10E2, 0x0CFF11E2, 0x0CFF12E2, 0x18FF3F80, 0x0CFF12E2, 0x1FFFFFFF};
  const std::uint32_t seed = 20261218;
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  CandumpRecord r;
  std::string why;
  for (int i = 0; i < 600; ++i) {
    const auto k = static_cast<std::size_t>(rng() % 7U);
    if (k == 6) {
      CHECK_FALSE(parse_candump_line("(0000000001.000002) vcan0 0CFF1XE2#0102030405060708", r, why));
      CHECK_FALSE(parse_candump_line("(0000000001.000002) vcan0 2CFF10E2#0102030405060708", r, why));
      continue;
    }
    const std::string line = std::string("(0000000001.000002) vcan0 ") + ids[k] + "#0102030405060708";
    INFO(line);
    REQUIRE(parse_candump_line(line, r, why));
    CHECK(r.frame.id == values[k]);
    CHECK(r.frame.extended);
  }
}

namespace {
// The values a parse leaves in a record (the kept fields aside).
void check_same_record(const CandumpRecord& got, const CandumpRecord& want) {
  CHECK(got.sec == want.sec);
  CHECK(got.usec == want.usec);
  CHECK(got.iface == want.iface);
  CHECK(got.frame == want.frame);
  CHECK(got.frame.dlc == want.frame.dlc);
  CHECK(got.rtr == want.rtr);
}

// The replay's way through a buffer: the lines parse_candump_repeats() takes in place (one at a time here), the
// others split off at their newline for parse_candump_line(). Returns false at the first refused line.
struct InPlaceReader {
  CandumpRecord rec;
  std::string why;
  std::size_t in_place = 0;  // lines taken by parse_candump_repeats()
  bool line(const std::string& buffer, std::size_t& at) {
    const char* p = buffer.data() + at;
    CandumpFrame f;
    if (parse_candump_repeats(p, buffer.data() + buffer.size(), rec, &f, 1) == 1U) {
      const std::size_t nl = buffer.find('\n', at);
      REQUIRE(nl != std::string::npos);
      CHECK(static_cast<std::size_t>(p - buffer.data()) == nl + 1U);  // exactly one line, through its newline
      CHECK(f.frame == rec.frame);
      CHECK(f.time_ns == rec.sec * 1000000000ULL + rec.usec * 1000ULL);
      at = nl + 1U;
      ++in_place;
      return true;
    }
    const std::size_t nl = buffer.find('\n', at);
    const std::size_t end = nl == std::string::npos ? buffer.size() : nl;
    const bool ok = parse_candump_line(std::string_view(buffer).substr(at, end - at), rec, why);
    at = end == buffer.size() ? end : end + 1U;
    return ok;
  }
};

std::string hex8(std::uint64_t v, int digits, bool lower) {
  std::string s;
  // The table picked first: g++ 12's -fsanitize=shift misreports the shift when the conditional is the subscript's base.
  const char* const hex = lower ? "0123456789abcdef" : "0123456789ABCDEF";
  for (int k = digits - 1; k >= 0; --k) s += hex[(v >> (4U * static_cast<unsigned>(k))) & 0xFU];
  return s;
}
}  // namespace

TEST_CASE("feed.candump: lines read in place read as parse_candump_line reads them", "[feed][candump][property]") {
  // Logs of random lines, most of the repeating shape (a few seconds, a few interfaces and identifiers, either
  // case, time going both ways), some of other valid shapes between: after every line the record read the
  // replay's way holds what parse_candump_line() alone gives.
  const std::uint64_t seed = driftwatch::test::test_seed();
  INFO("seed " << seed);
  std::mt19937_64 g(seed);
  const char* const ifaces[] = {"vcan0", "can0", "c", "slcan0", "vcan12", "can_long1"};
  const std::uint32_t ids[] = {0x0CFF10E2, 0x0CFF11E2, 0x0CFF12E2, 0x18FF18E2, 0x0CF02AE2, 0x0CFF2080, 0x1FFFFFFF, 0x00000000};
  std::size_t in_place = 0;
  std::size_t lines = 0;
  for (int log = 0; log < 200; ++log) {
    std::string buffer;
    const auto n = static_cast<std::size_t>(20 + g() % 200);
    std::uint64_t sec = g() % 3 == 0 ? g() % 10000000000ULL : g() % 4;
    std::uint32_t usec = static_cast<std::uint32_t>(g() % 1000000);
    const char* iface = ifaces[g() % 6];
    for (std::size_t i = 0; i < n; ++i) {
      if (g() % 50 == 0) sec = g() % 10000000000ULL;
      if (g() % 40 == 0) iface = ifaces[g() % 6];
      if (g() % 3 == 0) usec = static_cast<std::uint32_t>(g() % 1000000);
      char ts[40];
      std::snprintf(ts, sizeof ts, "(%010llu.%06u) ", static_cast<unsigned long long>(sec), static_cast<unsigned>(usec));
      const bool lower = g() % 8 == 0;
      std::string line = ts + std::string(iface) + " " + hex8(ids[g() % 8], 8, lower) + "#" + hex8(g(), 16, lower);
      switch (g() % 16) {  // other valid shapes now and then
        case 0: line = ts + std::string(iface) + " " + hex8(g() & 0x7FFU, 3, lower) + "#" + hex8(g(), 16, lower); break;
        case 1: line += " T"; break;
        case 2: line = ts + std::string(iface) + " " + hex8(ids[0], 8, lower) + "#" + hex8(g(), 2 * static_cast<int>(g() % 8), lower); break;
        case 3: line = "(" + std::to_string(sec) + "." + std::string(ts).substr(12, 6) + ") " + iface + " " + hex8(ids[1], 8, lower) + "#R"; break;
        case 4: line += "\r"; break;
        default: break;
      }
      buffer += line + "\n";
    }
    InPlaceReader replay;
    CandumpRecord reference;
    std::string why;
    std::size_t at = 0;
    std::size_t ref_at = 0;
    while (at < buffer.size()) {
      const std::size_t nl = buffer.find('\n', ref_at);
      const std::string line = buffer.substr(ref_at, nl - ref_at);
      ref_at = nl + 1U;
      INFO(line);
      REQUIRE(parse_candump_line(line, reference, why));
      REQUIRE(replay.line(buffer, at));
      REQUIRE(at == ref_at);
      check_same_record(replay.rec, reference);
      ++lines;
    }
    in_place += replay.in_place;
  }
  INFO(in_place << " of " << lines << " lines in place");
  CHECK(in_place * 5U > lines);  // the in-place path is what was tested (a fifth: shapes and names vary)
}

TEST_CASE("feed.candump: every single-byte change of a line read in place is refused or read as parse_candump_line reads it",
          "[feed][candump]") {
  // After two lines that set the kept fields, every position of a third line of the repeating shape (its
  // newline included) takes every byte value: the replay's way accepts exactly what parse_candump_line()
  // accepts on the first line of the changed text, with the same record, and refuses the rest.
  const std::string warm = "(0000001234.000000) can0 0CFF10E2#0102030405060708\n(0000001234.001000) can0 0cff11e2#1112131415161718\n";
  const std::string bases[] = {"(0000001234.001000) can0 0CFF10E2#BE0200000000F819\n",
                               "(0000001234.002000) can0 0cff11e2#be0200000000f819\n"};
  std::size_t accepted_in_place = 0;
  for (const std::string& base : bases) {
    for (std::size_t pos = 0; pos < base.size(); ++pos) {
      for (int c = 0; c < 256; ++c) {
        std::string changed = base;
        changed[pos] = static_cast<char>(c);
        const std::string buffer = warm + changed + "\n";  // a changed newline merges with an empty next line
        CAPTURE(pos, c);
        InPlaceReader replay;
        CandumpRecord reference;
        std::string why;
        std::size_t at = 0;
        REQUIRE(replay.line(buffer, at));
        REQUIRE(replay.line(buffer, at));
        REQUIRE(parse_candump_line(warm.substr(0, warm.find('\n')), reference, why));
        REQUIRE(parse_candump_line(warm.substr(warm.find('\n') + 1, warm.size() - warm.find('\n') - 2), reference, why));
        const std::size_t before = replay.in_place;
        const std::string first = changed.substr(0, changed.find('\n'));
        const bool want = parse_candump_line(first, reference, why);
        const bool got = replay.line(buffer, at);
        CHECK(got == want);
        if (got && want) check_same_record(replay.rec, reference);
        if (replay.in_place != before) {
          CHECK(want);
          ++accepted_in_place;
        }
      }
    }
  }
  CHECK(accepted_in_place > 2U * 16U * 16U);  // every hex digit's other values (and more) took the in-place path
}
