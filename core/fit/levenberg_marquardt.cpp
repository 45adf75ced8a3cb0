#include "fit/levenberg_marquardt.hpp"

#include <cmath>

namespace driftwatch::fit::detail {

LmOutcome levenberg_marquardt(Workspace& w, Vec& theta, unsigned max_iter, double tol) {
  LmOutcome out;
  Mat a;
  Vec g;
  double chi2 = evaluate(w, theta, &a, &g);
  double lambda = 1e-3;
  for (unsigned it = 0; it < max_iter; ++it) {
    out.iterations = it + 1U;
    if (!std::isfinite(chi2)) break;
    // Parameters pinned at the lower bound with the gradient pushing further down leave the problem.
    for (std::size_t j = 0; j < w.np; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      if (w.active[j] && theta(jj) <= w.lo[j] && g(jj) < 0.0) w.active[j] = false;
    }
    double max_diag = 0.0;
    for (std::size_t j = 0; j < w.np; ++j) {
      if (w.active[j]) max_diag = std::fmax(max_diag, a(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)));
    }
    if (!(max_diag > 0.0)) {
      out.converged = true;
      break;
    }
    bool accepted = false;
    while (!accepted) {
      Mat m = a;
      for (std::size_t j = 0; j < kMaxFitParams; ++j) {
        const auto jj = static_cast<Eigen::Index>(j);
        if (j >= w.np || !w.active[j]) {
          m.row(jj).setZero();
          m.col(jj).setZero();
          m(jj, jj) = 1.0;
        } else {
          m(jj, jj) += lambda * (a(jj, jj) + 1e-12 * max_diag);
        }
      }
      Vec gm = g;
      for (std::size_t j = 0; j < kMaxFitParams; ++j) {
        if (j >= w.np || !w.active[j]) gm(static_cast<Eigen::Index>(j)) = 0.0;
      }
      const Eigen::LDLT<Mat> ldlt(m);
      Vec delta = ldlt.solve(gm);
      // FitOptions::max_step: each step limited in ln p, so that one step cannot push an amplitude to its
      // lower bound (where it is pinned) while a time constant is still far from its value.
      if (w.opt->max_step > 0.0) delta = delta.cwiseMax(-w.opt->max_step).cwiseMin(w.opt->max_step);
      Vec trial = theta + delta;
      clamp(w, trial);
      const double chi2_new = evaluate(w, trial, nullptr, nullptr);
      if (chi2_new <= chi2 && std::isfinite(chi2_new)) {
        const double decrease = chi2 - chi2_new;
        theta = trial;
        chi2 = evaluate(w, theta, &a, &g);
        lambda = std::fmax(lambda * 0.1, 1e-12);
        accepted = true;
        const double step = delta.cwiseAbs().maxCoeff();
        if (decrease <= tol * std::fmax(chi2, 1e-300) && step < 1e-4) {
          out.converged = true;
          out.chi2 = chi2;
          return out;
        }
      } else {
        lambda *= 10.0;
        if (lambda > 1e16) {
          // No step decreases chi2: a minimum to working precision if the Gauss-Newton decrease is tiny.
          out.chi2 = chi2;
          double predicted = 0.0;
          for (std::size_t j = 0; j < w.np; ++j) {
            const auto jj = static_cast<Eigen::Index>(j);
            if (w.active[j] && a(jj, jj) > 0.0) predicted += g(jj) * g(jj) / a(jj, jj);
          }
          out.converged = predicted < 1e-6 * std::fmax(1.0, chi2);
          return out;
        }
      }
    }
  }
  out.chi2 = chi2;
  return out;
}

}  // namespace driftwatch::fit::detail
