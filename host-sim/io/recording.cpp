// Recording reader (see recording.hpp for the format and the LSB rule).
#include "io/recording.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "fixed/wide_arith.hpp"
#include "io/byte_source.hpp"
#include "io/decimal.hpp"
#include "io/input_error.hpp"
#include "io/sf_batch.hpp"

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

// Number of ',' in p[0, n), eight bytes at a time: after x ^ ",,,,,,,,", a byte is zero exactly where a comma
// was; ((x & 0x7f..) + 0x7f..) | x sets the high bit of every non-zero byte (no carry crosses bytes), so the
// complement's high bits mark the zero bytes (summed by one multiply). The last n mod 8 bytes one by one.
std::size_t count_commas(const char* p, std::size_t n) {
  constexpr std::uint64_t kCommas = 0x2C2C2C2C2C2C2C2CULL;
  constexpr std::uint64_t kLow7 = 0x7F7F7F7F7F7F7F7FULL;
  std::size_t count = 0;
  auto zero_bytes = [&](std::uint64_t w) {
    const std::uint64_t x = w ^ kCommas;
    const std::uint64_t t = ~(((x & kLow7) + kLow7) | x | kLow7);
    return static_cast<std::size_t>(((t >> 7U) * 0x0101010101010101ULL) >> 56U);  // the sum of the bytes' bits
  };
  std::size_t i = 0;
  for (; i + 8U <= n; i += 8U) {
    std::uint64_t w = 0;
    std::memcpy(&w, p + i, 8U);
    count += zero_bytes(w);
  }
  for (; i < n; ++i) count += p[i] == ',' ? 1U : 0U;  // (a partial memcpy into a word stalls its load)
  return count;
}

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
    r += "'" + printable(names[i]) + "'";
    if (i >= 11U && names.size() > 13U) {
      r += ", ... (" + std::to_string(names.size()) + " in all)";
      break;
    }
  }
  return r;
}

constexpr std::uint64_t kPow10U64[20] = {1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
                                         100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL,
                                         1000000000000ULL, 10000000000000ULL, 100000000000000ULL,
                                         1000000000000000ULL, 10000000000000000ULL, 100000000000000000ULL,
                                         1000000000000000000ULL, 10000000000000000000ULL};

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
  if (shift >= 0 && shift <= 19 && m <= std::numeric_limits<std::uint64_t>::max() / kPow10U64[shift]) {
    return with_sign(wide::U128{m * kPow10U64[shift], 0}, negative);  // the product fits 64 bits
  }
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
  const std::uint64_t p = kPow10U64[down];  // 10^19 < 2^64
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

// Appending storage without std::vector's growth copy, which briefly holds the old and the new buffer (up
// to twice the record): chunks of 2^23 values (64 MiB, above glibc's largest dynamic mmap threshold, so a
// freed chunk goes back to the system). take() moves the values into one exact-size vector, freeing each
// chunk once copied: the peak stays near one copy of the record plus one chunk.
class ChunkedI64 {
 public:
  static constexpr unsigned kShift = 23U;
  static constexpr std::size_t kChunk = std::size_t{1} << kShift;

  void push_back(std::int64_t v) {
    if ((size_ & (kChunk - 1U)) == 0U) chunks_.emplace_back();
    chunks_.back().push_back(v);
    ++size_;
  }
  std::size_t size() const { return size_; }
  std::int64_t operator[](std::size_t i) const { return chunks_[i >> kShift][i & (kChunk - 1U)]; }
  template <typename F>
  void for_each(F f) {
    for (std::vector<std::int64_t>& c : chunks_) {
      for (std::int64_t& v : c) f(v);
    }
  }
  std::vector<std::int64_t> take() {
    std::vector<std::int64_t> out;
    out.reserve(size_);
    for (std::vector<std::int64_t>& c : chunks_) {
      out.insert(out.end(), c.begin(), c.end());
      std::vector<std::int64_t>().swap(c);
    }
    clear();
    return out;
  }
  void clear() {
    std::vector<std::vector<std::int64_t>>().swap(chunks_);
    size_ = 0;
  }

 private:
  std::vector<std::vector<std::int64_t>> chunks_;
  std::size_t size_ = 0;
};

// 10^e as long double, exactly as std::pow(10.0L, e) gives it, from a table for the usual exponents (powl
// costs ~100 instructions per value).
long double pow10_ld(int e) {
  constexpr int kLow = -64;
  static const auto table = [] {
    std::array<long double, 129> t{};
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = std::pow(10.0L, static_cast<long double>(static_cast<int>(i) + kLow));
    return t;
  }();
  const int i = e - kLow;
  if (i >= 0 && i < static_cast<int>(table.size())) return table[static_cast<std::size_t>(i)];
  return std::pow(10.0L, static_cast<long double>(e));
}

