// The recording reader: exact decimal parsing, the LSB rule (finest exact decimal LSB, coarsened only for
// int64 headroom, with the reported error bound), header/column selection, missing cells, .gz input.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>
#include <unistd.h>
#include <zlib.h>

#include "io/byte_source.hpp"
#include "io/decimal.hpp"
#include "io/input_error.hpp"
#include "io/recording.hpp"
#include "io/sf_batch.hpp"

using driftwatch::io::Decimal;
using driftwatch::io::DecimalStatus;
using driftwatch::io::parse_decimal;

namespace {
std::string temp_file(const std::string& content, const std::string& suffix = ".txt") {
  char tmpl[] = "/tmp/driftwatch_reader_XXXXXX";
  const int fd = mkstemp(tmpl);
  REQUIRE(fd >= 0);
  close(fd);
  std::remove(tmpl);
  const std::string p = std::string(tmpl) + suffix;
  std::ofstream(p, std::ios::binary) << content;
  return p;
}

Decimal dec(const char* s) {
  Decimal d;
  REQUIRE(parse_decimal(s, d) == DecimalStatus::kOk);
  return d;
}
}  // namespace

TEST_CASE("decimal: mantissa and exponent of the last significant digit, never via double", "[io][decimal]") {
  CHECK(dec("0.05").mantissa == 5);
  CHECK(dec("0.05").exponent == -2);
  CHECK(dec("-0.050").mantissa == -5);
  CHECK(dec("-0.050").exponent == -2);
  CHECK(dec("1200").mantissa == 12);
  CHECK(dec("1200").exponent == 2);
  CHECK(dec("+2.76845904000198E-007").mantissa == 276845904000198);
  CHECK(dec("+2.76845904000198E-007").exponent == -21);
  CHECK(dec(".5").mantissa == 5);
  CHECK(dec("5.").exponent == 0);
  CHECK(dec("0.00000001010400").mantissa == 10104);
  CHECK(dec("0.00000001010400").exponent == -12);
  CHECK(dec("0").mantissa == 0);
  CHECK(dec(" 7 ").mantissa == 7);
  // 17 significant digits as printed for the NBS14 1000-point set: kept exactly.
  CHECK(dec("0.099567935382746137").mantissa == 99567935382746137);
  CHECK(dec("0.099567935382746137").exponent == -18);
  // More than 18 digits: rounded half away from zero at the 18th and flagged.
  const Decimal l = dec("1.2345678901234567891");
  CHECK(l.mantissa == 123456789012345679);
  CHECK(l.exponent == -17);
  CHECK(l.rounded);
  Decimal d;
  CHECK(parse_decimal("", d) == DecimalStatus::kEmpty);
  CHECK(parse_decimal("  ", d) == DecimalStatus::kEmpty);
  CHECK(parse_decimal("NaN", d) == DecimalStatus::kNotANumber);
  CHECK(parse_decimal("-inf", d) == DecimalStatus::kInfinite);
  CHECK(parse_decimal("Infinity", d) == DecimalStatus::kInfinite);
  CHECK(parse_decimal("1e", d) == DecimalStatus::kInvalid);
  CHECK(parse_decimal("1.2.3", d) == DecimalStatus::kInvalid);
  CHECK(parse_decimal("0x10", d) == DecimalStatus::kInvalid);
  CHECK(parse_decimal("-", d) == DecimalStatus::kInvalid);
  CHECK(parse_decimal("1e999999", d) == DecimalStatus::kOutOfRange);
}

TEST_CASE("decimal: random printed doubles parse to the value strtod reads", "[io][decimal][property]") {
  const std::uint32_t seed = std::random_device{}();
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> mant(-10.0, 10.0);
  std::uniform_int_distribution<int> ex(-30, 30);
  std::uniform_int_distribution<int> digits(1, 17);
  for (int i = 0; i < 20000; ++i) {
    char buf[64];
    const double v = mant(rng) * std::pow(10.0, ex(rng));
    std::snprintf(buf, sizeof buf, "%.*e", digits(rng) - 1, v);
    CAPTURE(buf);
    Decimal d;
    REQUIRE(parse_decimal(buf, d) == DecimalStatus::kOk);
    const long double back = static_cast<long double>(d.mantissa) * std::pow(10.0L, static_cast<long double>(d.exponent));
    const double ref = std::strtod(buf, nullptr);
    CHECK(std::fabs(static_cast<double>(back) - ref) <= 4e-16 * std::fabs(ref));
    CHECK((d.mantissa == 0 || d.mantissa % 10 != 0));
  }
}

