// The sandwich covariance of the fitted parameters (fit.hpp): C = A^-1 B A^-1, A = J^T W J, B = J^T W Sigma W J,
// Sigma_ab = Cov(ln D_a, ln D_b) of two SF estimates of the same record under the fitted model (Gaussian
// increments, their cross-covariance from the components' variograms), and chi2's two-moment match from
// tr(W Sigma), tr((W Sigma)^2) (FitResult::chi2_scale, chi2_edof). Internal to core/fit.
#pragma once

#include "fit/problem.hpp"

namespace driftwatch::fit::detail {

// Cov(D_hat_a, D_hat_b) of two overlapping SF estimates of the same record under the model (Gaussian
// increments): 2 sum_L C_ab(L)^2 * T / (n_a d_a n_b d_b), C_ab(L) the cross-covariance of the two increment
// sequences at lag L samples (from the variogram, Eq. 6 form), T the common time span in samples. The smooth
// part of C is summed at a lag stride h = max(1, min(m_a, m_b) / 4) over |L| <= 3 (N_a m_a + N_b m_b) + 8;
// the white-angle part (a comb of spikes) exactly.
double estimate_covariance(const model::Params& p, const model::SfPoint& a, const model::SfPoint& b,
                           double* mean_cov = nullptr, bool lag_sums = true);

// C at theta over the parameters `a` keeps (A with the inactive rows and columns replaced by the identity),
// ainv = a^-1; bias_from_mean: a1 held from the mean increments (no a1 cross term in D^1). Sets
// out.chi2_scale and out.chi2_edof (per point: FitResult's is that times dof). Needs (m, count, decimation) on
// every usable point and the closed forms (no FitOptions::model).
void sandwich_covariance(Workspace& w, const Vec& theta, const Mat& a, const Mat& ainv, bool bias_from_mean,
                         FitResult& out, Mat& cov);

}  // namespace driftwatch::fit::detail
