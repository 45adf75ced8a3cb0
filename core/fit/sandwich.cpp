#include "fit/sandwich.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fit/sinusoid_share.hpp"
#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"

namespace driftwatch::fit::detail {

namespace {

// N-th difference coefficients c_j = (-1)^(N-j) C(N, j) (Eq. 4).
void difference_coefficients(unsigned n, double* c) {
  for (unsigned j = 0; j <= n; ++j) c[j] = 0.0;
  c[0] = 1.0;
  for (unsigned k = 0; k < n; ++k) {
    for (unsigned j = k + 1U; j > 0U; --j) c[j] = c[j - 1U] - c[j];
    c[0] = -c[0];
  }
}

// Variogram of the model's random part, white angle excluded (handled exactly below).
double smooth_variogram(const model::Params& p, double tau_s) {
  double g = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!p.present[ci] || static_cast<Component>(ci) == Component::kWhiteAngle) continue;
    g += model::component_variogram(static_cast<Component>(ci), p.value[ci], tau_s);
  }
  return g;
}

}  // namespace

double estimate_covariance(const model::Params& p, const model::SfPoint& a, const model::SfPoint& b,
                           double* mean_cov, bool lag_sums) {
  const double tau0 = a.tau_s / static_cast<double>(a.m);
  double ca[5];
  double cb[5];
  difference_coefficients(a.order, ca);
  difference_coefficients(b.order, cb);
  const auto ma = static_cast<std::int64_t>(a.m);
  const auto mb = static_cast<std::int64_t>(b.m);
  const std::int64_t span = static_cast<std::int64_t>(a.order) * ma + static_cast<std::int64_t>(b.order) * mb;
  // The smooth part varies on the scale of the shortest tau in play and of the components' time constants
  // (a sinusoid's oscillation is summed in closed form below, so it sets neither).
  double t_corr = 1e300;  // shortest time constant, s
  double t_long = 0.0;    // longest, s
  for (Component c : {Component::kGmAngle, Component::kGmRate}) {
    const auto ci = static_cast<std::size_t>(c);
    if (!p.present[ci] || !(p.value[ci][1] > 0.0)) continue;
    const double t = 1.0 / p.value[ci][1];
    t_corr = std::fmin(t_corr, t);
    t_long = std::fmax(t_long, t);
  }
  // A resonance's envelope decays with 1/beta: it sets how far the lag sums reach, not their step. The step
  // (min(m_a, m_b) / 4) does not resolve its oscillation at f0 beyond the first taus; there its share of D^N is
  // small (beyond 1/beta only its low-frequency tail 2 sigma^2 beta / w0^2 adds to the white level), so the
  // covariance is the other components'. Resolving it (a step of 1/(4 beta) or of one sample) cost 10-100x the
  // fit of an ADIS16405 z axis (10^6 samples).
  const auto ri = static_cast<std::size_t>(Component::kResonance);
  if (p.present[ri] && p.value[ri][1] > 0.0) t_long = std::fmax(t_long, 1.0 / p.value[ri][1]);
  std::int64_t h = std::max<std::int64_t>(1, std::min(ma, mb) / 4);
  if (t_corr < 1e300) h = std::max<std::int64_t>(1, std::min<std::int64_t>(h, static_cast<std::int64_t>(t_corr / tau0 / 4.0)));
  const std::int64_t lmax = 3 * span + 8 + static_cast<std::int64_t>(std::fmin(5.0 * t_long / tau0, 1e6));
  const auto wa_i = static_cast<std::size_t>(Component::kWhiteAngle);
  const double q2 = p.present[wa_i] ? p.value[wa_i][0] * p.value[wa_i][0] : 0.0;
  // The Gaussian part (every random component but the sinusoid, p_noise) and the sinusoid's increment
  // cross-covariance cs: C = cn + cs, and D_hat's covariance is 2 sum (cn^2 + 2 cn cs) plus the sinusoid's phase
  // term (sinusoid_share), not 2 sum C^2 (that would treat the sinusoid as a Gaussian line).
  const auto sin_i = static_cast<std::size_t>(Component::kSinusoid);
  const bool has_sin = p.present[sin_i] && p.value[sin_i][0] > 0.0 && p.value[sin_i][1] > 0.0;
  model::Params p_noise = p;
  p_noise.present[sin_i] = false;
  auto noise_c = [&](std::int64_t lag) {
    double c = 0.0;
    for (unsigned i = 0; i <= a.order; ++i) {
      for (unsigned j = 0; j <= b.order; ++j) {
        const double d = static_cast<double>(static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb - lag);
        c += ca[i] * cb[j] * smooth_variogram(p_noise, d * tau0);
      }
    }
    return -0.5 * c;
  };
  double s = 0.0;   // sum_L (cn^2 + 2 cn cs)
  double s1 = 0.0;  // sum_L cn: the covariance of the noise's mean increments
  for (std::int64_t lag = -(lmax / h) * h; lag <= lmax && lag_sums; lag += h) {
    const double cn = noise_c(lag);
    s += cn * cn;
    s1 += cn;
  }
  s *= static_cast<double>(h);
  s1 *= static_cast<double>(h);
  // The cross term 2 sum_L cn(L) cs(L) in closed form: cs(L) = (A/w)^2 / 2 Re[H_a conj(H_b) e^{-i theta L}]
  // (theta = w tau0, H = (e^{i theta m} - 1)^N; the variogram's constant cancels) and
  // sum_L cn(L) e^{-i theta L} = conj(H_a) H_b S_x(theta), S_x the sampled noise angle's spectrum
  // (model/rate_psd.hpp), so 2 sum cn cs = (A/w)^2 |H_a|^2 |H_b|^2 S_x(theta): the noise at the sinusoid's
  // frequency, seen through both estimates' difference filters. Exact (no lag truncation) and cheap, so it is
  // kept for far-apart taus too.
  if (has_sin) {
    const double w = 2.0 * 3.14159265358979323846 * p.value[sin_i][1];
    const double theta = w * tau0;
    const double amp = p.value[sin_i][0] / w;
    const double ha2 = std::pow(2.0 * std::sin(0.5 * theta * static_cast<double>(ma)), 2.0 * static_cast<double>(a.order));
    const double hb2 = std::pow(2.0 * std::sin(0.5 * theta * static_cast<double>(mb)), 2.0 * static_cast<double>(b.order));
    s += amp * amp * ha2 * hb2 * model::sampled_angle_psd(p_noise, theta, tau0);
  }
  if (q2 > 0.0 && lag_sums) {
    // White angle: C_wa(L) = q^2 sum over (i, j) with i m_a - j m_b = L of c_i c_j; add C_wa^2 + 2 C_wa C_smooth.
    std::int64_t lags[25];
    std::size_t nl = 0;
    for (unsigned i = 0; i <= a.order; ++i) {
      for (unsigned j = 0; j <= b.order; ++j) {
        const std::int64_t lag = static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb;
        bool seen = false;
        for (std::size_t k = 0; k < nl; ++k) seen = seen || lags[k] == lag;
        if (!seen) lags[nl++] = lag;
      }
    }
    for (std::size_t k = 0; k < nl; ++k) {
      double cw = 0.0;
      for (unsigned i = 0; i <= a.order; ++i) {
        for (unsigned j = 0; j <= b.order; ++j) {
          if (static_cast<std::int64_t>(i) * ma - static_cast<std::int64_t>(j) * mb == lags[k]) cw += ca[i] * cb[j];
        }
      }
      cw *= q2;
      s += cw * cw + 2.0 * cw * noise_c(lags[k]);
      s1 += cw;
    }
  }
  // Deterministic increment means mu = (N-1)! a_N tau^N (Eq. 8, docs/paper.md note 1 and 7): D_hat = mean (mu + e)^2
  // adds 4 mu_a mu_b Cov(mean e_a, mean e_b).
  auto mean_increment = [&](const model::SfPoint& q) {
    double mu = 0.0;
    const auto coef = [&](Component c, std::size_t k) {
      const auto ci = static_cast<std::size_t>(c);
      return p.present[ci] ? p.value[ci][k] : 0.0;
    };
    const double t = q.tau_s;
    if (q.order == 1U) mu = coef(Component::kBias, 0) * t;
    if (q.order == 2U) mu = coef(Component::kRamp, 0) * t * t;
    if (q.order == 3U) mu = 2.0 * coef(Component::kPoly, 0) * t * t * t;
    if (q.order == 4U) mu = 6.0 * coef(Component::kPoly, 1) * t * t * t * t;
    return mu;
  };
  const double ta = static_cast<double>(a.count) * static_cast<double>(a.decimation);
  const double tb = static_cast<double>(b.count) * static_cast<double>(b.decimation);
  const double overlap = std::fmin(ta, tb) / (ta * tb);
  SinusoidShare sin_share;
  if (has_sin) sin_share = sinusoid_share(p.value[sin_i][0], p.value[sin_i][1], tau0, a, b);
  const double mc = s1 * overlap + sin_share.mean_cov;  // Cov(mean e_a, mean e_b)
  if (mean_cov != nullptr) *mean_cov = mc;
  return 2.0 * s * overlap + 4.0 * mean_increment(a) * mean_increment(b) * mc + sin_share.square_cov;
}