TEST_CASE("decimal: the exact value strtod rounds, on random and edge inputs", "[io][decimal][property]") {
  // mantissa * 10^exponent is the text's exact value (up to 18 digits): printed back as "<m>e<e>" it is the same
  // rational, so strtod must round it to the same double whatever the form (fixed or exponent,
  // signs, leading and trailing zeros, subnormal or near the top of the range).
  const std::uint32_t seed = std::random_device{}();
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  std::vector<std::string> texts = {"4.9406564584124654e-324", "-2.2250738585072014E-308", "2.225073858507201e-308",
                                    "1.7976931348623157e+308", "+000123.4500", "-0.000000000000000000000000001",
                                    "123456789012345678", "0.123456789012345678", "-9.99999999999999999e-300", "1e-320",
                                    "00000000000000000000000001.5", "7.e3", "-.25E-2", "0.0000"};
  std::uniform_int_distribution<int> digits(1, 18);
  std::uniform_int_distribution<int> ex(-330, 300);
  std::uniform_int_distribution<int> form(0, 3);
  for (int i = 0; i < 20000; ++i) {
    std::string t;
    const int nd = digits(rng);
    if (rng() % 2 == 0) t += rng() % 2 == 0 ? "-" : "+";
    for (int k = 0; k < nd; ++k) t += static_cast<char>('0' + rng() % 10);
    switch (form(rng)) {
      case 0: t.insert(t.size() - static_cast<std::size_t>(rng() % static_cast<unsigned>(nd)), "."); break;
      case 1: t += "e" + std::to_string(ex(rng)); break;
      case 2: t.insert(t.size() - static_cast<std::size_t>(rng() % static_cast<unsigned>(nd)), "."); t += "E" + std::to_string(ex(rng)); break;
      default: t = "0.000" + t.substr(t[0] == '-' || t[0] == '+' ? 1U : 0U); break;
    }
    texts.push_back(t);
  }
  for (const std::string& t : texts) {
    CAPTURE(t);
    Decimal d;
    REQUIRE(parse_decimal(t, d) == DecimalStatus::kOk);
    REQUIRE_FALSE(d.rounded);
    CHECK((d.mantissa == 0 || d.mantissa % 10 != 0));
    const std::string back = std::to_string(d.mantissa) + "e" + std::to_string(d.exponent);
    const double a = std::strtod(t.c_str(), nullptr);
    const double b = std::strtod(back.c_str(), nullptr);
    // The same double (a count has no sign of zero: "-0.0" is 0).
    CHECK(a == b);
  }
  // Garbage is refused, never read as a prefix.
  for (const char* bad : {"1.5x", "--1", "+-2", "1e+", "e5", ".", "1..2", "1e5.5", "0x1p3", "1,5", "1 2", "١"}) {
    CAPTURE(bad);
    Decimal d;
    CHECK(parse_decimal(bad, d) == DecimalStatus::kInvalid);
  }
}

TEST_CASE("LSB rule: the finest decimal digit, every value exact", "[io][lsb]") {
  const std::string p = temp_file("gyro_x_dps,gyro_y_dps\n-0.05,0.7\n0.35,-1.1\n0.8,0.45\n");
  driftwatch::io::TextOptions t;
  t.columns = {"gyro_x_dps", "1"};
  t.integrate = true;
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  REQUIRE(rec.rows == 3U);
  REQUIRE(rec.columns.size() == 2U);
  const auto& x = rec.columns[0];
  CHECK(x.quant.lsb_exp10 == -2);
  CHECK(x.quant.exact);
  CHECK(!x.quant.coarsened);
  CHECK(x.counts == std::vector<std::int64_t>{-5, 35, 80});
  const auto& y = rec.columns[1];
  CHECK(y.name == "gyro_y_dps");
  CHECK(y.quant.lsb_exp10 == -2);
  CHECK(y.counts == std::vector<std::int64_t>{70, -110, 45});
}

