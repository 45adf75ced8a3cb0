// Physical readout of a structure-function estimate (double precision; not on the per-sample path).
//
//   sf   = D^N(tau)  = sum (d^N)^2 / count * angle_lsb^2          Eq. 5 (raw second moment, no mean removed)
//   mean = E[d^N]    = sum d^N / count * angle_lsb                 deterministic term of Eq. 8 (docs/paper.md note 7)
//   var  = sf - mean^2                                              the random part alone
//   dev  = sqrt(D^1)                                  for N = 1 (TIE rms)
//        = sqrt(D^N / (C(2N-2, N-1) tau^2))           for N >= 2 (N = 2: overlapping Allan deviation,
//                                                      N = 3: overlapping Hadamard deviation, NIST SP 1065 §5.2.4, 5.2.9)
// Units: angle_lsb is the angle per count (rad, deg, or a phase unit); for rate input it is
// rate_lsb * tau0. sf is in angle_unit^2, mean in angle_unit, dev in angle_unit/s for N >= 2
// (the rate unit: Allan deviation of the drift rate) and angle_unit for N = 1.
#pragma once

#include <cmath>
#include <cstdint>

#include "sf/estimator.hpp"

namespace driftwatch::sf {

struct Scale {
  double tau0_s = 1.0;     // sample period, s
  double angle_lsb = 1.0;  // angle unit per angle count
};

struct Readout {
  unsigned order = 0;
  std::uint32_t m = 0;
  double tau_s = 0.0;
  std::uint64_t count = 0;
  std::uint64_t skipped = 0;
  bool overflowed = false;
  bool valid = false;  // count > 0 and no overflow
  double sf = 0.0;     // angle_unit^2
  double mean = 0.0;   // angle_unit
  double var = 0.0;    // angle_unit^2
  double dev = 0.0;    // angle_unit (N = 1) or angle_unit / s (N >= 2)
};

// C(2N-2, N-1): 1, 2, 6, 20 for N = 1..4 (the white-rate factor of D^N; docs/paper.md closed forms).
constexpr double dev_divisor(unsigned order) {
  double c = 1.0;
  const unsigned n = 2U * order - 2U;
  const unsigned k = order - 1U;
  for (unsigned i = 1; i <= k; ++i) c = c * static_cast<double>(n - k + i) / static_cast<double>(i);
  return c;
}

// "dev" from a structure-function value.
inline double dev_from_sf(unsigned order, double sf, double tau_s) {
  if (order == 1U) return std::sqrt(sf);
  return std::sqrt(sf / (dev_divisor(order) * tau_s * tau_s));
}

inline Readout read(const RawEstimate& e, const Scale& s) {
  Readout r;
  r.order = e.order;
  r.m = e.m;
  r.tau_s = static_cast<double>(e.m) * s.tau0_s;
  r.count = e.count;
  r.skipped = e.skipped;
  r.overflowed = e.overflowed;
  r.valid = e.count > 0U && !e.overflowed;
  if (e.count == 0U) return r;
  const double n = static_cast<double>(e.count);
  r.sf = wide::to_double(e.sumsq) / n * s.angle_lsb * s.angle_lsb;
  r.mean = wide::to_double(e.sum) / n * s.angle_lsb;
  r.var = r.sf - r.mean * r.mean;
  if (r.var < 0.0) r.var = 0.0;  // rounding only: sum of squares >= (sum)^2 / count exactly
  r.dev = dev_from_sf(e.order, r.sf, r.tau_s);
  return r;
}

}  // namespace driftwatch::sf
