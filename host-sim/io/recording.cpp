// Recording reader (see recording.hpp for the format and the LSB rule).
#include "io/recording.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "fixed/wide_arith.hpp"
#include "io/byte_source.hpp"
#include "io/decimal.hpp"
#include "io/input_error.hpp"

namespace driftwatch::io {

namespace {

// Exact counts in 128 bits on every target (32-bit ARM has no __int128): core/fixed's two-word values.
using Int128 = wide::I128;
using wide::compare;

constexpr std::int32_t kMissingExp = std::numeric_limits<std::int32_t>::min();

struct Cell {
  std::string_view text;
  std::size_t column;  // 1-based character column of the cell's start
};

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s, std::size_t& offset) {
  while (!s.empty() && is_blank(s.front())) {
    s.remove_prefix(1);
    ++offset;
  }
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

void split(std::string_view line, bool comma, std::vector<Cell>& out) {
  out.clear();
  if (comma) {
    std::size_t start = 0;
    for (;;) {
      const std::size_t end = line.find(',', start);
      const std::size_t stop = end == std::string_view::npos ? line.size() : end;
      std::size_t off = start;
      const std::string_view cell = trim(line.substr(start, stop - start), off);
      out.push_back(Cell{cell, off + 1U});
      if (end == std::string_view::npos) break;
      start = end + 1U;
    }
  } else {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      if (i >= line.size()) break;
      const std::size_t s = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      out.push_back(Cell{line.substr(s, i - s), s + 1U});
    }
  }
}

std::string unquote(std::string_view s) {
  if (s.size() >= 2U && ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\''))) {
    s = s.substr(1, s.size() - 2U);
  }
  return std::string(s);
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string join_names(const std::vector<std::string>& names) {
  std::string r;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0U) r += ", ";
    r += "'" + names[i] + "'";
    if (i >= 11U && names.size() > 13U) {
      r += ", ... (" + std::to_string(names.size()) + " in all)";
      break;
    }
  }
  return r;
}

// 10^k, 0 <= k <= 38 (10^38 < 2^127).
wide::U128 pow10_u128(int k) {
  static const auto table = [] {
    std::array<wide::U128, 39> t{};
    t[0] = wide::U128{1, 0};
    for (std::size_t i = 1; i < t.size(); ++i) (void)wide::checked_mul(t[i], t[i - 1], wide::U128{10, 0});
    return t;
  }();
  return table[static_cast<std::size_t>(k)];
}

// +-magnitude, for magnitudes below 2^127.
Int128 with_sign(wide::U128 magnitude, bool negative) {
  const wide::U128 bits = negative ? wide::negate_bits(magnitude) : magnitude;
  return Int128{bits.lo, static_cast<std::int64_t>(bits.hi)};
}

// round(mantissa * 10^(exp - lsb_exp)), half away from zero; `exact` cleared when a remainder is dropped.
// Caller guarantees |result| < 10^37 (so the product below never overflows: 10^37 < 2^127).
Int128 to_counts(const Decimal& d, int lsb_exp, bool& exact) {
  if (d.mantissa == 0) return Int128{};
  const bool negative = d.mantissa < 0;
  const std::uint64_t m = wide::magnitude(d.mantissa);
  const int shift = d.exponent - lsb_exp;
  if (shift >= 0) {
    wide::U128 p{};
    (void)wide::checked_mul(p, wide::U128{m, 0}, pow10_u128(std::min(shift, 38)));
    return with_sign(p, negative);
  }
  const int down = -shift;
  if (down > 19) {  // |mantissa| < 10^18 < half of 10^down
    exact = false;
    return Int128{};
  }
  const std::uint64_t p = pow10_u128(down).lo;  // 10^19 < 2^64
  std::uint64_t q = m / p;
  const std::uint64_t r = m % p;
  if (r != 0U) exact = false;
  if (r >= p - r) ++q;  // 2 r >= p, without overflowing 64 bits
  return with_sign(wide::U128{q, 0}, negative);
}

long double abs_ld(Int128 v) { return wide::to_long_double(wide::magnitude(v)); }

Int128 plus(Int128 a, Int128 b) {
  (void)wide::checked_add(a, b);  // the LSB rule keeps every sum below 10^37 (see quantise)
  return a;
}
Int128 minus(Int128 a, Int128 b) {
  (void)wide::checked_sub(a, b);
  return a;
}

