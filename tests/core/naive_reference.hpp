// The deliberately naive batch reference the estimator is tested against: the whole record in memory,
// every increment written out from Eq. 4's binomial sum (not the estimator's difference table), sums exact
// in the test's own 256-bit integers (exact_int256.hpp: 32-bit limbs, shares no code with core/fixed, so it
// runs on 32-bit ARM too). Slow and obvious on purpose.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "exact_int256.hpp"

namespace driftwatch::testing {

struct NaiveSample {
  std::int64_t value = 0;
  bool missing = false;
};

struct NaiveResult {
  std::uint64_t count = 0;
  Int256 sum;    // exact, never wraps
  Int256 sumsq;  // exact: an estimator sum of squares that does not fit 128 bits must be flagged
};

inline std::int64_t binom(unsigned n, unsigned k) {
  std::int64_t c = 1;
  for (unsigned i = 1; i <= k; ++i) c = c * static_cast<std::int64_t>(n - k + i) / static_cast<std::int64_t>(i);
  return c;
}

// Angle points and their validity from the samples. Rate: x_0 = 0, x_k = x_{k-1} + y_k; a missing rate sample
// k leaves x_k unknown relative to x_{k-1}, which the reference expresses by `rate_gap[k] = true`.
struct NaiveRecord {
  bool rate = true;
  std::vector<std::int64_t> x;
  std::vector<bool> point_missing;  // angle input
  std::vector<bool> rate_gap;       // rate input: gap between points k-1 and k
};

inline NaiveRecord naive_record(const std::vector<NaiveSample>& s, bool rate) {
  NaiveRecord r;
  r.rate = rate;
  if (rate) {
    r.x.push_back(0);
    r.point_missing.push_back(false);
    r.rate_gap.push_back(false);
    std::int64_t acc = 0;
    for (const NaiveSample& v : s) {
      if (!v.missing) acc += v.value;
      r.x.push_back(acc);
      r.point_missing.push_back(false);
      r.rate_gap.push_back(v.missing);
    }
  } else {
    for (const NaiveSample& v : s) {
      r.x.push_back(v.missing ? 0 : v.value);
      r.point_missing.push_back(v.missing);
      r.rate_gap.push_back(false);
    }
  }
  return r;
}

// Sums over increments starting at t = 0, d, 2d, ... with t + N m <= last point (Eq. 4, Eq. 5).
inline NaiveResult naive_sums(const NaiveRecord& r, unsigned order, std::uint64_t m64, std::uint64_t d64) {
  NaiveResult out;
  // Indices in size_t (32 bits on armhf); the records are small.
  const auto m = static_cast<std::size_t>(m64);
  const auto d = static_cast<std::size_t>(d64);
  const std::size_t n_points = r.x.size();
  const std::size_t span = order * m;
  for (std::size_t t = 0; t + span < n_points; t += d) {
    bool ok = true;
    if (r.rate) {
      for (std::size_t k = t + 1; k <= t + span && ok; ++k) ok = !r.rate_gap[k];
    } else {
      for (unsigned j = 0; j <= order && ok; ++j) ok = !r.point_missing[t + j * m];
    }
    if (!ok) continue;
    Int256 inc;
    for (unsigned j = 0; j <= order; ++j) {
      const std::int64_t c = binom(order, j) * (((order - j) % 2U) != 0U ? -1 : 1);
      inc += Int256::from_i64(c) * Int256::from_i64(r.x[t + j * m]);
    }
    ++out.count;
    out.sum += inc;
    out.sumsq += inc * inc;
  }
  return out;
}

}  // namespace driftwatch::testing
