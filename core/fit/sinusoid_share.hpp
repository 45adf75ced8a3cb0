// A sinusoidal rate's exact share of the covariances between structure-function estimates of one record
// (fit.cpp's sandwich, poly_means.cpp's mean increments). The sinusoid has a fixed amplitude A and a phase
// uniform on [0, 2 pi): not a Gaussian line, whose random amplitude would make D_hat as uncertain as its own
// size. Its angle is Re[C e^{i w t}], |C| = A / w, w = 2 pi f; the N-th increment at t is Re[H C e^{i w t}],
// H = (e^{i w tau} - 1)^N (Eq. 4). Over the estimate's increments t_j = j d tau0, j < count (the full record
// from x_0 at stride d):
//   mean_j s_a^2 - D_a = Re[H_a^2 C^2 M_a] / 2,  M = mean_j e^{2 i w t_j}      (D_a the random-phase D^N)
//   mean_j s_a         = Re[H_a C m_a],          m = mean_j e^{i w t_j}
// and, averaged over the phase,
//   Cov(squares' phase terms) = |C|^4 / 8 Re[H_a^2 M_a conj(H_b^2 M_b)]
//   Cov(means)                = |C|^2 / 2 Re[H_a m_a conj(H_b m_b)].
// Cost: O(N) complex multiplications. No heap.
#pragma once

#include <cmath>
#include <complex>
#include <cstdint>

#include "model/sf_point.hpp"

namespace driftwatch::fit {

struct SinusoidShare {
  double square_cov = 0.0;
  double mean_cov = 0.0;
};

// amp: A (rad/s), freq_hz: f, tau0: the sample period of both estimates.
inline SinusoidShare sinusoid_share(double amp, double freq_hz, double tau0, const model::SfPoint& a,
                                    const model::SfPoint& b) {
  using Cx = std::complex<double>;
  const double w = 2.0 * 3.14159265358979323846 * freq_hz;
  auto h = [&](const model::SfPoint& q) {
    const Cx e = std::polar(1.0, w * q.tau_s) - 1.0;
    Cx r = 1.0;
    for (unsigned k = 0; k < q.order; ++k) r *= e;
    return r;
  };
  // mean_j e^{i theta j}, j < c: e^{i (c-1) theta / 2} sin(c theta / 2) / (c sin(theta / 2)).
  auto geometric_mean = [](double theta, std::uint64_t c) {
    const double sh = std::sin(0.5 * theta);
    const double n = static_cast<double>(c);
    if (std::fabs(sh) < 1e-300 || c <= 1U) return std::polar(1.0, 0.5 * (n - 1.0) * theta);
    return std::polar(std::sin(0.5 * n * theta) / (n * sh), 0.5 * (n - 1.0) * theta);
  };
  const double step_a = w * tau0 * static_cast<double>(a.decimation);
  const double step_b = w * tau0 * static_cast<double>(b.decimation);
  const Cx ha = h(a);
  const Cx hb = h(b);
  const double c2 = (amp / w) * (amp / w);
  SinusoidShare s;
  s.square_cov = c2 * c2 / 8.0 *
                 std::real(ha * ha * geometric_mean(2.0 * step_a, a.count) *
                           std::conj(hb * hb * geometric_mean(2.0 * step_b, b.count)));
  s.mean_cov = 0.5 * c2 * std::real(ha * geometric_mean(step_a, a.count) * std::conj(hb * geometric_mean(step_b, b.count)));
  return s;
}

}  // namespace driftwatch::fit