// What one pass of parsing learns of a column, the same on the held and the streamed path: valid values,
// the finest digit place, the leading digit place, the sum of squares (for the rms), long values.
struct ColumnStats {
  std::size_t valid = 0;
  std::uint64_t long_values = 0;
  int e_min = std::numeric_limits<int>::max();
  int top = std::numeric_limits<int>::min();  // std::numeric_limits<int>::min() when every value is zero or missing
  long double sumsq = 0.0L;

  void add(const Decimal& d) {
    ++valid;
    if (d.rounded) ++long_values;
    if (d.mantissa != 0) {
      e_min = std::min(e_min, static_cast<int>(d.exponent));
      top = std::max(top, digit_count(d.mantissa) + d.exponent);
      const long double v = static_cast<long double>(d.mantissa) * pow10_ld(d.exponent);
      sumsq += v * v;
    }
  }
};

// round(mantissa * 10^k) as a signed 128-bit count for 0 <= k <= 38; false when it does not fit.
bool scaled_count(const Decimal& d, int k, Int128& out) {
  if (d.mantissa == 0) {
    out = Int128{};
    return true;
  }
  if (k < 0 || k > 38) return false;
  wide::U128 p{};
  if (!wide::checked_mul(p, wide::U128{wide::magnitude(d.mantissa), 0}, pow10_u128(k)) || (p.hi >> 63U) != 0U) return false;
  out = with_sign(p, d.mantissa < 0);
  return true;
}

bool scale_by(Int128& v, int k) { return k >= 0 && k <= 38 && wide::checked_mul(v, v, wide::from_unsigned(pow10_u128(k))); }

// The aggregates of the LSB rule's first attempt (lsb = the finest digit place), gathered in the same pass
// as ColumnStats without holding the values: they are kept as exact multiples of the finest place seen so
// far and multiplied by 10^k when a finer place arrives. lo, hi and the total of the counts come out
// exactly as choose_lsb() computes them over held values; the de-biased running sum of rate counts, whose
// bias is only known at the end, is bounded: with b0 the first count and D_k the running sum of c - b0,
// |sum_{i<=k} (c_i - b)| <= max_k |D_k| + valid * |b - b0|. When that bound already fits, choose_lsb() takes
// the same decision as from the held values without reading them again; otherwise (or when an aggregate
// leaves 128 bits) it reads them again. Costs a few 128-bit operations per value.
class RunningLsb {
 public:
  explicit RunningLsb(bool integrate) : integrate_(integrate) {}

  void add(const Decimal& d) {
    if (!ok_) return;
    Int128 c{};
    if (d.mantissa != 0) {
      if (!have_exp_) {
        exp_ = d.exponent;
        have_exp_ = true;
      } else if (d.exponent < exp_) {
        const int k = exp_ - d.exponent;
        ok_ = scale_by(lo_, k) && scale_by(hi_, k) && scale_by(total_, k) && scale_by(b0_, k) && scale_by(run_, k) &&
              scale_by(dmax_, k) && scale_by(dmin_, k);
        if (!ok_) return;
        exp_ = d.exponent;
      }
      if (!scaled_count(d, d.exponent - exp_, c)) {
        ok_ = false;
        return;
      }
    }
    if (first_) {
      lo_ = hi_ = b0_ = c;
      first_ = false;
    } else {
      if (compare(c, lo_) < 0) lo_ = c;
      if (compare(c, hi_) > 0) hi_ = c;
    }
    ok_ = wide::checked_add(total_, c);
    if (integrate_ && ok_) {
      Int128 step = c;
      ok_ = wide::checked_sub(step, b0_) && wide::checked_add(run_, step);
      if (compare(run_, dmax_) > 0) dmax_ = run_;
      if (compare(run_, dmin_) < 0) dmin_ = run_;
    }
  }

  bool ok() const { return ok_; }
  int exp10() const { return exp_; }  // the finest place seen (meaningful when a value was non-zero)
  Int128 lo() const { return lo_; }
  Int128 hi() const { return hi_; }
  Int128 total() const { return total_; }
  // An upper bound on max_k |sum_{i<=k} (c_i - bias)| (rate input), slightly enlarged so that its long double
  // value is not below the exact one.
  long double run_bound(Int128 bias, std::size_t valid) const {
    const long double d = std::max(abs_ld(dmax_), abs_ld(dmin_));
    return (d + static_cast<long double>(valid) * abs_ld(minus(bias, b0_))) * (1.0L + std::ldexp(1.0L, -40));
  }

 private:
  bool integrate_;
  bool ok_ = true;
  bool have_exp_ = false;
  bool first_ = true;
  int exp_ = 0;
  Int128 lo_{}, hi_{}, total_{}, b0_{}, run_{}, dmax_{}, dmin_{};
};

