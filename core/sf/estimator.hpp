// Streaming structure-function estimator: running estimates of D^N(tau) for N = 1..max_order and
// tau = m * tau0 on a configured ladder, from integer gyro samples, in exact integer arithmetic.
//
// Paper (Choi 1989; see docs/paper.md):
//   Eq. 3   first increment        dPhi(t, tau) = Phi(t + tau) - Phi(t)
//   Eq. 4   N-th increment         d^N Phi(t, tau) = sum_{j=0..N} (-1)^(N-j) C(N, j) Phi(t + j tau)
//   Eq. 5   structure function     D^N(tau) = E{ [d^N Phi(t, tau)]^2 }
//   Eq. 10  D^1 = mean square drift angle (MSDA); Eq. 16: D^2 measured from Phi(t+2tau), Phi(t+tau), Phi(t).
// For every (N, m) the estimator keeps count, sum of d^N and sum of (d^N)^2 (docs/paper.md note 7: the mean of
// the increments is the deterministic drift term of Eq. 8; the sum of squares mixes it with the random part).
//
// Input (one estimator per axis): integer samples at a fixed period tau0.
//  - kRateCounts: rate counts y_1..y_n integrate exactly into angle points x_0 = 0, x_k = x_{k-1} + y_k
//    (angle in units of rate_lsb * tau0), n + 1 points, as frequency-stability tools integrate frequency to
//    phase, so term counts match theirs (n_points - N m).
//  - kAngleCounts: angle counts x_0..x_{n-1} (int64).
//  - kAngleCounter32: a wrapping 32-bit angle counter (low 32 bits of the value), unwrapped exactly as long as
//    consecutive valid samples differ by less than 2^31 counts.
//  The LSB (rad, or rad/s, per count) is configuration of the readout (sf/readout.hpp), never used here.
//
// Missing data: a sample marked kMissing or kSaturated is never guessed. For rate input the angle cannot
// be integrated across it, so every increment whose span contains it is skipped; for angle input the
// missing point is skipped by every increment that uses it. Counts say what was used; `skipped` says
// how many increments a gap or an overflow removed.
//
// Overlap:
//  - full (overlap_p == 0): every increment at stride tau0 (the exact overlapping estimator, as Stable32's
//    OADEV/OHDEV and TIE rms).
//  - bounded (overlap_p == P >= 1): level k keeps the angle decimated by d_k, the largest divisor of m_k not
//    above max(1, m_k / P) (= m_k / P on an octave ladder with P a power of two); increments start every d_k
//    samples, so each level holds N * (m_k / d_k) + 1 angle points whatever m_k is.
//
// Live estimate (live_window_points == W > 0): a sliding window of the increments completed in the last
// W..2W angle points (two snapshots of the cumulative sums rotate every W points); its count is exact, so
// its EDF is computed like the cumulative one. Effective count: between W - N m and 2W - N m increments
// (times 1/d_k in bounded mode).
//
// State bytes (all inside the caller's storage; `state_bytes()` returns the exact figure):
//   sizeof(Header) + 12 L + 32 R + L (each table rounded up to 16 bytes)
//   + L * max_order * 40 * (1 + 2 * [live])                               (Accumulator: count, sum, sum sq.)
//   + 8 * sum over rings r of (max_order * lag_r + 1)                    (int64 angle points)
//   where L = number of tau values, R = number of distinct decimations d (rings are shared by levels with
//   the same d; lag_r = the largest m/d on ring r). Octave ladder to 2^24 (L = 25), N = 4, P = 16, no live:
//   21 rings of 65 points = 10 920 B of history + 4 000 B of sums + tables = 16 088 B (< 16 KiB; a test pins
//   it). With the live window add 2 * 4 000 B.
//
// Per-sample cost: a scan of the rings in ascending d that stops at the first ring not taking the sample
// when the later ones are multiples of it (octave ladders: ~2 ring checks per sample), plus for each level
// whose ring takes the sample (every sample when d = 1, every d-th otherwise): max_order + 1 loads,
// max_order (max_order + 1) / 2 subtractions, max_order (64x64->128 square + 128-bit adds + count).
// Bounded octave ladder with P = 16: about log2(P) + 2 = 6 level updates per sample. Measured (x86-64,
// g++ 12 -O3, callgrind, bench/icount.sh): push() ~1 500 instructions/sample for N = 1..4, ~1 300 for
// N = 1..3; push_block() 72 for N = 1..4, 52 for N = 1..3 (145 for full overlap to m = 4096, N = 1..4; AVX2
// kernels, valgrind has no AVX-512).
//
// Limits: angle points are int64. Rate integration that would overflow int64 re-bases the angle (counted
// in `input_overflows`, treated like a gap). While every angle point in the history has |x| < 2^58 the
// difference table cannot overflow (|d^4| <= 16 * 2^58); beyond that each subtraction is checked, and an
// increment whose computation overflows int64, or whose square would carry the 128-bit sum past 2^128, is
// skipped and its estimate flagged `overflowed`. The sum of increments cannot overflow (|sum| < 2^64 * 2^63).
// With |d^N| < 2^40 (16-bit rates, m <= 2^24) the sum of squares cannot overflow before 2^48 increments
// (8 900 years at 1 kHz).
//
// No heap, no exceptions, no floating point, no OS calls. All mutable state lives in the caller's storage,
// which is position-independent (offsets, not pointers): it can be saved and restored byte for byte
// (see export_state()/import_state()).
#pragma once

