// Structure functions of a whole recorded column: the host-side driver of the streaming core estimator
// (sf/estimator.hpp) used by `driftlab sf` and the reference tests. One implementation: the numbers come
// from the core; this file only chooses the taus, sizes the storage and reads the results out.
//
// Taus: an octave (1, 2, 4, ...), decade (1, 2, 5, 10, ...) or every-m ladder up to the largest m that still
// has one increment of the highest requested order (points - N_max * m >= 1), or an explicit list of m
// (each checked against the record; an m that is too large is an error naming m and the record length).
// The core keeps at most Estimator::kMaxLevels taus per instance; longer lists run several instances over
// the same samples, one after the other, in one storage buffer allocated once (the largest of them).
// Storage with full overlap: about 8 * (N_max * m_max + 1) bytes of angle history; plan_sf() reports it and
// refuses beyond SfRequest::max_state_bytes.
//
// Rate input: the core is fed the counts minus their rounded mean `b` (rate_bias_counts()), which keeps the
// integrated angle a random walk instead of a ramp (recording.hpp's headroom counts on it). A constant rate
// adds exactly b*m counts to every first increment (Eq. 3; an increment that is used spans m valid rates)
// and nothing to any higher one (Eq. 4 annihilates a linear angle), so N >= 2 is unchanged bit for bit and
// N = 1 gets it back exactly in integers (sum += count b m, sumsq += b m (2 sum' + count b m)): the readout
// equals that of the biased input bit for bit. Only when those sums exceed 128 bits (the case the
// de-biasing exists for) is D^1 restored in double: mean += b m, D^1 = var + mean^2.
//
// Quantisation bound per estimate (recording.hpp's LSB rule): if every sample is within q of its true value,
// every N-th increment is within e = 2^N q (angle input) or 2^(N-1) m q tau0 (rate input: the first increment
// sums m rates) of its true value, so (Minkowski) sqrt(D^N) and hence dev move by at most e, a relative
// change of at most e / sqrt(D^N): `quant_rel_bound`. A printed 6-significant-digit value changes only if
// the true value lies within that relative distance of a rounding boundary of the 6th digit.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "fixed/wide_arith.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"