// The values of one column as they are read, held compactly: exact int64 multiples of 10^exp10, the finest
// decimal place seen so far (the stored values are rescaled by 10^k when a finer one arrives: at most 18
// times, since a non-zero value grows tenfold each time), 8 bytes per sample. Only when a value does not fit
// that way (more than 18 digits between the largest value's leading digit and the finest place) is the
// column kept as Decimal values, 16 bytes per sample. Missing samples are 0 here and kMissing in the status.
class ParsedColumn {
 public:
  std::size_t field = 0;

  void push(const Decimal& d) {
    stats_.add(d);
    if (!decimal_mode_) {
      std::int64_t v = 0;
      if (d.mantissa == 0 || fit_scaled(d, v)) {
        scaled_.push_back(v);
        return;
      }
      to_decimal_mode();
    }
    values_.push_back(d);
  }
  void push_missing() {
    if (decimal_mode_) {
      values_.push_back(Decimal{});
    } else {
      scaled_.push_back(0);
    }
  }
  std::size_t size() const { return decimal_mode_ ? values_.size() : scaled_.size(); }
  // Sample i as an exact decimal (any mantissa below 2^63; the value is exact).
  Decimal at(std::size_t i) const {
    if (decimal_mode_) return values_[i];
    Decimal d;
    d.mantissa = scaled_[i];
    d.exponent = d.mantissa == 0 ? 0 : exp10_;
    return d;
  }
  bool decimal_mode() const { return decimal_mode_; }
  // The int64 values as one vector, to be turned into the counts in place (scaled mode only; empties the store).
  std::vector<std::int64_t> take_scaled() { return scaled_.take(); }
  int scaled_exp10() const { return exp10_; }
  const ColumnStats& stats() const { return stats_; }

 private:
  // d as a multiple of 10^exp10_, refining exp10_ (and rescaling what is stored) when d is finer. False when
  // that does not fit int64.
  bool fit_scaled(const Decimal& d, std::int64_t& out) {
    constexpr std::uint64_t kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    if (!have_exp_) {
      exp10_ = d.exponent;
      have_exp_ = true;
    }
    if (d.exponent < exp10_) {
      const int k = exp10_ - d.exponent;
      if (max_abs_ != 0U) {
        if (k > 18) return false;
        const std::uint64_t f = kPow10U64[k];
        if (max_abs_ > kMax / f) return false;
        scaled_.for_each([f](std::int64_t& v) { v *= static_cast<std::int64_t>(f); });
        max_abs_ *= f;
      }
      exp10_ = d.exponent;
    }
    const int up = d.exponent - exp10_;
    std::uint64_t mag = wide::magnitude(d.mantissa);
    if (up > 18) return false;
    const std::uint64_t f = kPow10U64[up];
    if (mag > kMax / f) return false;
    mag *= f;
    max_abs_ = std::max(max_abs_, mag);
    out = d.mantissa < 0 ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
    return true;
  }
  void to_decimal_mode() {
    values_.reserve(scaled_.size() + 1U);
    for (std::size_t i = 0; i < scaled_.size(); ++i) {
      Decimal d;
      if (scaled_[i] != 0) {
        // Strip the rescaling zeros: the original mantissa had none, so this is the value as parsed.
        std::int64_t m = scaled_[i];
        int e = exp10_;
        while (m % 10 == 0) {
          m /= 10;
          ++e;
        }
        d.mantissa = m;
        d.exponent = e;
      }
      values_.push_back(d);
    }
    scaled_.clear();
    decimal_mode_ = true;
  }

  ChunkedI64 scaled_;
  std::vector<Decimal> values_;
  ColumnStats stats_;
  std::uint64_t max_abs_ = 0;
  int exp10_ = 0;
  bool have_exp_ = false;
  bool decimal_mode_ = false;
};