TEST_CASE("LSB rule: coarsened by powers of ten only for headroom, with a bound far below 1e-12", "[io][lsb]") {
  // 17-digit uniform values as in the NBS14 1000-point frequency set, as rates: the integrated angle of
  // 4000 of them at the finest LSB (1e-18) would be ~2e21 counts, beyond int64.
  const std::uint32_t seed = std::random_device{}();
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::string text;
  std::vector<double> v;
  for (int i = 0; i < 4000; ++i) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g\n", u(rng));
    text += buf;
    v.push_back(std::strtod(buf, nullptr));
  }
  const std::string p = temp_file(text);
  driftwatch::io::TextOptions t;
  t.integrate = true;
  t.max_order = 3;
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  const auto& c = rec.columns.at(0);
  CHECK(c.quant.coarsened);
  CHECK(!c.quant.exact);
  CHECK(c.quant.lsb_exp10 > c.quant.finest_exp10);
  CHECK(c.quant.error_bound == Approx(0.5 * c.quant.lsb));
  CHECK(c.quant.rel_error_to_rms < 1e-12);
  // Headroom (recording.hpp): the counts minus their rounded mean integrate to a running sum with
  // 2^3 * max |sum| * sqrt(points) <= 2^63, and every count fits 2^63 / sqrt(points).
  long double total = 0.0L;
  long double largest = 0.0L;
  for (std::int64_t k : c.counts) {
    total += static_cast<long double>(k);
    largest = std::max(largest, std::fabs(static_cast<long double>(k)));
  }
  const long double bias = std::round(total / static_cast<long double>(c.counts.size()));
  long double run = 0.0L;
  long double worst = 0.0L;
  for (std::int64_t k : c.counts) {
    run += static_cast<long double>(k) - bias;
    worst = std::max(worst, std::fabs(run));
  }
  const long double root = std::sqrt(4001.0L);
  CHECK(std::max(8.0L * worst, largest) * root <= std::ldexp(1.0L, 63) * 1.0000001L);
  // Not coarser than needed: ten times finer would break that bound.
  CHECK(std::max(8.0L * worst, largest) * 10.0L * root > std::ldexp(1.0L, 63) * 0.9L);
  // Every count within LSB/2 of its value.
  for (std::size_t i = 0; i < v.size(); ++i) CHECK(std::fabs(c.value(i) - v[i]) <= 0.5 * c.quant.lsb * (1.0 + 1e-9) + 1e-16);
  // The estimator then sees no overflow, and the per-estimate bound is tiny.
  driftwatch::io::SfRequest r;
  r.orders = {1U, 2U, 3U};
  r.lsb = c.quant.lsb;
  r.sample_error_bound = c.quant.error_bound;
  const auto res = driftwatch::io::run_sf(c.counts, c.status, r);
  CHECK(res.counters.input_overflows == 0U);
  double worst_bound = 0.0;
  for (const auto& e : res.estimates) {
    INFO("order " << e.readout.order << " m " << e.readout.m << " bound " << e.quant_rel_bound);
    CHECK(!e.readout.overflowed);
    // Worst case (every rounding error of one sign, growing with m for rate input), still far below the
    // 5e-7 relative resolution of 6 printed significant digits.
    CHECK(e.quant_rel_bound < 1e-9);
    worst_bound = std::max(worst_bound, e.quant_rel_bound);
  }
  CHECK(worst_bound > 0.0);
}

TEST_CASE("angle input: the mid-range offset is removed and given back in `offset`", "[io][lsb]") {
  const std::string p = temp_file("1000000.001\n1000000.003\n1000000.002\n");
  driftwatch::io::TextOptions t;
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  const auto& c = rec.columns.at(0);
  CHECK(c.quant.lsb_exp10 == -3);
  CHECK(c.counts == std::vector<std::int64_t>{-1, 1, 0});
  CHECK(c.value(0) == Approx(1000000.001).epsilon(1e-15));
}

TEST_CASE("empty cells are missing samples, kept in place", "[io][cells]") {
  const std::string p = temp_file("a, b\n1, 2\n,3\n4,\n");
  driftwatch::io::TextOptions t;
  t.columns = {"a", "b"};
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  REQUIRE(rec.rows == 3U);
  CHECK(rec.columns[0].missing == 1U);
  CHECK(rec.columns[0].status[1] == driftwatch::sf::SampleStatus::kMissing);
  CHECK(rec.columns[1].status[2] == driftwatch::sf::SampleStatus::kMissing);
  CHECK(rec.columns[1].status[1] == driftwatch::sf::SampleStatus::kValid);
}