namespace driftwatch::io {

enum class TauLadder : std::uint8_t { kOctave, kDecade, kAll, kList };

struct SfRequest {
  sf::InputKind kind = sf::InputKind::kRateCounts;
  std::vector<unsigned> orders{1U, 2U, 3U};  // subset of 1..sf::kMaxOrder
  TauLadder ladder = TauLadder::kOctave;
  std::vector<std::uint32_t> m_list;         // TauLadder::kList
  std::uint32_t overlap_p = 0;               // 0: full overlap
  double tau0_s = 1.0;
  double lsb = 1.0;                          // input unit per count (rate unit or angle unit)
  double sample_error_bound = 0.0;           // max |sample - count * lsb|, input unit (0: exact)
  // 4 GiB, or the whole address space where size_t is 32 bits (armhf: 4 << 30 would wrap to 0).
  std::size_t max_state_bytes =
      static_cast<std::size_t>(std::min<std::uint64_t>(std::uint64_t{4} << 30U, std::numeric_limits<std::size_t>::max()));
  // EDF model of core/stats (stats/edf.hpp EdfModel): false = point-sampled angle (exact for integrated
  // rate samples, the default), true = Stable32's GR03 filter F = m (only to compare with Stable32 output).
  bool stable32_edf = false;
};

struct SfPlan {
  std::uint64_t samples = 0;
  std::uint64_t points = 0;                        // angle points (samples + 1 for rate input)
  unsigned max_order = 0;
  std::vector<std::uint32_t> m_values;             // ascending
  std::vector<std::vector<std::uint32_t>> groups;  // one estimator instance each
  std::size_t state_bytes = 0;                     // the one storage buffer (largest instance)
};

struct SfEstimate {
  sf::Readout readout;            // sf (angle unit^2), mean (angle unit), var, dev
  std::uint32_t decimation = 1;   // bounded overlap: increments start every d samples
  double quant_rel_bound = 0.0;   // relative bound on the change of sqrt(sf) and dev by quantisation
  // Statistics (core/stats, when built: `have_stats`): the noise alpha identified from the slope of D^N
  // between the neighbouring taus of the same order (stats/noise_id.hpp), the EDF of Greenhall & Riley
  // 2003 for it (stats/edf.hpp), and the chi-square interval of sf at `confidence` (stats/interval.hpp,
  // NIST SP 1065 Eq. 45) with the matching interval of dev.
  bool have_stats = false;
  int alpha = 0;
  bool alpha_known = false;
  bool edf_fallback = false;      // alpha not admissible: edf_sf's conservative disjoint-span count
  double edf = 0.0;
  double ci_low = 0.0;            // of sf
  double ci_high = 0.0;
  double dev_low = 0.0;           // of dev
  double dev_high = 0.0;
};

// Confidence of ci_low/ci_high: one sigma, erf(1/sqrt 2) = 0.6827 (Stable32's "Confidence Factor 0.683").
double sf_confidence();

struct SfResult {
  SfPlan plan;
  std::vector<SfEstimate> estimates;  // by m, then by order
  sf::Counters counters;              // of the first instance (all instances see the same samples)
  double angle_lsb = 1.0;             // angle unit per angle count
  std::int64_t rate_bias_counts = 0;  // rate input: removed before the core, restored in D^1 (see above)
};

// round(mean of the valid counts), half away from zero; 0 when that would not leave every de-biased count
// within +-2^62.
std::int64_t rate_bias_counts(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status);

// The same rule fed one valid count at a time (a pass over a record that is not held). 40 bytes.
class RateBias {
 public:
  RateBias() = default;
  // The state after add() of counts whose total, number, smallest and largest these are.
  RateBias(wide::I128 total, std::uint64_t n, std::int64_t lo, std::int64_t hi) : total_(total), n_(n), lo_(lo), hi_(hi) {}
  void add(std::int64_t count);
  void add(const std::int32_t* counts, std::size_t n);  // the same as add() of each, in fewer instructions
  std::int64_t counts() const;

 private:
  wide::I128 total_{};
  std::uint64_t n_ = 0;
  std::int64_t lo_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t hi_ = std::numeric_limits<std::int64_t>::min();
};

// A column handed over in order, in blocks: `status` nullptr means every sample of the block is valid.
using BlockSink = std::function<void(const std::int64_t* counts, const sf::SampleStatus* status, std::size_t n)>;
// Hands the whole column to the sink once per call (run_sf_blocks calls it once, or once per instance).
using BlockReader = std::function<void(const BlockSink& sink)>;

// Chooses the taus and sizes the storage. Throws InputError (record too short, m too large, state too big,
// bad order).
SfPlan plan_sf(std::uint64_t samples, const SfRequest& request);

// Runs the core estimator over `counts` (status per sample; an empty `status` means all valid).
SfResult run_sf(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status,
                const SfRequest& request);
SfResult run_sf(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status,
                const SfRequest& request, const SfPlan& plan);

// The same over a column that `read` hands over (its length must be plan.samples; `bias` is
// rate_bias_counts() of it for rate input, else 0). Each call of `read` is one pass feeding as many
// instances as fit `pass_storage_bytes` (at least one; their storage is allocated once and reused pass after
// pass): 0 gives one instance per pass (run_sf, over held counts), a few MiB one pass for the usual ladders
// with bounded overlap. The result depends neither on the passes nor on the block sizes (push_block leaves
// the state push() leaves).
SfResult run_sf_blocks(const BlockReader& read, std::int64_t bias, const SfRequest& request, const SfPlan& plan,
                       std::size_t pass_storage_bytes);

}  // namespace driftwatch::io
