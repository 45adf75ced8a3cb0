// Deterministic elementary functions for the simulator: built from IEEE-754 +, -, *, /, sqrt, floor and
// frexp/ldexp only (all exactly specified), so they return the same bits on every IEEE-754 machine when
// compiled without floating-point contraction (the sim library uses -ffp-contract=off). std::log, std::exp
// and std::sin are not required to be correctly rounded and differ between C libraries and architectures;
// the generated samples must not.
//
// Accuracy (checked against the C library in tests/sim/test_rng.cpp): log, exp, expm1 within 4 ulp;
// sin_2pi / cos_2pi of a phase in cycles within 4e-16 absolute. Defined out of line in det_math.cpp, which
// is compiled with -ffp-contract=off whoever includes this header.
#pragma once

#include "math_constants.hpp"

namespace driftwatch::sim::det {

using ::driftwatch::kPi;
// ln 2 split so that k * kLn2Hi is exact for |k| < 2^11 (fdlibm's constants).
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;
inline constexpr double kInvLn2 = 1.44269504088896338700e+00;

// Natural logarithm; x <= 0 gives -inf (x == 0) or NaN; +inf gives +inf.
double log(double x);
// e^x.
double exp(double x);
// e^x - 1 without cancellation for small |x|.
double expm1(double x);
// sin(2 pi cycles), cos(2 pi cycles) for a phase given in cycles (any magnitude; only its fraction counts).
double sin_2pi(double cycles);
double cos_2pi(double cycles);
// The fractional part of a * b, in [0, 1), from the exact product (Dekker's two-product, no FMA): phase
// in cycles = f * t stays accurate to ~1e-16 cycles however large t grows.
double frac_of_product(double a, double b);

}  // namespace driftwatch::sim::det
