// The structure functions explain works on: D^N(tau) for N = 1..3 on a half-octave ladder of m
// (m = 1, 2, 3, 4, 6, 8, 11, 16, 23, ...: round(2^(k/2)), deduplicated), computed by the core estimator
// through io::run_sf (full overlap, rate input), so the measurement, the Monte Carlo replicas and the
// hold-out halves all go through the same estimator. Half octaves (not octaves) give the sinusoid's bump and
// nulls (tau ~ 0.37/f, 1/f) enough points to be seen.
//
// Units: SI. Rate counts times lsb_rad_s are rad/s; sf in rad^2.
// Cost: one run_sf over the record: about 0.03 s of CPU per 10^6 samples (38 levels, 3 orders; the stage
// "structure functions" of driftlab explain --timing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sf/estimator.hpp"

namespace driftwatch::explain {

inline constexpr unsigned kOrders = 3;  // N = 1..3 (Eq. 5, 16)

struct SfPoint {
  unsigned order = 0;
  std::uint32_t m = 0;
  double tau_s = 0.0;
  double sf = 0.0;           // D^N(tau), rad^2
  std::uint64_t count = 0;   // increments used
};

struct RecordSf {
  double tau0_s = 0.0;
  std::uint64_t samples = 0;       // rate samples
  std::vector<SfPoint> points;     // by m, then order; only points with count >= kMinIncrements and sf > 0
};

// Increments an estimate must have to be used (N m <= points - kMinIncrements).
inline constexpr std::uint64_t kMinIncrements = 16;

// Half-octave m ladder with N_max m <= samples + 1 - kMinIncrements.
std::vector<std::uint32_t> half_octave_ladder(std::uint64_t samples);

// D^N of rate counts (valid where status is kValid or status is empty), lsb in rad/s per count.
// Throws io::InputError when the record is too short for any tau.
RecordSf record_sf(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status,
                   double lsb_rad_s, double tau0_s);

}  // namespace driftwatch::explain