// The LSB rule of recording.hpp: finest exact LSB, coarsened by powers of ten only for headroom. Sets
// `q` and the angle offset (in counts). `each(f)` calls f(const Decimal&) for every valid value in row order
// (the held values, or the file read again); `fast` (may be null) is the first attempt's aggregates, which
// spare those calls when they decide it. Returns false when no decimal LSB gives representable counts
// (values beyond the range of double). The counts are computed twice per attempt (headroom, running sum)
// rather than kept as 128-bit intermediates: nothing per sample is held here.
template <typename Each>
bool choose_lsb(const ColumnStats& st, std::size_t n, const TextOptions& opt, const RunningLsb* fast, const Each& each,
                Quantisation& q, Int128& offset) {
  const std::size_t valid = st.valid;
  q.long_values = st.long_values;
  q.rms = valid > 0U ? static_cast<double>(std::sqrt(st.sumsq / static_cast<long double>(valid))) : 0.0;
  offset = Int128{};
  const int top = st.top;
  const int e_min = st.e_min;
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
  // The angle offset (lo + (hi - lo) / 2, hi - lo >= 0) and the bound it leaves.
  auto mid_range = [&](Int128 lo, Int128 hi, long double& bound) {
    const wide::U128 half_span = wide::shift_right(wide::magnitude(minus(hi, lo)), 1);
    offset = plus(lo, wide::from_unsigned(half_span));
    bound = std::max(abs_ld(minus(hi, offset)), abs_ld(minus(lo, offset)));
  };
  bool fits = false;
  bool exact = true;
  if (fast != nullptr && fast->ok() && lsb_exp == e_min && fast->exp10() == e_min) {
    // Attempt 0 from the aggregates: every value is a multiple of 10^e_min, so no remainder is dropped.
    const long double largest = std::max(abs_ld(fast->lo()), abs_ld(fast->hi()));
    long double bound = 0.0L;
    if (opt.integrate) {
      bound = std::max(fast->run_bound(rounded_mean(fast->total(), valid), valid), 2.0L * largest);
    } else {
      mid_range(fast->lo(), fast->hi(), bound);
    }
    fits = std::max(growth * bound, largest) <= limit;
    if (!fits) offset = Int128{};
  }
  for (int attempt = 0; attempt < 64 && !fits; ++attempt) {
    exact = true;
    Int128 lo{};
    Int128 hi{};
    bool first = true;
    Int128 total{};
    long double bound = 0.0L;
    long double largest = 0.0L;  // max |count|: the counts themselves must fit int64 with headroom
    each([&](const Decimal& d) {
      const Int128 c = to_counts(d, lsb_exp, exact);
      largest = std::max(largest, abs_ld(c));
      if (opt.integrate) total = plus(total, c);  // (only used there; angles may sum past 2^127)
      if (first || compare(c, lo) < 0) lo = c;
      if (first || compare(c, hi) > 0) hi = c;
      first = false;
    });
    if (opt.integrate) {
      // The estimator driver (sf_batch.hpp) integrates the rates minus their rounded mean count (a constant
      // rate adds exactly c m to every first increment and nothing to higher ones, and is added back to
      // D^1 there): the headroom is that of the de-biased running sum.
      const Int128 bias = rounded_mean(total, valid);
      Int128 run{};
      bool unused = true;
      each([&](const Decimal& d) {
        run = plus(run, minus(to_counts(d, lsb_exp, unused), bias));
        bound = std::max(bound, abs_ld(run));
      });
      bound = std::max(bound, 2.0L * largest);
    } else {
      mid_range(lo, hi, bound);
    }
    const long double need = std::max(growth * bound, largest);
    if (need <= limit) {
      fits = true;
      break;
    }
    const long double ratio = need / limit;
    lsb_exp += std::max(1, static_cast<int>(std::ceil(std::log10(ratio))));
  }
  q.exact = exact && q.long_values == 0U;
  q.lsb_exp10 = lsb_exp;
  q.coarsened = lsb_exp > e_min;
  q.lsb = static_cast<double>(std::pow(10.0L, static_cast<long double>(lsb_exp)));
  if (!fits || !std::isfinite(q.lsb) || !(q.lsb > 0.0)) return false;
  q.error_bound = q.exact ? 0.0 : 0.5 * q.lsb;
  q.rel_error_to_rms = q.rms > 0.0 ? q.error_bound / q.rms : 0.0;
  return true;
}

// The count of a valid value under the chosen LSB and offset: |c - offset| <= 2^62 (choose_lsb's fit test),
// so the low word is the value.
std::int64_t final_count(const Decimal& d, int lsb_exp, Int128 offset) {
  bool unused = true;
  return static_cast<std::int64_t>(minus(to_counts(d, lsb_exp, unused), offset).lo);
}

double offset_value(Int128 offset, int lsb_exp) {
  return static_cast<double>(wide::to_long_double(offset) * std::pow(10.0L, static_cast<long double>(lsb_exp)));
}