#include <cstddef>
#include <cstdint>

#include "fixed/wide_int.hpp"

#ifndef DRIFTWATCH_SF_MAX_ORDER
#define DRIFTWATCH_SF_MAX_ORDER 4
#endif

namespace driftwatch::sf {

inline constexpr unsigned kMaxOrder = DRIFTWATCH_SF_MAX_ORDER;
static_assert(kMaxOrder >= 1 && kMaxOrder <= 4, "DRIFTWATCH_SF_MAX_ORDER must be 1..4");

enum class InputKind : std::uint8_t { kRateCounts = 0, kAngleCounts = 1, kAngleCounter32 = 2 };
enum class SampleStatus : std::uint8_t { kValid = 0, kMissing = 1, kSaturated = 2 };

enum class ConfigStatus : std::uint8_t {
  kOk = 0,
  kBadOrder,          // max_order outside 1..kMaxOrder
  kNoTaus,            // empty m list
  kTausNotAscending,  // m list not strictly ascending, or m == 0
  kBadKind,           // unknown InputKind
  kTooManyLevels,     // more than kMaxLevels tau values
  kTooLarge,          // state would exceed 4 GiB
  kStorageTooSmall,   // storage_bytes < state_bytes(config)
  kStorageMisaligned, // storage not 16-byte aligned
};

const char* to_string(ConfigStatus s);

// Why persisted estimator bytes are refused (check_state(); import_state() takes only kOk). Beyond the
// configuration they must hold the invariants push() and the readouts rely on.
enum class StateStatus : std::uint8_t {
  kOk = 0,
  kNotReady,            // this estimator has no configuration (init() not called) or no bytes were given
  kWrongSize,           // not state_bytes() of this configuration
  kOtherFormat,         // magic or layout version
  kOtherConfiguration,  // fingerprint or a structural field (levels, rings, offsets) differs from this one's
  kBadPosition,         // point index, barrier, live snapshots and countdown, ring positions inconsistent
  kBadCounters,         // sample, point, missing, saturated or overflow counts inconsistent with each other
  kBadSums,             // an accumulator with more increments than could have been formed, live snapshots not
                        // nested (older <= newer <= cumulative), or an overflow bit of an order not kept
  kBadPoints,           // an angle point at or beyond 2^58 in magnitude (the fast path's bound) while the state
                        // says none is
};

const char* to_string(StateStatus s);

struct Config {
  InputKind kind = InputKind::kRateCounts;
  unsigned max_order = 3;                  // estimates for N = 1..max_order
  const std::uint32_t* m_list = nullptr;   // tau multiples m, strictly ascending; copied at init()
  std::size_t m_count = 0;
  std::uint32_t overlap_p = 0;             // 0: full overlap; P >= 1: bounded memory
  std::uint32_t live_window_points = 0;    // 0: no live estimate
};

// Exact sums for one (order N, m). Values are in angle counts (sum) and counts^2 (sum of squares).
struct Accumulator {
  std::uint64_t count = 0;
  wide::I128 sum{};
  wide::U128 sumsq{};
};
static_assert(sizeof(Accumulator) == 40, "Accumulator layout");

// What a readout sees for one (N, m).
struct RawEstimate {
  unsigned order = 0;
  std::uint32_t m = 0;            // tau = m * tau0
  std::uint32_t decimation = 1;   // d: increments start every d samples
  std::uint64_t count = 0;        // increments used
  std::uint64_t skipped = 0;      // increments a gap or an overflow removed
  bool overflowed = false;        // at least one increment was dropped because of overflow
  wide::I128 sum{};               // sum of d^N, angle counts
  wide::U128 sumsq{};             // sum of (d^N)^2, counts^2
};

// Run-time events, monotonic since reset.
struct Counters {
  std::uint64_t points = 0;           // angle points formed (n + 1 for n rate samples)
  std::uint64_t samples = 0;          // push() calls
  std::uint64_t missing = 0;          // samples marked missing
  std::uint64_t saturated = 0;        // samples marked saturated
  std::uint64_t input_overflows = 0;  // angle re-based because int64 integration would overflow
};

class Estimator {
 public:
  static constexpr std::size_t kMaxLevels = 64;
  static constexpr std::size_t kStorageAlign = 16;

