// The normal generators of rng.hpp. Compiled with -ffp-contract=off (CMakeLists.txt).
#include "sim/rng.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "sim/det_math.hpp"

namespace driftwatch::sim {
namespace {

// Ziggurat of f(x) = exp(-x^2 / 2) (unnormalised) with 256 layers of area kV each. kR is the right edge of
// the base layer's rectangle part; kV = R f(R) + integral_R^inf f. Both solved with mpmath at 50 digits so
// that the top layer closes at x = 0 (the recursion below ends at f(x[255]) + kV / x[255] = 1).
constexpr double kZigR = 3.654152885361009;
constexpr double kZigV = 0.004928673233974655;
constexpr unsigned kZigLayers = 256;

struct ZigguratTable {
  double x[kZigLayers + 1];  // x[0] = V / f(R) (base layer's width), x[1] = R, decreasing, x[256] = 0
  double f[kZigLayers + 1];  // f(x[i]); f[256] = 1
  // Layer i's wedge test, y < f(x) on [x[i+1], x[i]], first against the chord through the layer's corners,
  // chord(x) = f[i+1] + (x - x[i+1]) slope[i]: f is within chord_err[i] of it (linear interpolation's
  // max|f''| dx^2 / 8, times 1.01, plus 1e-13 for the rounding of the chord, of the table and of det::exp,
  // all below 1e-15). Only a y within chord_err[i] of the chord needs det::exp, and the outcome is the
  // same as with det::exp alone.
  double slope[kZigLayers];
  double chord_err[kZigLayers];
  ZigguratTable() {
    const double fr = det::exp(-0.5 * kZigR * kZigR);
    x[0] = kZigV / fr;
    x[1] = kZigR;
    f[0] = fr;  // unused (the base layer is a rectangle of height f(R) plus the tail)
    f[1] = fr;
    for (unsigned i = 1; i + 1 < kZigLayers; ++i) {
      // Layer i spans heights f(x[i]) .. f(x[i+1]) with area x[i] (f(x[i+1]) - f(x[i])) = V.
      f[i + 1] = f[i] + kZigV / x[i];
      x[i + 1] = std::sqrt(-2.0 * det::log(f[i + 1]));
    }
    x[kZigLayers] = 0.0;
    f[kZigLayers] = 1.0;
    // |f''(x)| = |x^2 - 1| f(x) falls on [0, 1], rises on [1, sqrt 3] and falls beyond: on a layer its
    // largest value is at an end or at sqrt 3.
    const double sqrt3 = std::sqrt(3.0);
    slope[0] = 0.0;
    chord_err[0] = 0.0;
    for (unsigned i = 1; i < kZigLayers; ++i) {
      const double a = x[i + 1];
      const double b = x[i];
      slope[i] = (f[i] - f[i + 1]) / (b - a);
      double m = std::max(std::fabs(a * a - 1.0) * f[i + 1], std::fabs(b * b - 1.0) * f[i]);
      if (a < sqrt3 && sqrt3 < b) m = std::max(m, 2.0 * det::exp(-1.5));
      chord_err[i] = 1.01 * m * (b - a) * (b - a) / 8.0 + 1e-13;
    }
  }
};

const ZigguratTable& ziggurat_table() {
  static const ZigguratTable t;  // thread-safe one-time initialisation
  return t;
}

}  // namespace

double Normal::next_polar() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u = 0.0;
  double v = 0.0;
  double s = 0.0;
  do {
    u = 2.0 * rng_.uniform01() - 1.0;
    v = 2.0 * rng_.uniform01() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * det::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

namespace {

// The draws off the fast path (rare: the base layer's tail is ~1/15 of its draws, the wedges a few per cent of
// a layer's), out of line so that the fast path stays small. The generator goes in and out by value, so that
// its state can stay in registers on the fast path.
struct ZigguratSlow {
  Xoshiro256ss rng;
  double x;
  bool accepted;
};
[[gnu::noinline]] ZigguratSlow ziggurat_slow(Xoshiro256ss rng, const ZigguratTable& t, unsigned i, double x) {
  if (i == 0U) {
    // The tail beyond R (Marsaglia 1964): a = -ln(U1) / R, accepted when -2 ln(U2) > a^2; exact.
    double a = 0.0;
    double b = 0.0;
    do {
      a = -det::log(1.0 - rng.uniform01()) / kZigR;  // 1 - U in (0, 1]
      b = -det::log(1.0 - rng.uniform01());
    } while (b + b < a * a);
    return {rng, kZigR + a, true};
  }
  // The wedge of layer i: a uniform height in the layer, accepted under the curve.
  const double y = t.f[i] + rng.uniform01() * (t.f[i + 1] - t.f[i]);
  const double chord = t.f[i + 1] + (x - t.x[i + 1]) * t.slope[i];
  if (y < chord - t.chord_err[i]) return {rng, x, true};
  if (y > chord + t.chord_err[i]) return {rng, x, false};
  return {rng, x, y < det::exp(-0.5 * x * x)};
}

// x >= 0 with the sign bit `sign` (0 or 1 << 63): -x when it is set, bit for bit, without a branch (the sign
// is a fair coin: a branch on it is mispredicted half the time).
inline double with_sign(double x, std::uint64_t sign) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  bits |= sign;
  std::memcpy(&x, &bits, sizeof bits);
  return x;
}

inline double ziggurat(Xoshiro256ss& rng, const ZigguratTable& t) {
  for (;;) {
    const std::uint64_t u = rng.next_u64();
    const unsigned i = static_cast<unsigned>(u & 0xFFU);
    const std::uint64_t sign = (u & 0x100U) << 55U;  // bit 8, the sign, moved to bit 63
    const double x = static_cast<double>(u >> 11) * 0x1.0p-53 * t.x[i];
    if (x < t.x[i + 1]) return with_sign(x, sign);  // inside the next layer's width: under the curve
    const ZigguratSlow s = ziggurat_slow(rng, t, i, x);
    rng = s.rng;
    if (s.accepted) return with_sign(s.x, sign);
  }
}

}  // namespace

double Normal::next_ziggurat() { return ziggurat(rng_, ziggurat_table()); }

void Normal::fill(double* out, std::size_t n) {
  if (method_ != NormalMethod::kZiggurat) {
    for (std::size_t k = 0; k < n; ++k) out[k] = next_polar();
    return;
  }
  const ZigguratTable& t = ziggurat_table();
  Xoshiro256ss rng = rng_;  // a local copy: its state stays in registers across the draws
  for (std::size_t k = 0; k < n; ++k) out[k] = ziggurat(rng, t);
  rng_ = rng;
}

}  // namespace driftwatch::sim