void sandwich_covariance(Workspace& w, const Vec& theta, const Mat& a, const Mat& ainv, bool bias_from_mean,
                         FitResult& out, Mat& cov) {
  store_jacobian(w, theta);
  model::Params pm;
  fill_params(w, theta, pm);
  // With a1 taken from the means, D_hat^1 - a1_hat^2 tau^2 does not carry the cross term 2 a1 tau e_bar.
  if (bias_from_mean) pm.present[static_cast<std::size_t>(Component::kBias)] = false;
  // The correlations are those of the reported model: an unresolved amplitude is reported as 0, so it is 0
  // here too (at its lower bound it would otherwise still count as a deterministic term below, and keep
  // every far-apart pair with its full lag sums for a mean increment of ~1e-20 of its start).
  for (std::size_t j = 0; j < w.np; ++j) {
    const Slot s = w.slot[j];
    if (out.unresolved[static_cast<std::size_t>(s.c)][s.k] && !is_rate_param(s.c, s.k)) {
      pm.value[static_cast<std::size_t>(s.c)][s.k] = 0.0;
    }
  }
  auto deterministic = [&](Component c) {
    const auto ci = static_cast<std::size_t>(c);
    return pm.present[ci] && (pm.value[ci][0] != 0.0 || (c == Component::kPoly && pm.value[ci][1] != 0.0));
  };
  const bool has_deterministic = deterministic(Component::kBias) || deterministic(Component::kRamp) || deterministic(Component::kPoly);
  // A sinusoid correlates every pair of taus (its phase term and its cross term with the noise at its
  // frequency, both closed forms): far-apart pairs get those terms without the lag sums.
  const auto sin_i = static_cast<std::size_t>(Component::kSinusoid);
  const bool has_sinusoid = pm.has(Component::kSinusoid) && pm.value[sin_i][0] > 0.0 && pm.value[sin_i][1] > 0.0;
  Mat bmat = Mat::Zero();
  // tr(W Sigma) and tr((W Sigma)^2) for chi2's distribution (FitResult::chi2_edof).
  double tr1 = 0.0;
  double tr2 = 0.0;
  for (std::size_t i = 0; i < w.n; ++i) {
    if (!w.usable[i]) continue;
    for (std::size_t k = i; k < w.n; ++k) {
      if (!w.usable[k]) continue;
      const double ratio = static_cast<double>(w.pts[i].m) / static_cast<double>(w.pts[k].m);
      // Far-apart taus are weakly correlated through the squares (left out, documented) but not through
      // the deterministic cross term (every mean increment sees the same end-to-end noise).
      const bool far = (ratio > 8.0 || ratio < 0.125) && !has_deterministic;
      if (far && !has_sinusoid) continue;
      const double c = estimate_covariance(pm, w.pts[i], w.pts[k], nullptr, !far) / (w.dmod[i] * w.dmod[k]);
      if (k == i) tr1 += c / w.var[i];
      tr2 += (k == i ? 1.0 : 2.0) * c * c / (w.var[i] * w.var[k]);
      Vec ji = Vec::Zero();
      Vec jk = Vec::Zero();
      for (std::size_t j = 0; j < w.np; ++j) {
        if (!w.fixed[j] && !(a(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)) == 1.0 && !w.active[j])) {
          ji(static_cast<Eigen::Index>(j)) = w.jac[i][j] / w.var[i];
          jk(static_cast<Eigen::Index>(j)) = w.jac[k][j] / w.var[k];
        }
      }
      bmat.noalias() += c * ji * jk.transpose();
      if (k != i) bmat.noalias() += c * jk * ji.transpose();
    }
  }
  for (std::size_t j = 0; j < kMaxFitParams; ++j) {
    const bool act = j < w.np && !w.fixed[j] && !out.unresolved[static_cast<std::size_t>(w.slot[j].c)][w.slot[j].k];
    if (!act) {
      bmat.row(static_cast<Eigen::Index>(j)).setZero();
      bmat.col(static_cast<Eigen::Index>(j)).setZero();
    }
  }
  cov.noalias() = ainv * bmat * ainv;
  if (tr1 > 0.0 && tr2 > 0.0 && std::isfinite(tr1) && std::isfinite(tr2)) {
    const double n_used = static_cast<double>(out.points_used);
    out.chi2_scale = tr1 / n_used;
    out.chi2_edof = tr1 * tr1 / (n_used * tr2);  // per point; times dof below
  }
}

}  // namespace driftwatch::fit::detail