// The held column's counts from its values. `out.status` is filled already.
bool quantise(ParsedColumn& in, const TextOptions& opt, Column& out) {
  const std::size_t n = in.size();
  out.missing = n - in.stats().valid;
  auto is_valid = [&](std::size_t i) { return out.status[i] == sf::SampleStatus::kValid; };
  const auto each = [&](const auto& f) {
    for (std::size_t i = 0; i < n; ++i) {
      if (is_valid(i)) f(in.at(i));
    }
  };
  Int128 offset{};
  if (!choose_lsb(in.stats(), n, opt, nullptr, each, out.quant, offset)) return false;
  const int lsb_exp = out.quant.lsb_exp10;
  // The counts overwrite the held int64 values in place (element i is read before it is written).
  if (in.decimal_mode()) {
    out.counts.assign(n, 0);
  } else {
    out.counts = in.take_scaled();
  }
  if (in.stats().top == std::numeric_limits<int>::min()) {
    std::fill(out.counts.begin(), out.counts.end(), 0);
    return true;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_valid(i)) {
      out.counts[i] = 0;
      continue;
    }
    Decimal d;
    if (in.decimal_mode()) {
      d = in.at(i);
    } else {
      d.mantissa = out.counts[i];
      d.exponent = d.mantissa == 0 ? 0 : in.scaled_exp10();
    }
    out.counts[i] = final_count(d, lsb_exp, offset);
  }
  out.offset = offset_value(offset, lsb_exp);
  return true;
}

// `cut`: the line is the input's last and has no newline, so it may be a row cut short (a full disk).
const char* cut_note(bool cut) { return cut ? " (the last line has no newline: the file may be cut short)" : ""; }

[[noreturn]] void fail_at(const std::string& src, std::size_t line, std::size_t col, bool cut, const std::string& what) {
  throw InputError(src + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what + cut_note(cut));
}

// The rows of a text recording, one at a time, with only the selected cells parsed (the format and the
// errors of recording.hpp). Memory: the byte source's buffer and a few vectors the width of a row.
class TextRows {
 public:
  TextRows(const std::string& path, const TextOptions& opt) : in_(path), opt_(opt) { rec_.source = in_.name(); }

  // The next data row's selected cells, one per selected column (exponent kMissingExp for an empty cell).
  // False at the end of the input. Throws InputError naming FILE:LINE:COLUMN.
  bool next(std::vector<Decimal>& values) {
    std::string_view v;
    for (;;) {
      if (!in_.next_line(v)) return false;
      ++line_no_;
      const void* hash = v.empty() ? nullptr : std::memchr(v.data(), '#', v.size());
      if (hash != nullptr) v = v.substr(0, static_cast<std::size_t>(static_cast<const char*>(hash) - v.data()));
      std::size_t off = 0;
      if (trim(v, off).empty()) continue;
      if (!have_first_ && first_line(v)) continue;  // the header row
      break;
    }
    locate(v);
    const bool cut = in_.last_line_unterminated();
    if (fields_ != rec_.field_count) {
      throw InputError(rec_.source + ":" + std::to_string(line_no_) + ": ragged row: " + std::to_string(fields_) +
                       " field" + (fields_ == 1U ? "" : "s") + ", expected " + std::to_string(rec_.field_count) +
                       (comma_ ? " (comma-separated)" : " (whitespace-separated)") + cut_note(cut));
    }
    if (cut) {
      rec_.warnings.push_back(rec_.source + ":" + std::to_string(line_no_) +
                              ": the last line has no newline; it was read as a complete row (if the file was cut "
                              "short, its last value may have lost digits)");
    }
    values.resize(want_.size());
    for (std::size_t k = 0; k < want_.size(); ++k) {
      const Span s = spans_[want_[k]];
      std::size_t off = s.start;
      const std::string_view text = trim(v.substr(s.start, s.stop - s.start), off);
      Decimal& d = values[k];
      switch (parse_decimal(text, d)) {
        case DecimalStatus::kOk: break;
        case DecimalStatus::kEmpty: d = Decimal{0, kMissingExp, false}; break;
        case DecimalStatus::kNotANumber:
          fail_at(rec_.source, line_no_, off + 1U, cut,
                  "NaN in column '" + printable(rec_.columns[k].name) + "' (an empty cell marks a missing sample; NaN is not accepted)");
        case DecimalStatus::kInfinite:
          fail_at(rec_.source, line_no_, off + 1U, cut, "infinite value '" + printable(text) + "' in column '" +
                                                          printable(rec_.columns[k].name) + "'");
        case DecimalStatus::kOutOfRange:
          fail_at(rec_.source, line_no_, off + 1U, cut, "exponent out of range in '" + printable(text) + "'");
        case DecimalStatus::kInvalid:
          fail_at(rec_.source, line_no_, off + 1U, cut, "non-numeric value '" + printable(text) + "' in column '" +
                                                          printable(rec_.columns[k].name) + "'");
      }
    }
    ++rec_.rows;
    return true;
  }

  // After the last row: the errors of an input without data.
  void finish() const {
    if (!have_first_) throw InputError(rec_.source + ": no data (the file is empty or has only comments)");
    if (rec_.rows == 0U) {
      throw InputError(rec_.source + ": no data rows after the header (line " + std::to_string(header_line_) + ")");
    }
  }

  Recording& recording() { return rec_; }
  std::size_t selected() const { return want_.size(); }