// round(total / n), half away from zero: the rule of sf_batch.cpp's rate bias (same result for the same counts).
Int128 rounded_mean(Int128 total, std::size_t n) {
  if (n == 0U) return Int128{};
  const std::uint64_t d = n;
  std::uint64_t rem = 0;
  wide::U128 q = wide::divmod(wide::magnitude(total), d, rem);
  if (rem >= d - rem) (void)wide::add(q, wide::U128{1, 0});  // 2 rem >= d
  return with_sign(q, wide::is_negative(total));
}

struct ParsedColumn {
  std::size_t field = 0;
  std::vector<Decimal> values;  // exponent kMissingExp marks a missing sample
};

// The LSB rule of recording.hpp: finest exact LSB, coarsened by powers of ten only for headroom.
// Returns false when no decimal LSB gives representable counts (values beyond the range of double).
bool quantise(const ParsedColumn& in, const TextOptions& opt, Column& out) {
  const std::size_t n = in.values.size();
  int e_min = std::numeric_limits<int>::max();
  int top = std::numeric_limits<int>::min();
  long double sumsq = 0.0L;
  std::size_t valid = 0;
  Quantisation& q = out.quant;
  for (const Decimal& d : in.values) {
    if (d.exponent == kMissingExp) continue;
    ++valid;
    if (d.rounded) ++q.long_values;
    if (d.mantissa == 0) continue;
    e_min = std::min(e_min, static_cast<int>(d.exponent));
    top = std::max(top, digit_count(d.mantissa) + d.exponent);
    const long double v = static_cast<long double>(d.mantissa) * std::pow(10.0L, static_cast<long double>(d.exponent));
    sumsq += v * v;
  }
  out.counts.assign(n, 0);
  out.status.assign(n, sf::SampleStatus::kValid);
  out.missing = n - valid;
  for (std::size_t i = 0; i < n; ++i) {
    if (in.values[i].exponent == kMissingExp) out.status[i] = sf::SampleStatus::kMissing;
  }
  q.rms = valid > 0U ? static_cast<double>(std::sqrt(sumsq / static_cast<long double>(valid))) : 0.0;
  if (top == std::numeric_limits<int>::min()) {  // all zero (or all missing)
    q.lsb_exp10 = 0;
    q.finest_exp10 = 0;
    q.lsb = 1.0;
    q.exact = q.long_values == 0U;
    return true;
  }
  q.finest_exp10 = e_min;
  // Integer headroom of Int128 for the counts (and their running sum for rate input): < 10^36.
  const int sum_digits = opt.integrate ? digit_count(static_cast<std::int64_t>(n) + 1) : 0;
  int lsb_exp = std::max(e_min, top - 36 + sum_digits);
  const std::uint64_t points = opt.integrate ? n + 1U : n;
  const long double growth = std::ldexp(1.0L, static_cast<int>(std::min(opt.max_order, 60U)));
  const long double limit =
      std::min(std::ldexp(1.0L, 62), std::ldexp(1.0L, 63) / std::sqrt(static_cast<long double>(std::max<std::uint64_t>(points, 1U))));
  std::vector<Int128> c(n, Int128{});
  Int128 offset{};
  bool fits = false;
  for (int attempt = 0; attempt < 64 && !fits; ++attempt) {
    bool exact = true;
    Int128 lo{};
    Int128 hi{};
    bool first = true;
    Int128 total{};
    long double bound = 0.0L;
    long double largest = 0.0L;  // max |count|: the counts themselves must fit int64 with headroom
    for (std::size_t i = 0; i < n; ++i) {
      const Decimal& d = in.values[i];
      if (d.exponent == kMissingExp) continue;
      c[i] = to_counts(d, lsb_exp, exact);
      largest = std::max(largest, abs_ld(c[i]));
      if (opt.integrate) total = plus(total, c[i]);  // (only used there; angles may sum past 2^127)
      if (first || compare(c[i], lo) < 0) lo = c[i];
      if (first || compare(c[i], hi) > 0) hi = c[i];
      first = false;
    }
    if (opt.integrate) {
      // The estimator driver (sf_batch.hpp) integrates the rates minus their rounded mean count (a constant
      // rate adds exactly c m to every first increment and nothing to higher ones, and is added back to
      // D^1 there): the headroom is that of the de-biased running sum.
      const Int128 bias = rounded_mean(total, valid);
      Int128 run{};
      for (std::size_t i = 0; i < n; ++i) {
        if (in.values[i].exponent == kMissingExp) continue;
        run = plus(run, minus(c[i], bias));
        bound = std::max(bound, abs_ld(run));
      }
      bound = std::max(bound, 2.0L * largest);
    } else {
      // lo + (hi - lo) / 2, with hi - lo >= 0
      const wide::U128 half_span = wide::shift_right(wide::magnitude(minus(hi, lo)), 1);
      offset = plus(lo, wide::from_unsigned(half_span));
      bound = std::max(abs_ld(minus(hi, offset)), abs_ld(minus(lo, offset)));
    }
    const long double need = std::max(growth * bound, largest);
    if (need <= limit) {
      q.exact = exact && q.long_values == 0U;
      fits = true;
      break;
    }
    const long double ratio = need / limit;
    lsb_exp += std::max(1, static_cast<int>(std::ceil(std::log10(ratio))));
  }
  q.lsb_exp10 = lsb_exp;
  q.coarsened = lsb_exp > e_min;
  q.lsb = static_cast<double>(std::pow(10.0L, static_cast<long double>(lsb_exp)));
  if (!fits || !std::isfinite(q.lsb) || !(q.lsb > 0.0)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    // |c - offset| <= 2^62 here (the fit test above): the low word is the value.
    if (out.status[i] == sf::SampleStatus::kValid) out.counts[i] = static_cast<std::int64_t>(minus(c[i], offset).lo);
  }
  out.offset = static_cast<double>(wide::to_long_double(offset) * std::pow(10.0L, static_cast<long double>(lsb_exp)));
  q.error_bound = q.exact ? 0.0 : 0.5 * q.lsb;
  q.rel_error_to_rms = q.rms > 0.0 ? q.error_bound / q.rms : 0.0;
  return true;
}

