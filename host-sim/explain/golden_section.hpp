// Golden-section search for the maximum of a unimodal function on [lo, hi] (explain's 1-D refinements:
// periodogram.cpp's peak frequency, window_means.cpp's amplitudes). Returns the midpoint of the final
// bracket after `iterations` shrinks by 0.618.
#pragma once

#include <cmath>

namespace driftwatch::explain {

template <class F>
double golden_argmax(F&& f, double lo, double hi, int iterations) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = hi - g * (hi - lo), d = lo + g * (hi - lo);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < iterations; ++it) {
    if (fc > fd) {
      hi = d;
      d = c;
      fd = fc;
      c = hi - g * (hi - lo);
      fc = f(c);
    } else {
      lo = c;
      c = d;
      fc = fd;
      d = lo + g * (hi - lo);
      fd = f(d);
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace driftwatch::explain