 private:
  struct Span {
    std::size_t start;
    std::size_t stop;
  };

  // The first non-comment line decides the separator and whether it is a header; true when it is one.
  bool first_line(std::string_view v) {
    comma_ = v.find(',') != std::string_view::npos;
    std::vector<Cell> cells;
    split(v, comma_, cells);
    have_first_ = true;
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
    const bool header = any_text && !any_value;
    if (header) {
      for (const Cell& c : cells) rec_.header.push_back(unquote(c.text));
      header_line_ = line_no_;
    }
    resolve(cells.size());
    return header;
  }

  // Cell boundaries (untrimmed for comma-separated rows), without copying or parsing any cell.
  // Comma-separated: the spans up to the last selected field, then the remaining commas only counted
  // (`fields_` is the row's cell count).
  void locate(std::string_view line) {
    const char* p = line.data();
    const std::size_t n = line.size();
    if (comma_) {
      // Written in place, the same slots row after row (a push_back per span costs a tenth of the reading).
      if (spans_.size() <= last_want_) spans_.resize(last_want_ + 1U);
      Span* const out = spans_.data();
      std::size_t k = 0;
      std::size_t start = 0;
      for (;;) {
        std::size_t stop = start;
        while (stop < n && p[stop] != ',') ++stop;
        out[k].start = start;
        out[k].stop = stop;
        ++k;
        if (stop == n) break;
        start = stop + 1U;
        if (k > last_want_) {
          fields_ = k + count_commas(p + start, n - start) + 1U;
          return;
        }
      }
      fields_ = k;
      return;
    }
    spans_.clear();
    std::size_t i = 0;
    while (i < n) {
      while (i < n && is_blank(p[i])) ++i;
      if (i >= n) break;
      const std::size_t s = i;
      while (i < n && !is_blank(p[i])) ++i;
      spans_.push_back(Span{s, i});
    }
    fields_ = spans_.size();
  }

  void resolve(std::size_t fields) {
    rec_.field_count = fields;
    std::vector<std::string> names = rec_.header;
    if (names.empty()) {
      for (std::size_t i = 0; i < fields; ++i) names.push_back("column " + std::to_string(i));
    }
    if (opt_.columns.empty()) {
      if (fields != 1U) {
        throw InputError(rec_.source + ": " + std::to_string(fields) + " columns (" + join_names(names) +
                         "); choose one with --column NAME|INDEX");
      }
      want_.push_back(0);
    }
    for (const std::string& sel : opt_.columns) {
      auto it = std::find(rec_.header.begin(), rec_.header.end(), sel);
      const auto again = it == rec_.header.end() ? it : std::find(it + 1, rec_.header.end(), sel);
      if (again != rec_.header.end()) {
        throw InputError(rec_.source + ":" + std::to_string(header_line_) + ": column name '" + printable(sel) +
                         "' appears more than once in the header (columns " + std::to_string(it - rec_.header.begin()) +
                         " and " + std::to_string(again - rec_.header.begin()) + "); select by 0-based index");
      }
      if (it != rec_.header.end()) {
        want_.push_back(static_cast<std::size_t>(it - rec_.header.begin()));
        continue;
      }
      if (all_digits(sel)) {
        const std::size_t idx = sel.size() > 9U ? fields : static_cast<std::size_t>(std::stoul(sel));
        if (idx >= fields) {
          throw InputError(rec_.source + ": column index " + sel + " out of range: the file has " +
                           std::to_string(fields) + " column" + (fields == 1U ? "" : "s") + " (0.." +
                           std::to_string(fields - 1U) + ")");
        }
        want_.push_back(idx);
        continue;
      }
      if (rec_.header.empty()) {
        throw InputError(rec_.source + ": unknown column '" + printable(sel) +
                         "': the file has no header row; select by 0-based index 0.." + std::to_string(fields - 1U));
      }
      throw InputError(rec_.source + ":" + std::to_string(header_line_) + ": unknown column '" + printable(sel) +
                       "'; the header names " + join_names(rec_.header));
    }
    for (std::size_t w : want_) last_want_ = std::max(last_want_, w);
    for (std::size_t w : want_) {
      Column c;
      c.index = w;
      c.name = names[w];
      rec_.columns.push_back(std::move(c));
    }
  }

  ByteSource in_;
  const TextOptions& opt_;
  Recording rec_;
  std::vector<std::size_t> want_;  // field index per selected column
  std::vector<Span> spans_;
  std::size_t last_want_ = 0;  // the largest selected field index
  std::size_t fields_ = 0;     // cells in the current row
  std::size_t line_no_ = 0;
  std::size_t header_line_ = 0;
  bool comma_ = false;
  bool have_first_ = false;
};