[[noreturn]] void fail_at(const std::string& src, std::size_t line, std::size_t col, const std::string& what) {
  throw InputError(src + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what);
}

}  // namespace

Recording read_text(const std::string& path, const TextOptions& opt) {
  ByteSource in(path);
  Recording rec;
  rec.source = in.name();
  std::string line;
  std::vector<Cell> cells;
  std::size_t line_no = 0;
  bool comma = false;
  bool have_first = false;
  std::vector<ParsedColumn> cols;
  std::vector<std::size_t> want;  // field index per requested column
  std::size_t header_line = 0;

  auto resolve = [&](std::size_t fields) {
    rec.field_count = fields;
    std::vector<std::string> names = rec.header;
    if (names.empty()) {
      for (std::size_t i = 0; i < fields; ++i) names.push_back("column " + std::to_string(i));
    }
    if (opt.columns.empty()) {
      if (fields != 1U) {
        throw InputError(rec.source + ": " + std::to_string(fields) + " columns (" + join_names(names) +
                         "); choose one with --column NAME|INDEX");
      }
      want.push_back(0);
    }
    for (const std::string& sel : opt.columns) {
      auto it = std::find(rec.header.begin(), rec.header.end(), sel);
      if (it != rec.header.end()) {
        want.push_back(static_cast<std::size_t>(it - rec.header.begin()));
        continue;
      }
      if (all_digits(sel)) {
        const std::size_t idx = sel.size() > 9U ? fields : static_cast<std::size_t>(std::stoul(sel));
        if (idx >= fields) {
          throw InputError(rec.source + ": column index " + sel + " out of range: the file has " +
                           std::to_string(fields) + " column" + (fields == 1U ? "" : "s") + " (0.." +
                           std::to_string(fields - 1U) + ")");
        }
        want.push_back(idx);
        continue;
      }
      if (rec.header.empty()) {
        throw InputError(rec.source + ": unknown column '" + sel + "': the file has no header row; select by 0-based index 0.." +
                         std::to_string(fields - 1U));
      }
      throw InputError(rec.source + ":" + std::to_string(header_line) + ": unknown column '" + sel +
                       "'; the header names " + join_names(rec.header));
    }
    for (std::size_t w : want) {
      ParsedColumn pc;
      pc.field = w;
      cols.push_back(std::move(pc));
      Column c;
      c.index = w;
      c.name = names[w];
      rec.columns.push_back(std::move(c));
    }
  };

  while (in.next_line(line)) {
    ++line_no;
    std::string_view v(line);
    const std::size_t hash = v.find('#');
    if (hash != std::string_view::npos) v = v.substr(0, hash);
    std::size_t off = 0;
    if (trim(v, off).empty()) continue;
    if (!have_first) {
      comma = v.find(',') != std::string_view::npos;
      split(v, comma, cells);
      have_first = true;
      // A header row: no cell is a number (or nan/inf), at least one is text; empty cells (a trailing
      // comma, an unnamed index column) do not decide.
      bool any_text = false;
      bool any_value = false;
      for (const Cell& c : cells) {
        Decimal d;
        const DecimalStatus st = parse_decimal(c.text, d);
        if (st == DecimalStatus::kInvalid) any_text = true;
        if (st != DecimalStatus::kInvalid && st != DecimalStatus::kEmpty) any_value = true;
      }
      if (any_text && !any_value) {
        for (const Cell& c : cells) rec.header.push_back(unquote(c.text));
        header_line = line_no;
        resolve(cells.size());
        continue;
      }
      resolve(cells.size());
    } else {
      split(v, comma, cells);
    }
    if (cells.size() != rec.field_count) {
      throw InputError(rec.source + ":" + std::to_string(line_no) + ": ragged row: " + std::to_string(cells.size()) +
                       " field" + (cells.size() == 1U ? "" : "s") + ", expected " + std::to_string(rec.field_count) +
                       (comma ? " (comma-separated)" : " (whitespace-separated)"));
    }
    for (std::size_t k = 0; k < cols.size(); ++k) {
      const Cell& cell = cells[cols[k].field];
      Decimal d;
      switch (parse_decimal(cell.text, d)) {
        case DecimalStatus::kOk: break;
        case DecimalStatus::kEmpty: d.exponent = kMissingExp; break;
        case DecimalStatus::kNotANumber:
          fail_at(rec.source, line_no, cell.column,
                  "NaN in column '" + rec.columns[k].name + "' (an empty cell marks a missing sample; NaN is not accepted)");
        case DecimalStatus::kInfinite:
          fail_at(rec.source, line_no, cell.column, "infinite value '" + std::string(cell.text) + "' in column '" +
                                                        rec.columns[k].name + "'");
        case DecimalStatus::kOutOfRange:
          fail_at(rec.source, line_no, cell.column, "exponent out of range in '" + std::string(cell.text) + "'");
        case DecimalStatus::kInvalid:
          fail_at(rec.source, line_no, cell.column, "non-numeric value '" + std::string(cell.text) + "' in column '" +
                                                        rec.columns[k].name + "'");
      }
      cols[k].values.push_back(d);
    }
    ++rec.rows;
  }
  if (!have_first) throw InputError(rec.source + ": no data (the file is empty or has only comments)");
  if (rec.rows == 0U) throw InputError(rec.source + ": no data rows after the header (line " + std::to_string(header_line) + ")");
  for (std::size_t k = 0; k < cols.size(); ++k) {
    if (!quantise(cols[k], opt, rec.columns[k])) {
      throw InputError(rec.source + ": column '" + rec.columns[k].name +
                       "': values outside the range of double precision; no decimal LSB represents them");
    }
    if (rec.columns[k].missing == rec.rows) {
      throw InputError(rec.source + ": column '" + rec.columns[k].name + "' has no values (every cell is empty)");
    }
  }
  return rec;
}

