// Confidence intervals against Stable32's printed OADEV / OHDEV results ($DRIFTWATCH_DATA, Stable32 1.53/1.60,
// "Confidence Factor = 0.683", columns AF Tau # Alpha MinSigma Sigma MaxSigma; see
// allantools-phasedat/PROVENANCE.md). With THEIR alpha, m and Sigma and our EDF and chi-square code:
//
//  1. EDF + Stable32's own chi-square approximation (chi2_quantile_stable32: A&S 26.4.17 with the
//     26.2.22 coefficient as Stable32 has it, used for EDF > 100) reproduce MinSigma and MaxSigma to the
//     printed digits for every row with EDF > 100: within 1 unit of the last printed digit from the printed
//     (rounded) Sigma, and within 0.6 unit from Sigma recomputed from the data by a naive reference here.
//  2. For EDF <= 100 Stable32 uses an iterative inverse chi-square that is only ~4-digit accurate; our
//     exact quantile agrees with its bounds to <= 2e-4 relative (measured worst in the WARN output).
//  3. With our exact chi-square (the intervals driftwatch reports), every bound agrees to <= 5e-4
//     relative: the whole difference is Stable32's chi-square approximation.
// The EDF is the Stable32-compatible one (EdfModel::kStable32: GR03 F = m filter). That it matters:
// at m = 1 on PHASE.DAT (white rate) the point-sampled EDF is 666 instead of 782 and the bounds differ by
// ~7 printed units (checked below).
//
// Phase data: N phase points, count = N - order m (checked against the `#` column). The pink-frequency
// record is frequency data: N = 10000 + 1 phase points. Its OHDEV file carries no CI (all-tau run), so
// only its OADEV octave file is used.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <zlib.h>

#include "stats/chi2.hpp"
#include "stats/edf.hpp"
#include "stats/interval.hpp"
#include "test_data.hpp"

using namespace driftwatch;

namespace {

struct Row {
  long m = 0;
  long n = 0;
  int alpha = 0;
  double lo = 0, sigma = 0, hi = 0;
  double lo_ulp = 0, hi_ulp = 0;  // one unit of the last printed digit
};

// One unit in the last digit of a printed "d.dddde-xx" value.
double last_digit_unit(const std::string& s) {
  const auto dot = s.find('.');
  const auto e = s.find_first_of("eE");
  if (dot == std::string::npos || e == std::string::npos || e < dot) return 0.0;
  const int decimals = static_cast<int>(e - dot - 1);
  const int exponent = std::atoi(s.c_str() + e + 1);
  return std::pow(10.0, exponent - decimals);
}

std::vector<Row> read_stable32(const std::string& path) {
  std::vector<Row> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    Row r;
    std::string tau, lo, sig, hi;
    if (!(ls >> r.m >> tau >> r.n >> r.alpha >> lo >> sig >> hi)) continue;
    r.lo = std::atof(lo.c_str());
    r.sigma = std::atof(sig.c_str());
    r.hi = std::atof(hi.c_str());
    r.lo_ulp = last_digit_unit(lo);
    r.hi_ulp = last_digit_unit(hi);
    rows.push_back(r);
  }
  return rows;
}

// First column of a text record ('#' comments), plain or gzip-compressed.
std::vector<double> read_column(const std::string& path) {
  std::vector<double> v;
  std::string text;
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    gzFile f = gzopen(path.c_str(), "rb");
    if (f == nullptr) return v;
    char buf[65536];
    int got = 0;
    while ((got = gzread(f, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(got));
    gzclose(f);
  } else {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    v.push_back(std::strtod(line.c_str(), nullptr));
  }
  return v;
}

// Naive overlapping deviation (OADEV for order 2, OHDEV for order 3) of phase x at lag m.
double naive_dev(const std::vector<double>& x, unsigned order, long m) {
  const auto mm = static_cast<std::size_t>(m);
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i + order * mm < x.size(); ++i) {
    const double z = (order == 2) ? x[i + 2 * mm] - 2.0 * x[i + mm] + x[i]
                                  : x[i + 3 * mm] - 3.0 * x[i + 2 * mm] + 3.0 * x[i + mm] - x[i];
    s += z * z;
    ++n;
  }
  const double div = (order == 2) ? 2.0 : 6.0;  // C(2N-2, N-1)
  return std::sqrt(s / static_cast<double>(n) / (div * static_cast<double>(m * m)));
}

struct Set {
  const char* result;
  unsigned order;
  const char* data;
  bool frequency;
};

const Set kSets[] = {
    {"allantools-phasedat/phase_dat_oadev_octave.txt", 2, "allantools-phasedat/PHASE.DAT", false},
    {"allantools-phasedat/phase_dat_ohdev_octave.txt", 3, "allantools-phasedat/PHASE.DAT", false},
    {"allantools-gps/stable32_OADEV_octave.txt", 2, "allantools-gps/gps_1pps_phase_data.txt.gz", false},
    {"allantools-gps/stable32_OHDEV_octave.txt", 3, "allantools-gps/gps_1pps_phase_data.txt.gz", false},
    {"allantools-keysight53230a-tic/tic_oadev.txt", 2, "allantools-keysight53230a-tic/tic_phase.txt", false},
    {"allantools-keysight53230a-tic/tic_ohdev.txt", 3, "allantools-keysight53230a-tic/tic_phase.txt", false},
    {"allantools-pink-frequency/s32_oadev_octave.txt", 2, "allantools-pink-frequency/pink_frequency.txt", true},
};

}  // namespace