[[noreturn]] void beyond_double_range(const Recording& rec, std::size_t k) {
  throw InputError(rec.source + ": column '" + printable(rec.columns[k].name) +
                   "': values outside the range of double precision; no decimal LSB represents them");
}
[[noreturn]] void no_values(const Recording& rec, std::size_t k) {
  throw InputError(rec.source + ": column '" + printable(rec.columns[k].name) + "' has no values (every cell is empty)");
}

}  // namespace

Recording read_text(const std::string& path, const TextOptions& opt) {
  TextOptions with_time = opt;
  if (!opt.time_column.empty()) {
    if (opt.columns.empty()) throw InputError("a time column needs the sample column named too (--column NAME|INDEX)");
    with_time.columns.push_back(opt.time_column);
  }
  TextRows rows(path, with_time);
  std::vector<ParsedColumn> cols;
  std::vector<Decimal> values;
  while (rows.next(values)) {
    Recording& rec = rows.recording();
    if (cols.empty()) cols.resize(values.size());
    for (std::size_t k = 0; k < cols.size(); ++k) {
      if (values[k].exponent == kMissingExp) {
        cols[k].push_missing();
        rec.columns[k].status.push_back(sf::SampleStatus::kMissing);
      } else {
        cols[k].push(values[k]);
        rec.columns[k].status.push_back(sf::SampleStatus::kValid);
      }
    }
  }
  rows.finish();
  Recording& rec = rows.recording();
  TextOptions time_opt;  // timestamps: exact differences (angle kind, first order)
  time_opt.max_order = 1;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    const bool is_time = k == opt.columns.size() && !opt.time_column.empty();
    if (!quantise(cols[k], is_time ? time_opt : opt, rec.columns[k])) beyond_double_range(rec, k);
    if (rec.columns[k].missing == rec.rows) no_values(rec, k);
  }
  if (!opt.time_column.empty()) {
    rec.time.push_back(std::move(rec.columns.back()));
    rec.columns.pop_back();
  }
  return std::move(rec);
}

TextScan scan_text(const std::string& path, const TextOptions& opt) {
  if (opt.columns.size() > 1U) throw InputError("scan_text reads one column");
  TextScan scan;
  ColumnStats st;
  RunningLsb fast(opt.integrate);
  {
    TextRows rows(path, opt);
    std::vector<Decimal> values;
    while (rows.next(values)) {
      if (values[0].exponent == kMissingExp) continue;
      st.add(values[0]);
      fast.add(values[0]);
    }
    rows.finish();
    scan.rec = std::move(rows.recording());
  }
  Recording& rec = scan.rec;
  Column& col = rec.columns.front();
  col.missing = rec.rows - st.valid;
  // Each further pass reads the file again (only when the aggregates do not decide the LSB).
  const auto each = [&](const auto& f) {
    ++scan.passes;
    TextRows again(path, opt);
    std::vector<Decimal> values;
    while (again.next(values)) {
      if (values[0].exponent != kMissingExp) f(values[0]);
    }
    if (again.recording().rows != rec.rows) {
      throw InputError(rec.source + ": changed while it was read (" + std::to_string(rec.rows) + " rows, then " +
                       std::to_string(again.recording().rows) + ")");
    }
  };
  Int128 offset{};
  if (!choose_lsb(st, rec.rows, opt, &fast, each, col.quant, offset)) beyond_double_range(rec, 0);
  if (col.missing == rec.rows) no_values(rec, 0);
  scan.lsb_exp10 = col.quant.lsb_exp10;
  scan.offset_counts = offset;
  col.offset = st.top == std::numeric_limits<int>::min() ? 0.0 : offset_value(offset, scan.lsb_exp10);
  if (opt.integrate && st.top != std::numeric_limits<int>::min()) {
    if (fast.ok() && col.quant.lsb_exp10 == fast.exp10()) {
      // The counts are the aggregates' own (offset 0 for rate input, LSB = their place): |count| <= 2^62.
      scan.rate_bias_counts = RateBias(fast.total(), st.valid, static_cast<std::int64_t>(fast.lo().lo),
                                       static_cast<std::int64_t>(fast.hi().lo))
                                  .counts();
    } else {
      RateBias b;
      each([&](const Decimal& d) { b.add(final_count(d, scan.lsb_exp10, offset)); });
      scan.rate_bias_counts = b.counts();
    }
  }
  return scan;
}

