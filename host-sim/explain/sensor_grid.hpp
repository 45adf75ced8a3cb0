// The sensor's own LSB in a recording column: the greatest common divisor of its valid counts (ADIS16405:
// 0.05 deg/s on the reader's 0.01 grid, so gcd 5). driftlab explain quantises its Monte Carlo replicas on it,
// and driftsim inject puts the record with an added effect back on it, so both see the sensor's grid.
// Cost: one pass over the counts. Header only (no floating point).
#pragma once

#include <cstdint>
#include <numeric>

#include "io/recording.hpp"

namespace driftwatch::explain {

// gcd of |count| over the valid samples; 1 when every valid count is 0 or none is valid.
inline std::int64_t sensor_lsb_counts(const io::Column& col) {
  std::int64_t g = 0;
  for (std::size_t k = 0; k < col.counts.size(); ++k)
    if (col.status[k] == sf::SampleStatus::kValid) g = std::gcd(g, col.counts[k] < 0 ? -col.counts[k] : col.counts[k]);
  return g > 0 ? g : 1;
}

}  // namespace driftwatch::explain