TEST_CASE("whitespace tables, trailing comments, CRLF and gzip input", "[io][cells]") {
  const std::string plain = "# c\n  1   10 # note\r\n2\t20\r\n\n3 30\n";
  const std::string p = temp_file(plain);
  const std::string gz = p + ".gz";
  {
    gzFile f = gzopen(gz.c_str(), "wb");
    REQUIRE(f != nullptr);
    gzwrite(f, plain.data(), static_cast<unsigned>(plain.size()));
    gzclose(f);
  }
  driftwatch::io::TextOptions t;
  t.columns = {"1"};
  const auto a = driftwatch::io::read_text(p, t);
  const auto b = driftwatch::io::read_text(gz, t);
  std::remove(p.c_str());
  std::remove(gz.c_str());
  // 10, 20, 30: LSB 10 (the last significant digit), minus the mid-range 20.
  CHECK(a.columns[0].quant.lsb_exp10 == 1);
  CHECK(a.columns[0].counts == std::vector<std::int64_t>{-1, 0, 1});
  CHECK(b.columns[0].counts == a.columns[0].counts);
  CHECK(b.rows == 3U);
}

TEST_CASE("binary i32le: counts as stored, LSB as given", "[io][binary]") {
  const unsigned char raw[] = {0x01, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x80};
  const std::string p = temp_file(std::string(reinterpret_cast<const char*>(raw), sizeof raw), ".bin");
  const auto rec = driftwatch::io::read_binary_i32le(p, 0.25);
  std::remove(p.c_str());
  CHECK(rec.columns[0].counts == std::vector<std::int64_t>{1, -1, INT32_MIN});
  CHECK(rec.columns[0].quant.lsb == 0.25);
  CHECK_THROWS_AS(driftwatch::io::read_binary_i32le(p, 0.25), driftwatch::io::InputError);
}

TEST_CASE("plan_sf: ladders end at the last m with an increment of the highest order; limits are errors", "[io][plan]") {
  driftwatch::io::SfRequest r;
  r.kind = driftwatch::sf::InputKind::kAngleCounts;
  r.orders = {1U, 2U, 3U};
  // 1001 angle points, order 3: m <= 333.
  auto p = driftwatch::io::plan_sf(1001, r);
  CHECK(p.m_values.back() == 256U);
  r.ladder = driftwatch::io::TauLadder::kAll;
  p = driftwatch::io::plan_sf(1001, r);
  CHECK(p.m_values.size() == 333U);
  CHECK(p.groups.size() == 6U);  // at most 64 taus per core instance
  r.ladder = driftwatch::io::TauLadder::kDecade;
  p = driftwatch::io::plan_sf(1001, r);
  CHECK(p.m_values == std::vector<std::uint32_t>{1, 2, 5, 10, 20, 50, 100, 200});
  // Rate input: n samples give n + 1 points.
  r.kind = driftwatch::sf::InputKind::kRateCounts;
  r.ladder = driftwatch::io::TauLadder::kList;
  r.m_list = {333};
  CHECK(driftwatch::io::plan_sf(999, r).m_values.back() == 333U);
  CHECK_THROWS_WITH(driftwatch::io::plan_sf(998, r), Catch::Contains("m = 333") && Catch::Contains("998 samples"));
  r.m_list = {0};
  CHECK_THROWS_AS(driftwatch::io::plan_sf(999, r), driftwatch::io::InputError);
  r.m_list = {1};
  r.orders = {5U};
  CHECK_THROWS_WITH(driftwatch::io::plan_sf(999, r), Catch::Contains("order 5"));
  r.orders = {2U};
  CHECK_THROWS_WITH(driftwatch::io::plan_sf(1, r), Catch::Contains("record too short"));
  r.max_state_bytes = 100;
  CHECK_THROWS_WITH(driftwatch::io::plan_sf(999, r), Catch::Contains("--overlap P"));
}

TEST_CASE("a header with a trailing comma or an unnamed first column is still a header", "[io][cells]") {
  const std::string p = temp_file(",a,b,\n0,1,2,\n1,3,4,\n");
  driftwatch::io::TextOptions t;
  t.columns = {"b"};
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  CHECK(rec.header.size() == 4U);
  CHECK(rec.rows == 2U);
  CHECK(rec.columns[0].index == 2U);
  CHECK(rec.columns[0].counts == std::vector<std::int64_t>{-1, 1});  // 2, 4 minus mid-range 3
}