TEST_CASE("EDF and chi-square interval reproduce Stable32's printed OADEV/OHDEV confidence intervals",
          "[stats][stable32][data]") {
  int rows_big = 0, exact_big_printed = 0, exact_big_own = 0, rows_small = 0;
  double worst_big_printed = 0.0, worst_big_own = 0.0, worst_small_rel = 0.0, worst_exact_rel = 0.0;
  for (const Set& set : kSets) {
    DRIFTWATCH_REQUIRE_DATA(result_path, set.result);
    DRIFTWATCH_REQUIRE_DATA(data_path, set.data);
    const std::vector<Row> rows = read_stable32(result_path);
    std::vector<double> x = read_column(data_path);
    if (x.empty()) {
      WARN("cannot read " << data_path << " (gzip support missing?); rows of " << set.result << " skipped");
      continue;
    }
    if (set.frequency) {  // integrate frequency to phase: n + 1 points, x_0 = 0
      std::vector<double> ph(x.size() + 1, 0.0);
      for (std::size_t i = 0; i < x.size(); ++i) ph[i + 1] = ph[i] + x[i];
      x.swap(ph);
    }
    REQUIRE(rows.size() >= 8);
    const long n_points = static_cast<long>(x.size());
    for (const Row& r : rows) {
      CAPTURE(set.result, r.m, r.n, r.alpha, r.lo, r.sigma, r.hi);
      const long count = n_points - static_cast<long>(set.order) * r.m;
      REQUIRE(count == r.n);
      const double edf = stats::edf_sf_stable32(r.alpha, set.order, static_cast<std::uint64_t>(r.m),
                                                static_cast<std::uint64_t>(count), 1);
      const double own_sigma = naive_dev(x, set.order, r.m);
      CAPTURE(edf, own_sigma);
      REQUIRE(std::fabs(own_sigma / r.sigma - 1.0) < 5.1e-5);  // the printed Sigma is ours, rounded
      const double p_hi = 0.5 * (1.0 + stats::kOneSigma);
      const double p_lo = 0.5 * (1.0 - stats::kOneSigma);

      // 3. driftwatch's own interval (exact chi-square).
      const stats::Interval mine = stats::dev_interval(r.sigma, edf, stats::kOneSigma);
      REQUIRE(stats::interval_valid(mine));
      const double e3 = std::max(std::fabs(mine.low / r.lo - 1.0), std::fabs(mine.high / r.hi - 1.0));
      CHECK(e3 <= 5e-4);
      worst_exact_rel = std::max(worst_exact_rel, e3);

      if (edf > 100.0) {
        // 1. Stable32's chi-square approximation: the printed digits.
        ++rows_big;
        for (int variant = 0; variant < 2; ++variant) {
          const double s = variant == 0 ? r.sigma : own_sigma;
          const double lo = s * std::sqrt(edf / stats::chi2_quantile_stable32(p_hi, edf));
          const double hi = s * std::sqrt(edf / stats::chi2_quantile_stable32(p_lo, edf));
          const double ulps = std::max(std::fabs(lo - r.lo) / r.lo_ulp, std::fabs(hi - r.hi) / r.hi_ulp);
          CAPTURE(variant, lo, hi, ulps);
          CHECK(ulps <= (variant == 0 ? 1.0 : 0.6));
          const bool exact = ulps <= 0.5;
          if (variant == 0) {
            worst_big_printed = std::max(worst_big_printed, ulps);
            exact_big_printed += exact ? 1 : 0;
          } else {
            worst_big_own = std::max(worst_big_own, ulps);
            exact_big_own += exact ? 1 : 0;
          }
        }
      } else {
        // 2. Stable32's iterative small-EDF quantile (~4 digits) against our exact one, from the
        //    recomputed Sigma so that the rounding of the printed one does not add to the difference.
        ++rows_small;
        const stats::Interval own = stats::dev_interval(own_sigma, edf, stats::kOneSigma);
        const double e2 = std::max(std::fabs(own.low / r.lo - 1.0), std::fabs(own.high / r.hi - 1.0));
        CHECK(e2 <= 2e-4);
        worst_small_rel = std::max(worst_small_rel, e2);
      }
    }
  }
  WARN("Stable32 CI rows with EDF > 100: " << rows_big << "; both bounds to the printed digits from printed Sigma "
                                           << exact_big_printed << ", from recomputed Sigma " << exact_big_own
                                           << "; worst " << worst_big_printed << " / " << worst_big_own
                                           << " last-digit units. Rows with EDF <= 100: " << rows_small
                                           << ", worst relative " << worst_small_rel
                                           << ". Exact chi-square, all rows: worst relative " << worst_exact_rel);
}

TEST_CASE("Stable32's EDF at m = 1 is GR03's F = m model, not the exact white-rate EDF", "[stats][stable32][data]") {
  DRIFTWATCH_REQUIRE_DATA(result_path, "allantools-phasedat/phase_dat_oadev_octave.txt");
  const std::vector<Row> rows = read_stable32(result_path);
  REQUIRE(!rows.empty());
  const Row& r = rows.front();
  REQUIRE(r.m == 1);
  const double p_hi = 0.5 * (1.0 + stats::kOneSigma);
  const double point = stats::edf_sf(r.alpha, 2, 1, static_cast<std::uint64_t>(r.n), 1);
  const double s32 = stats::edf_sf_stable32(r.alpha, 2, 1, static_cast<std::uint64_t>(r.n), 1);
  const double lo_point = r.sigma * std::sqrt(point / stats::chi2_quantile_stable32(p_hi, point));
  const double lo_s32 = r.sigma * std::sqrt(s32 / stats::chi2_quantile_stable32(p_hi, s32));
  CAPTURE(point, s32, lo_point, lo_s32, r.lo);
  CHECK(std::fabs(lo_s32 - r.lo) <= 0.6 * r.lo_ulp);
  CHECK(std::fabs(lo_point - r.lo) >= 5.0 * r.lo_ulp);
}