Recording read_binary_i32le(const std::string& path, double lsb) {
  if (!(lsb > 0.0) || !std::isfinite(lsb)) throw InputError("--lsb must be a positive finite number");
  ByteSource in(path);
  Recording rec;
  rec.source = in.name();
  rec.field_count = 1;
  Column col;
  col.name = "i32le";
  col.quant.lsb = lsb;
  col.quant.exact = true;
  unsigned char buf[1U << 16];
  std::size_t total = 0;
  double sumsq = 0.0;
  for (;;) {
    const std::size_t got = in.read(buf, sizeof buf);
    if (got == 0U) break;
    total += got;
    if (got % 4U != 0U) {
      // read() fills the buffer except at the end, so `total` is the whole size here.
      throw InputError(rec.source + ": " + std::to_string(total) + " bytes is not a whole number of int32 samples (--binary i32le)");
    }
    for (std::size_t i = 0; i < got; i += 4U) {
      const std::uint32_t u = static_cast<std::uint32_t>(buf[i]) | (static_cast<std::uint32_t>(buf[i + 1U]) << 8U) |
                              (static_cast<std::uint32_t>(buf[i + 2U]) << 16U) | (static_cast<std::uint32_t>(buf[i + 3U]) << 24U);
      std::int32_t v = 0;
      std::memcpy(&v, &u, sizeof v);
      col.counts.push_back(v);
      const double x = static_cast<double>(v) * lsb;
      sumsq += x * x;
    }
  }
  if (col.counts.empty()) throw InputError(rec.source + ": no data (empty file)");
  col.status.assign(col.counts.size(), sf::SampleStatus::kValid);
  col.quant.rms = std::sqrt(sumsq / static_cast<double>(col.counts.size()));
  rec.rows = col.counts.size();
  rec.columns.push_back(std::move(col));
  return rec;
}

}  // namespace driftwatch::io