TEST_CASE("a column with every cell empty is an error", "[io][cells]") {
  const std::string p = temp_file("a,b\n1,\n2,\n");
  driftwatch::io::TextOptions t;
  t.columns = {"b"};
  CHECK_THROWS_WITH(driftwatch::io::read_text(p, t), Catch::Contains("'b' has no values"));
  std::remove(p.c_str());
}

namespace {
// Deliberately naive long-double D^N from the values as strtod reads them (test-side reference).
// Rate: x_0 = 0, x_k = x_{k-1} + y_k tau0; an increment over points t..t+Nm is skipped when any rate
// sample y_{t+1}..y_{t+Nm} is missing. Angle: skipped when one of its N+1 points is missing.
struct Naive {
  long double sf = 0.0L;
  std::uint64_t count = 0;
};
Naive naive_sf(const std::vector<double>& v, const std::vector<bool>& miss, bool rate, unsigned order,
               std::uint32_t m, double tau0) {
  std::vector<long double> x;
  std::vector<bool> bad;  // rate: bad[k] = sample k (1-based) missing; angle: point k missing
  if (rate) {
    x.push_back(0.0L);
    bad.push_back(false);
    long double acc = 0.0L;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!miss[i]) acc += static_cast<long double>(v[i]) * tau0;
      x.push_back(acc);
      bad.push_back(miss[i]);
    }
  } else {
    for (std::size_t i = 0; i < v.size(); ++i) {
      x.push_back(static_cast<long double>(v[i]));
      bad.push_back(miss[i]);
    }
  }
  Naive r;
  long double sum = 0.0L;
  const std::size_t span = static_cast<std::size_t>(order) * m;
  for (std::size_t t = 0; t + span < x.size(); ++t) {
    bool skip = false;
    if (rate) {
      for (std::size_t k = t + 1U; k <= t + span; ++k) skip = skip || bad[k];
    } else {
      for (unsigned j = 0; j <= order; ++j) skip = skip || bad[t + j * m];
    }
    if (skip) continue;
    long double inc = 0.0L;
    long double c = 1.0L;  // C(order, j) with sign (-1)^(order-j)
    for (unsigned j = 0; j <= order; ++j) {
      const long double sign = ((order - j) % 2U == 0U) ? 1.0L : -1.0L;
      inc += sign * c * x[t + j * m];
      c = c * static_cast<long double>(order - j) / static_cast<long double>(j + 1U);
    }
    sum += inc * inc;
    ++r.count;
  }
  r.sf = r.count > 0U ? sum / static_cast<long double>(r.count) : 0.0L;
  return r;
}
}  // namespace

