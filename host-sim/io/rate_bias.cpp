// RateBias (io/sf_batch.hpp): the rate bias of a column in counts, fed one count or one block at a time. Its
// own file so that the reader (io/recording.cpp) links it without the batch estimator.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "fixed/wide_arith.hpp"
#include "io/sf_batch.hpp"

namespace driftwatch::io {

void RateBias::add(std::int64_t count) {
  (void)wide::add(total_, count);  // |total| < n 2^63 <= 2^127: never overflows
  lo_ = std::min(lo_, count);
  hi_ = std::max(hi_, count);
  ++n_;
}

void RateBias::add(const std::int32_t* v, std::size_t n) {
  // Block sums in int64 (|sum| < 2^31 * 2^20), added to the 128-bit total: the same total as add() per count.
  // lo and hi only decide whether every de-biased count stays within +-2^62, which int32 counts always do
  // (the bias lies in the int32 range too), so the int32 range stands in for them: the same counts().
  constexpr std::size_t kBlock = std::size_t{1} << 20U;
  for (std::size_t i = 0; i < n; i += kBlock) {
    const std::size_t m = std::min(kBlock, n - i);
    std::int64_t sum = 0;
    for (std::size_t j = i; j < i + m; ++j) sum += v[j];
    (void)wide::add(total_, sum);
    n_ += m;
  }
  if (n > 0U) {
    lo_ = std::min<std::int64_t>(lo_, std::numeric_limits<std::int32_t>::min());
    hi_ = std::max<std::int64_t>(hi_, std::numeric_limits<std::int32_t>::max());
  }
}

std::int64_t RateBias::counts() const {
  if (n_ == 0U) return 0;
  // round(total / n), half away from zero. The mean lies between lo and hi, so it fits int64.
  std::uint64_t rem = 0;
  wide::U128 q = wide::divmod(wide::magnitude(total_), n_, rem);
  if (rem >= n_ - rem) (void)wide::add(q, wide::U128{1, 0});  // 2 rem >= n
  const std::int64_t bias = static_cast<std::int64_t>(wide::is_negative(total_) ? ~q.lo + 1U : q.lo);  // q <= 2^63
  // Only when every de-biased count stays far inside int64 (it lies between lo and hi, so this holds
  // unless the counts span more than 2^62).
  wide::I128 span_hi = wide::from_int64(hi_);
  wide::I128 span_lo = wide::from_int64(lo_);
  (void)wide::checked_sub(span_hi, wide::from_int64(bias));  // |hi - bias| < 2^64: never overflows
  (void)wide::checked_sub(span_lo, wide::from_int64(bias));
  const wide::I128 lim{std::uint64_t{1} << 62U, 0};
  const wide::I128 minus_lim{~(std::uint64_t{1} << 62U) + 1U, -1};
  if (wide::compare(span_hi, lim) > 0 || wide::compare(span_lo, minus_lim) < 0) return 0;
  return bias;
}

}  // namespace driftwatch::io