  // Validates a configuration without storage.
  [[nodiscard]] static ConfigStatus validate(const Config& config);
  // Exact number of storage bytes init() needs for `config` (0 if the configuration is invalid).
  [[nodiscard]] static std::size_t state_bytes(const Config& config);

  // Lays the state out in `storage` (16-byte aligned, at least state_bytes(config) bytes) and resets it.
  [[nodiscard]] ConfigStatus init(const Config& config, void* storage, std::size_t storage_bytes);
  bool ready() const { return base_ != nullptr; }

  // Forgets all samples, keeps the configuration.
  void reset();

  // One sample. `value_counts`: rate counts, angle counts, or the raw 32-bit counter in the low 32 bits.
  void push(std::int64_t value_counts, SampleStatus status = SampleStatus::kValid);

  // n valid samples at once: the same state, byte for byte, as n calls of push(). Faster: the samples go in
  // chunks of up to 4096 (256 on bare metal); each ring's levels run over the chunk's points it takes as
  // straight loops (AVX2 on x86-64 when the CPU has it) with 64-bit partial sums per run of <= 2048
  // increments: one square per increment while every |d^N| <= 2^26 in the run, three 32 x 32 -> 64 products
  // (d split at bit 26) while every |d^N| <= 2^51, otherwise the 128-bit per-increment path; the same exact
  // sums in every case. A ring whose history fits (max_order * lag <= 256) is read as one array with its
  // history copied in front; a ring taking fewer than 32 points of a chunk takes them one by one as push()
  // does. Stack: 8 * (2 * 256 + 1.5 * 4096) bytes (54 KiB; 4 KiB on bare metal).
  void push_block(const std::int64_t* values_counts, std::size_t n);

  std::size_t level_count() const;
  unsigned max_order() const;
  InputKind kind() const;
  std::uint32_t overlap_p() const;
  std::uint32_t m_at(std::size_t level) const;
  std::uint32_t decimation_at(std::size_t level) const;
  bool has_live() const;

  RawEstimate cumulative(std::size_t level, unsigned order) const;
  // The sliding-window estimate; equals cumulative() when live_window_points == 0.
  RawEstimate live(std::size_t level, unsigned order) const;
  Counters counters() const;

  // The whole state as bytes, for persistence: export copies state_bytes() bytes; import takes them only when
  // check_state() finds them sound and returns false otherwise, leaving the current state untouched.
  std::size_t export_state(void* out, std::size_t out_bytes) const;
  [[nodiscard]] bool import_state(const void* in, std::size_t in_bytes);
  // Field by field, without taking anything: the bytes belong to this configuration (header, levels, rings)
  // and hold the invariants the per-sample path assumes: positions (t_next, barrier, ring heads and next
  // points, live snapshots W apart and the countdown between them), counters (points = t_next, samples =
  // points - 1 for rate input, missing + saturated <= samples), sums (each count at most the increments
  // formed by its point index, live snapshots nested), and, unless the sticky `wide` flag is set, every
  // history point below 2^58 in magnitude (else the unchecked difference table could overflow int64).
  // O(state bytes), no allocation.
  [[nodiscard]] StateStatus check_state(const void* in, std::size_t in_bytes) const;
  std::size_t used_bytes() const;

 private:
  struct Header;
  struct Level;
  struct Ring;

  Header* header();
  const Header* header() const;
  Level* levels();
  const Level* levels() const;
  Ring* rings();
  const Ring* rings() const;
  Accumulator* acc(std::size_t set);
  const Accumulator* acc(std::size_t set) const;
  std::int64_t* points(std::uint32_t offset);
  void push_point(std::int64_t x, bool point_missing);
  void update_level(Level& lv, const Ring& ring, std::uint64_t t);
  void accumulate_points(Level& lv, std::int64_t* p, unsigned v);
  void push_block_chunk(const std::int64_t* values, std::size_t n);
  struct RingSource;
  struct LinearSource;
  template <class Source>
  void block_level(Level& lv, const Ring& ring, const Source& src, std::size_t n, std::uint64_t t_first);
  void rotate_live();
  RawEstimate make_estimate(std::size_t level, unsigned order, const Accumulator& a) const;

  unsigned char* base_ = nullptr;
};

}  // namespace driftwatch::sf