TEST_CASE("text -> counts -> estimator equals a naive computation on the parsed values, with gaps", "[io][property]") {
  const std::uint32_t seed = std::random_device{}();
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (int round = 0; round < 6; ++round) {
    const bool rate = round % 2 == 0;
    CAPTURE(round, rate);
    // Values with 1..8 significant digits around an offset (exercises the LSB rule and the angle offset).
    std::uniform_int_distribution<int> digits(1, 8);
    std::uniform_int_distribution<int> place(-6, 2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::bernoulli_distribution gap(0.03);
    const double offset = rate ? 3.25 : 1234.5;  // a rate bias exercises sf_batch's de-biasing
    std::string text = "value\n";
    std::vector<double> v;
    std::vector<bool> miss;
    const int n = 700 + round * 37;
    const int p = place(rng);
    for (int i = 0; i < n; ++i) {
      if (gap(rng)) {
        text += "\n";  // an empty line is skipped, not a missing sample
        text += ",\n"; // ... but an empty cell is (two-column file below)
        v.push_back(0.0);
        miss.push_back(true);
        continue;
      }
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.*e", digits(rng) - 1, offset + u(rng) * std::pow(10.0, p));
      text += std::string(buf) + ",\n";
      v.push_back(std::strtod(buf, nullptr));
      miss.push_back(false);
    }
    text.replace(0, 6, "value,\n");  // header with the trailing comma of every row
    const std::string path = temp_file(text);
    driftwatch::io::TextOptions t;
    t.columns = {"value"};
    t.integrate = rate;
    t.max_order = 3;
    const auto rec = driftwatch::io::read_text(path, t);
    std::remove(path.c_str());
    const auto& c = rec.columns.at(0);
    REQUIRE(c.counts.size() == v.size());
    driftwatch::io::SfRequest r;
    r.kind = rate ? driftwatch::sf::InputKind::kRateCounts : driftwatch::sf::InputKind::kAngleCounts;
    r.orders = {1U, 2U, 3U};
    r.ladder = driftwatch::io::TauLadder::kAll;  // > 64 taus: several core instances
    r.tau0_s = 0.01;
    r.lsb = c.quant.lsb;
    const auto res = driftwatch::io::run_sf(c.counts, c.status, r);
    REQUIRE(res.plan.groups.size() > 1U);
    if (rate) CHECK(res.rate_bias_counts != 0);
    int compared = 0;
    for (const auto& e : res.estimates) {
      if (e.readout.m % 7U != 1U) continue;  // a sample of the taus keeps the naive loop fast
      const Naive ref = naive_sf(v, miss, rate, e.readout.order, e.readout.m, r.tau0_s);
      INFO("order " << e.readout.order << " m " << e.readout.m);
      REQUIRE(e.readout.count == ref.count);
      if (ref.count == 0U) continue;
      CHECK(e.readout.sf == Approx(static_cast<double>(ref.sf)).epsilon(1e-9));
      ++compared;
    }
    CHECK(compared > 10);
  }
}

TEST_CASE("rate de-biasing is invisible: readouts equal a direct core run bit for bit, with gaps", "[io][bias]") {
  const std::uint32_t seed = std::random_device{}();
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 30.0);
  const int n = 50000;
  std::vector<std::int64_t> c(n);
  std::vector<driftwatch::sf::SampleStatus> st(n, driftwatch::sf::SampleStatus::kValid);
  for (int i = 0; i < n; ++i) {
    c[static_cast<std::size_t>(i)] = std::llround(g(rng) + 777.0 + 0.01 * i);
    if (i % 997 == 5) st[static_cast<std::size_t>(i)] = driftwatch::sf::SampleStatus::kMissing;
  }
  driftwatch::io::SfRequest r;
  r.orders = {1U, 2U, 3U};
  r.tau0_s = 0.01;
  r.lsb = 1e-3;
  const auto res = driftwatch::io::run_sf(c, st, r);
  REQUIRE(res.rate_bias_counts != 0);
  std::vector<std::uint32_t> ms = res.plan.m_values;
  driftwatch::sf::Config cfg;
  cfg.kind = driftwatch::sf::InputKind::kRateCounts;
  cfg.max_order = 3;
  cfg.m_list = ms.data();
  cfg.m_count = ms.size();
  std::vector<std::uint64_t> buf(driftwatch::sf::Estimator::state_bytes(cfg) / 8U + 4U);
  void* p = buf.data();
  std::size_t space = buf.size() * 8U;
  REQUIRE(std::align(16, driftwatch::sf::Estimator::state_bytes(cfg), p, space) != nullptr);
  driftwatch::sf::Estimator e;
  REQUIRE(e.init(cfg, p, space) == driftwatch::sf::ConfigStatus::kOk);
  for (std::size_t i = 0; i < c.size(); ++i) e.push(c[i], st[i]);
  for (const auto& x : res.estimates) {
    std::size_t lvl = 0;
    while (ms[lvl] != x.readout.m) ++lvl;
    const auto ro = driftwatch::sf::read(e.cumulative(lvl, x.readout.order), {r.tau0_s, r.lsb * r.tau0_s});
    INFO("order " << x.readout.order << " m " << x.readout.m);
    CHECK(ro.count == x.readout.count);
    CHECK(ro.sf == x.readout.sf);
    CHECK(ro.mean == x.readout.mean);
    CHECK(ro.dev == x.readout.dev);
  }
}