void read_text_blocks(const std::string& path, const TextOptions& opt, const TextScan& scan,
                      const std::function<void(const std::int64_t*, const sf::SampleStatus*, std::size_t)>& block) {
  TextRows rows(path, opt);
  std::vector<Decimal> values;
  constexpr std::size_t kBlock = 16384;
  std::vector<std::int64_t> counts(kBlock);
  std::vector<sf::SampleStatus> status(kBlock);
  std::size_t fill = 0;
  bool all_valid = true;
  auto flush = [&]() {
    block(counts.data(), all_valid ? nullptr : status.data(), fill);
    fill = 0;
    all_valid = true;
  };
  while (rows.next(values)) {
    if (rows.recording().rows > scan.rec.rows) break;
    const Decimal& d = values[0];
    if (d.exponent == kMissingExp) {
      counts[fill] = 0;
      status[fill] = sf::SampleStatus::kMissing;
      all_valid = false;
    } else {
      counts[fill] = final_count(d, scan.lsb_exp10, scan.offset_counts);
      status[fill] = sf::SampleStatus::kValid;
    }
    if (++fill == kBlock) flush();
  }
  if (fill > 0U) flush();
  if (rows.recording().rows != scan.rec.rows) {
    throw InputError(scan.rec.source + ": changed while it was read (" + std::to_string(scan.rec.rows) + " rows, then " +
                     std::to_string(rows.recording().rows) + ")");
  }
}

bool noise_free(const Column& col, bool rate_kind) {
  const std::size_t n = col.counts.size();
  auto ok = [&](std::size_t i) { return col.status[i] == sf::SampleStatus::kValid; };
  bool have = false;
  std::int64_t first = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!ok(i)) continue;
    if (rate_kind) {
      if (!have) first = col.counts[i];
      if (col.counts[i] != first) return false;
      have = true;
    } else if (i >= 2U && ok(i - 1U) && ok(i - 2U)) {
      // (c_i - c_{i-1}) - (c_{i-1} - c_{i-2}) in 128 bits: counts span up to 2^63.
      wide::I128 d2 = wide::from_int64(col.counts[i]);
      (void)wide::checked_sub(d2, wide::from_int64(col.counts[i - 1U]));
      (void)wide::checked_sub(d2, wide::from_int64(col.counts[i - 1U]));
      (void)wide::checked_add(d2, wide::from_int64(col.counts[i - 2U]));
      if (compare(d2, Int128{}) != 0) return false;
      have = true;
    }
  }
  return have;
}

void read_i32le_blocks(const std::string& path, const std::function<void(const std::int32_t*, std::size_t)>& block,
                       std::string* source) {
  ByteSource in(path);
  if (source != nullptr) *source = in.name();
  // One chunk of the byte source per read: zlib then reads a plain file straight into it (no copy).
  constexpr std::size_t kValues = ByteSource::kChunkBytes / 4U;
  std::vector<std::int32_t> values(kValues);
  std::vector<unsigned char> bytes;
  constexpr bool kLittle = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  if (!kLittle) bytes.resize(ByteSource::kChunkBytes);
  std::size_t total = 0;
  for (;;) {
    unsigned char* buf = kLittle ? reinterpret_cast<unsigned char*>(values.data()) : bytes.data();
    const std::size_t got = in.read(buf, ByteSource::kChunkBytes);
    if (got == 0U) break;
    total += got;
    if (got % 4U != 0U) {
      // read() fills the buffer except at the end, so `total` is the whole size here.
      throw InputError(in.name() + ": " + std::to_string(total) + " bytes is not a whole number of int32 samples (--binary i32le)");
    }
    if (!kLittle) {
      for (std::size_t i = 0; i < got; i += 4U) {
        const std::uint32_t u = static_cast<std::uint32_t>(buf[i]) | (static_cast<std::uint32_t>(buf[i + 1U]) << 8U) |
                                (static_cast<std::uint32_t>(buf[i + 2U]) << 16U) | (static_cast<std::uint32_t>(buf[i + 3U]) << 24U);
        std::memcpy(&values[i / 4U], &u, sizeof u);
      }
    }
    block(values.data(), got / 4U);
  }
  if (total == 0U) throw InputError(in.name() + ": no data (empty file)");
}

Recording read_binary_i32le(const std::string& path, double lsb) {
  if (!(lsb > 0.0) || !std::isfinite(lsb)) throw InputError("--lsb must be a positive finite number");
  Recording rec;
  rec.field_count = 1;
  Column col;
  col.name = "i32le";
  col.quant.lsb = lsb;
  col.quant.exact = true;
  I32Rms rms;
  read_i32le_blocks(
      path,
      [&](const std::int32_t* v, std::size_t n) {
        col.counts.insert(col.counts.end(), v, v + n);
        rms.add(v, n);
      },
      &rec.source);
  col.status.assign(col.counts.size(), sf::SampleStatus::kValid);
  col.quant.rms = rms.rms(lsb);
  rec.rows = col.counts.size();
  rec.columns.push_back(std::move(col));
  return rec;
}

}  // namespace driftwatch::io
