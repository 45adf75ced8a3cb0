// The polynomial drift terms (a1..a4, Eq. 1) from the MEAN N-th increments, the random part from the
// centred second moments: the split the estimator's sums make possible (sf::Readout::mean = sum d^N / count,
// docs/paper.md note 7; Eq. 8: the deterministic term is the squared mean, Eq. 9: a degree-(k-1) rate term
// reaches the orders N <= k only).
//
// Why. D^N_hat = mean (mu + e)^2 mixes the deterministic increment mu with the noise e. Fitting a2..a4 as
// magnitudes from D^N (fit.hpp's default) weights those points by the noise type's EDF, which says nothing
// about how precisely a deterministic term is measured: on a ramp in white rate noise the fitted |a2| was
// biased by +0.7 standard errors (2-stderr coverage 0.85) and a4 by +5 % (coverage 0.20), with a3 never
// identifiable next to a4 (tests/fit/test_fit_recovery.cpp, run on the magnitude path). Here:
//   * the means are linear in the coefficients: mean_j d^N Phi_poly(t_j) = sum_k a_k X_Nk with
//     Phi_poly(t) = sum_k a_k t^k / k (the rate a1 + a2 t + a3 t^2 + a4 t^3, Eq. 1) and
//         X_Nk = (1/k) sum_{q=0..k-N} C(k, q) tau^(k-q) delta(k-q, N) <t^q>,
//         delta(p, N) = sum_l (-1)^(N-l) C(N, l) l^p  (= N! S(p, N), Stirling numbers of the second kind),
//     <t^q> the mean of t_j^q over the point's increments t_j = j d tau0, j = 0..count-1 (closed power sums).
//     X_NN = (N-1)! tau^N, the Eq. 8 deterministic term (docs/paper.md note 1), does not depend on t; the
//     others (N < k) do, through the record's time origin: a_k for k < (the highest fitted index) are the
//     coefficients about t = 0 at the first angle point x_0.
//   * a = (X^T V^-1 X)^-1 X^T V^-1 mean (generalised least squares), Cov(a) = (X^T V^-1 X)^-1, V the exact
//     finite-record covariance of the noise's mean increments under the fitted random part
//     (mean_increment_covariance()): the overlapping sum telescopes to N blocks of m / d points at each end of
//     the record, so the means are far more precise than D^N suggests (and the stationary approximation of
//     fit.cpp's sandwich, sum_L C(L) = 0 for N >= 2 and white rate, would call them exact). The signed
//     coefficients come out (signs were lost in D^N).
//   * the random components are fitted (fit_sf, the set without bias/ramp/poly) to the centred second
//     moments sf - mean^2 (the sample variance of the increments) at the orders N >= k_max, where every
//     fitted polynomial term's increment is constant in t and so removed exactly.
// The residual chi2 of the means (mean_chi2 / mean_dof in FitResult) says whether the polynomial explains
// them (an unmodelled higher term makes lower-order means depend on the window).
//
// When it applies (poly_means_applies): the set has ramp or poly and at least one random component; no
// caller's model, per-point log weights or held polynomial parameters (FitOptions); every point at the
// orders used carries its mean (has_mean), m, count and decimation with m a multiple of decimation.
// Otherwise fit_sf keeps fitting magnitudes from D^N.
//
// Assumptions (exact when they hold, otherwise approximate): the point's increments are the contiguous
// full record from x_0 at stride `decimation` (the cumulative estimate of a gap-free record: count =
// (n + 1 - N m) / d); gaps shift the positions (the time-dependent X_Nk, N < k, and V then approximate).
// Order-1 rows are not used with rrw or bias_instability in the set (their order-1 mean increment is not
// stationary, their variogram only generalised), so a1 is then unresolved.
//
// Limits and cost: at most kMaxMeanRows mean rows (the smallest taus are dropped beyond); V costs
// O(rows^2 (2N)^2 * 256) variogram evaluations (block sums subsampled to 256 lag groups where the blocks
// meet, 32 where they are apart), a few ms for 11 rows to m = 1024. Fixed-size Eigen (64 x 64), no heap;
// stack ~100 KiB plus one nested fit_sf call.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fit/fit.hpp"
#include "model/components.hpp"
#include "model/sf_point.hpp"

namespace driftwatch::fit {

inline constexpr std::size_t kMaxMeanRows = 64;

// X_Nk: mean over the point's increments of the N-th increment of t^k / k (k = 1..4), tau = m tau0,
// increments at t_j = j d tau0, j = 0..count-1. 0 for k < N.
double mean_increment_design(unsigned order, std::uint64_t m, double tau0_s, std::uint64_t count,
                             std::uint32_t decimation, unsigned k);

// Cov(mean e_a, mean e_b) of the noise's mean N-th increments of two estimates of the same record under the
// random components of `random_part` (present ones; deterministic components are ignored), exactly:
// -1/2 sum_ik w_a(i) w_b(k) G((i - k) tau0) over the telescoped block weights w, G the components'
// variograms (model::component_variogram), white angle by its coincident points. tau0 = tau_s / m of a.
// Requires m % decimation == 0 on both; for rrw / bias_instability only orders >= 2 are meaningful.
double mean_increment_covariance(const model::Params& random_part, const model::SfPoint& a, const model::SfPoint& b);

// True when fit_sf takes the mean-increment path for these inputs (see above).
bool poly_means_applies(const model::SfPoint* points, std::size_t count, const ComponentSet& set,
                        const FitOptions& options);

// The mean-increment path (fit_sf calls it when poly_means_applies): the random part by fit_sf on the
// centred moments, then the polynomial by generalised least squares on the means. Fills `out` like fit_sf
// (params signed for bias/ramp/poly, stderr from Cov(a), poly_from_mean set); kSingular when V or X^T V^-1 X
// cannot be factorised.
FitStatus fit_sf_poly_means(const model::SfPoint* points, std::size_t count, const ComponentSet& set,
                            const FitOptions& options, FitResult& out);

}  // namespace driftwatch::fit