namespace {
std::string gzip_file(const std::string& content) {
  const std::string p = temp_file("", ".gz");
  gzFile f = gzopen(p.c_str(), "wb1");
  REQUIRE(f != nullptr);
  for (std::size_t done = 0; done < content.size();) {
    const unsigned n = static_cast<unsigned>(std::min<std::size_t>(content.size() - done, 1U << 20U));
    REQUIRE(gzwrite(f, content.data() + done, n) == static_cast<int>(n));
    done += n;
  }
  gzclose(f);
  return p;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const driftwatch::io::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("a line longer than the cap is an error naming FILE:LINE, read no further than the cap", "[io][limits]") {
  const std::string p = temp_file("1\n" + std::string(5000, '7') + "\n2\n");
  driftwatch::io::ByteSource in(p, 1000);
  std::string line;
  REQUIRE(in.next_line(line));
  CHECK(line == "1");
  const std::string msg = error_of([&] { in.next_line(line); });
  CHECK(msg == p + ":2: line longer than 1000 bytes (not a text recording? binary counts need --binary i32le)");
  // The whole reader, default cap: 3 MB of NUL bytes (a decompression bomb in small) without a line end.
  const std::string gz = gzip_file(std::string(3U << 20U, '\0'));
  driftwatch::io::TextOptions t;
  const std::string msg2 = error_of([&] { (void)driftwatch::io::read_text(gz, t); });
  CHECK(msg2.find(gz + ":1: line longer than 1048576 bytes") == 0U);
  std::remove(p.c_str());
  std::remove(gz.c_str());
}

TEST_CASE("every byte is searched for a line end once, however long the line", "[io][limits]") {
  // A 900 kB line spans four refills of the 256 kB chunk: rescanning from the line start after each refill
  // would search ~2.5 times its bytes.
  const std::string content = "5\n" + std::string(900000, ' ') + "6\n7\n";
  const std::string p = temp_file(content);
  driftwatch::io::ByteSource in(p);
  std::string line;
  std::size_t lines = 0;
  while (in.next_line(line)) ++lines;
  CHECK(lines == 3U);
  CHECK(in.scanned_bytes() == content.size());
  CHECK_FALSE(in.last_line_unterminated());
  std::remove(p.c_str());
}

TEST_CASE("a last line without a newline is flagged; cut so that it does not parse, it is an error", "[io][limits]") {
  driftwatch::io::TextOptions t;
  const std::string ok = temp_file("1\n2\n3.25");
  const auto rec = driftwatch::io::read_text(ok, t);
  CHECK(rec.rows == 3U);
  REQUIRE(rec.warnings.size() == 1U);
  CHECK(rec.warnings[0].find(ok + ":3: the last line has no newline") == 0U);
  const std::string bad = temp_file("1\n2\n3.2e");
  CHECK(error_of([&] { (void)driftwatch::io::read_text(bad, t); }).find(":3:1: non-numeric value '3.2e' in column 'column 0' (the last line has no newline") !=
        std::string::npos);
  const std::string full = temp_file("1\n2\n3.25\n");
  CHECK(driftwatch::io::read_text(full, t).warnings.empty());
  std::remove(ok.c_str());
  std::remove(bad.c_str());
  std::remove(full.c_str());
}

TEST_CASE("compact storage: a column that outgrows int64 at its finest digit keeps every value exact", "[io][lsb]") {
  // 9e17, 1 and 0.1 fit int64 at the 0.1 place (9e18); 0.01 does not (9e19): the held values switch to
  // exact decimals mid-column. The counts must then represent every value as well as when the fine
  // value comes first (reversed order), and each value within the reported error bound.
  const std::vector<std::string> values{"900000000000000000", "1", "0.1", "0.01", "-3.5", "42"};
  std::string fwd;
  std::string rev;
  for (const std::string& v : values) fwd += v + "\n";
  for (auto it = values.rbegin(); it != values.rend(); ++it) rev += *it + "\n";
  driftwatch::io::TextOptions t;
  t.integrate = false;
  const std::string pf = temp_file(fwd);
  const std::string pr = temp_file(rev);
  const auto a = driftwatch::io::read_text(pf, t);
  const auto b = driftwatch::io::read_text(pr, t);
  const auto& ca = a.columns[0];
  const auto& cb = b.columns[0];
  REQUIRE(ca.counts.size() == values.size());
  CHECK(ca.quant.finest_exp10 == -2);
  CHECK(ca.quant.lsb_exp10 == cb.quant.lsb_exp10);
  for (std::size_t i = 0; i < values.size(); ++i) {
    CHECK(ca.counts[i] == cb.counts[values.size() - 1U - i]);
    const long double want = std::strtold(values[i].c_str(), nullptr);
    // value() adds the mid-range offset (~4.5e17) in double: its rounding (~64) is part of the tolerance.
    CHECK(std::fabs(static_cast<long double>(ca.value(i)) - want) <= ca.quant.error_bound + 1e-15L * 9e17L);
  }
  // Held as int64 at the finest place throughout (9e13 at 0.01 is 9e15 counts): exact, LSB 0.01, counts
  // 9e15, 1, -50 minus the mid-range offset -50 + (9e15 + 50) / 2 = 4499999999999975.
  const std::string pe = temp_file("90000000000000\n0.01\n-0.5\n");
  const auto e = driftwatch::io::read_text(pe, t);
  CHECK(e.columns[0].quant.exact);
  CHECK(e.columns[0].quant.lsb_exp10 == -2);
  CHECK(e.columns[0].counts == std::vector<std::int64_t>{4500000000000025, -4499999999999974, -4500000000000025});
  std::remove(pf.c_str());
  std::remove(pr.c_str());
  std::remove(pe.c_str());
}

TEST_CASE("a column longer than one storage chunk (2^23 values) is rescaled and assembled exactly", "[io][lsb]") {
  // 2^23 + 5 rows of "1" and a last "0.5": the finer digit arrives when the first chunk is full, so every
  // held value is rescaled across two chunks, then assembled into one vector. Angle input: values 1 and 0.5
  // at LSB 0.1 are counts 10 and 5, minus the mid-range offset 5 + (10 - 5) / 2 = 7.
  const std::size_t n = (std::size_t{1} << 23U) + 5U;
  std::string text;
  text.reserve(2U * n + 4U);
  for (std::size_t i = 0; i + 1U < n; ++i) text += "1\n";
  text += "0.5\n";
  const std::string p = temp_file(text);
  driftwatch::io::TextOptions t;
  const auto rec = driftwatch::io::read_text(p, t);
  std::remove(p.c_str());
  const auto& c = rec.columns[0];
  REQUIRE(c.counts.size() == n);
  CHECK(c.quant.lsb_exp10 == -1);
  CHECK(c.quant.exact);
  const std::size_t threes = static_cast<std::size_t>(std::count(c.counts.begin(), c.counts.end(), std::int64_t{3}));
  CHECK(threes == n - 1U);
  CHECK(c.counts.back() == -2);
  // offset = 7 counts x LSB 0.1: its last bit depends on how the target rounds the product (armhf and x86-64
  // differ by one ulp), so it is checked to 1e-15; the counts above are exact on every target.
  CHECK(c.offset == Approx(0.7).epsilon(1e-15));
}

TEST_CASE("reader: cells located and counted on rows longer and shorter than a word", "[io][reader]") {
  // The selected cell in the middle of the row, the cells after it only counted (eight bytes at a time, then
  // byte by byte): every row length around multiples of 8, then one row with one cell too many.
  std::string text = "a,b,c,d,e,f,g,h,i,j,k\n";
  std::vector<std::int64_t> want;
  for (int r = 0; r < 40; ++r) {
    std::string row;
    for (int c = 0; c < 11; ++c) {
      if (c > 0) row += ",";
      const int v = c == 2 ? r - 20 : r % 7 == 0 ? 1234567 : r % 5;
      row += std::to_string(v);
    }
    want.push_back(r - 20);
    text += row + "\n";
  }
  driftwatch::io::TextOptions t;
  t.columns = {"c"};
  const std::string good = temp_file(text, ".csv");
  const auto rec = driftwatch::io::read_text(good, t);
  std::remove(good.c_str());
  REQUIRE(rec.rows == 40U);
  CHECK(rec.columns[0].counts.size() == 40U);
  std::vector<double> got;
  for (std::size_t i = 0; i < rec.rows; ++i) got.push_back(rec.columns[0].value(i));
  for (std::size_t i = 0; i < want.size(); ++i) CHECK(got[i] == static_cast<double>(want[i]));
  const std::string bad = temp_file(text + "1,2,3,4,5,6,7,8,9,10,11,12345678,\n", ".csv");
  CHECK(error_of([&] { (void)driftwatch::io::read_text(bad, t); }).find(":42: ragged row: 13 fields, expected 11") !=
        std::string::npos);
  std::remove(bad.c_str());
}
