#include "fit/poly_means.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "fit/sinusoid_share.hpp"
#include "model/binomial.hpp"
#include "model/structure_function.hpp"

namespace driftwatch::fit {

using model::Component;

namespace {

constexpr std::size_t kMaxCoef = 4;  // a1..a4

// delta(p, N) = sum_{l=0..N} (-1)^(N-l) C(N, l) l^p (0^0 = 1): the N-th difference of t^p at t = 0, step 1.
double difference_of_power(unsigned p, unsigned n) {
  double s = 0.0;
  for (unsigned l = 0; l <= n; ++l) {
    const double sign = ((n - l) % 2U == 0U) ? 1.0 : -1.0;
    s += sign * model::binomial(static_cast<int>(n), static_cast<int>(l)) * std::pow(static_cast<double>(l), p);
  }
  return s;
}

// Mean of j^q over j = 0..c-1 (closed power sums, q <= 3).
double index_power_mean(std::uint64_t count, unsigned q) {
  const double c = static_cast<double>(count);
  switch (q) {
    case 0: return 1.0;
    case 1: return 0.5 * (c - 1.0);
    case 2: return (c - 1.0) * (2.0 * c - 1.0) / 6.0;
    default: return 0.25 * c * (c - 1.0) * (c - 1.0);
  }
}

bool is_polynomial(Component c) { return c == Component::kBias || c == Component::kRamp || c == Component::kPoly; }
bool is_random(Component c) { return !is_polynomial(c) && c != Component::kBiasStep && c != Component::kCount; }

// A run of angle points x_{s}, x_{s + d}, ..., x_{s + (n-1) d} (sample indices), all with weight w.
struct Block {
  std::int64_t start;
  std::int64_t n;
  std::int64_t stride;
  double w;
};

// The mean N-th increment of an estimate as a weighted sum of angle points: sum_j d^N x_{jd} over
// j = 0..c-1 telescopes to sum_b k_b (B_end,b - B_start,b), k_b = sum_{l>=b} (-1)^(N-l) C(N, l), with
// B_start,b the m/d grid points from (b-1) m and B_end,b those from c d + (b-1) m. Returns the block count (2N).
std::size_t mean_blocks(const model::SfPoint& p, Block* out) {
  const auto n = static_cast<int>(p.order);
  const auto d = static_cast<std::int64_t>(p.decimation);
  const auto mg = static_cast<std::int64_t>(p.m) / d;  // m / d grid points per block
  const auto c = static_cast<std::int64_t>(p.count);
  const double inv_c = 1.0 / static_cast<double>(p.count);
  std::size_t nb = 0;
  for (int b = 1; b <= n; ++b) {
    double kb = 0.0;
    for (int l = b; l <= n; ++l) kb += (((n - l) % 2) == 0 ? 1.0 : -1.0) * model::binomial(n, l);
    out[nb++] = Block{(b - 1) * mg * d, mg, d, -kb * inv_c};
    out[nb++] = Block{(c + (b - 1) * mg) * d, mg, d, kb * inv_c};
  }
  return nb;
}

// Sum of the smooth variogram (every present random component but white angle and sinusoid, which have
// exact forms) at lag tau_s.
double smooth_variogram(const model::Params& p, double tau_s) {
  double g = 0.0;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    const auto c = static_cast<Component>(ci);
    if (!p.present[ci] || !is_random(c) || c == Component::kWhiteAngle || c == Component::kSinusoid) continue;
    g += model::component_variogram(c, p.value[ci], tau_s);
  }
  return g;
}

// sum and first moment of cnt(delta) = min(nb, na - delta) - max(0, -delta) over integer delta in [lo, hi],
// on which cnt is linear (no breakpoint 0 or na - nb strictly inside).
void linear_piece(std::int64_t lo, std::int64_t hi, std::int64_t na, std::int64_t nb, double& s0, double& s1) {
  if (hi < lo) return;
  // cnt = alpha + beta delta on the piece: evaluate at the ends.
  auto cnt = [&](std::int64_t dl) {
    const std::int64_t t1 = dl <= na - nb ? nb : na - dl;
    const std::int64_t t2 = dl >= 0 ? 0 : -dl;
    return static_cast<double>(t1 - t2);
  };
  const double n = static_cast<double>(hi - lo + 1);
  const double c_lo = cnt(lo);
  const double c_hi = cnt(hi);
  const double beta = hi > lo ? (c_hi - c_lo) / static_cast<double>(hi - lo) : 0.0;
  const double alpha = c_lo - beta * static_cast<double>(lo);
  const double l = static_cast<double>(lo);
  const double h = static_cast<double>(hi);
  const double sd = 0.5 * (l + h) * n;                                        // sum delta
  const double sd2 = (h * (h + 1.0) * (2.0 * h + 1.0) - (l - 1.0) * l * (2.0 * l - 1.0)) / 6.0;  // sum delta^2
  s0 += alpha * n + beta * sd;
  s1 += alpha * sd + beta * sd2;
}

// sum_{u < na, v < nb} G((base + (u - v) d) tau0): lags grouped (cnt-weighted centroid per group), 256 groups
// where the two blocks meet (G may have a kink at lag 0), 32 where they are apart.
double same_stride_block_sum(const model::Params& p, std::int64_t base, std::int64_t na, std::int64_t nb,
                             std::int64_t d, double tau0) {
  const std::int64_t lo = -(nb - 1);
  const std::int64_t hi = na - 1;
  const std::int64_t lag_lo = base + lo * d;
  const std::int64_t lag_hi = base + hi * d;
  const bool meet = lag_lo <= d * 4 && lag_hi >= -d * 4;
  const std::int64_t groups = meet ? 256 : 32;
  const std::int64_t len = hi - lo + 1;
  const std::int64_t h = (len + groups - 1) / groups;
  double total = 0.0;
  for (std::int64_t g0 = lo; g0 <= hi; g0 += h) {
    const std::int64_t g1 = std::min(hi, g0 + h - 1);
    double s0 = 0.0;
    double s1 = 0.0;
    // Split at the breakpoints of cnt: -1 | 0 and (na - nb) | (na - nb + 1).
    std::int64_t cuts[4] = {g0, 0, na - nb + 1, g1 + 1};
    if (cuts[1] > cuts[2]) std::swap(cuts[1], cuts[2]);
    std::int64_t a = g0;
    for (int k = 1; k < 4; ++k) {
      const std::int64_t b = std::min(std::max(cuts[k], a), g1 + 1);
      linear_piece(a, b - 1, na, nb, s0, s1);
      a = b;
    }
    if (!(s0 > 0.0)) continue;
    const double centre = s1 / s0;
    total += s0 * smooth_variogram(p, (static_cast<double>(base) + centre * static_cast<double>(d)) * tau0);
  }
  return total;
}

// The same for different strides (bounded-memory estimates with different decimations): 2-D grouping,
// 64 x 64 groups at the most, each at its count-weighted centre.
double mixed_stride_block_sum(const model::Params& p, const Block& a, const Block& b, double tau0) {
  const std::int64_t ga = std::min<std::int64_t>(a.n, 64);
  const std::int64_t gb = std::min<std::int64_t>(b.n, 64);
  double total = 0.0;
  for (std::int64_t i = 0; i < ga; ++i) {
    const std::int64_t u0 = a.n * i / ga;
    const std::int64_t u1 = a.n * (i + 1) / ga;
    const double pa = static_cast<double>(a.start) + 0.5 * static_cast<double>(u0 + u1 - 1) * static_cast<double>(a.stride);
    for (std::int64_t j = 0; j < gb; ++j) {
      const std::int64_t v0 = b.n * j / gb;
      const std::int64_t v1 = b.n * (j + 1) / gb;
      const double pb = static_cast<double>(b.start) + 0.5 * static_cast<double>(v0 + v1 - 1) * static_cast<double>(b.stride);
      total += static_cast<double>((u1 - u0) * (v1 - v0)) * smooth_variogram(p, (pa - pb) * tau0);
    }
  }
  return total;
}

// Number of sample indices the two blocks share.
std::int64_t coincidences(const Block& a, const Block& b) {
  if (a.stride == b.stride) {
    const std::int64_t d = a.stride;
    if ((a.start - b.start) % d != 0) return 0;
    const std::int64_t lo = std::max(a.start, b.start);
    const std::int64_t hi = std::min(a.start + a.n * d, b.start + b.n * d);
    return hi > lo ? (hi - lo) / d : 0;
  }
  const Block& s = a.n <= b.n ? a : b;
  const Block& l = a.n <= b.n ? b : a;
  std::int64_t k = 0;
  for (std::int64_t u = 0; u < s.n; ++u) {
    const std::int64_t i = s.start + u * s.stride - l.start;
    if (i >= 0 && i % l.stride == 0 && i / l.stride < l.n) ++k;
  }
  return k;
}

bool point_valid(const model::SfPoint& p) {
  return p.order >= 1U && p.order <= model::kMaxSfOrder && p.tau_s > 0.0 && std::isfinite(p.tau_s) && p.sf > 0.0 &&
         std::isfinite(p.sf) && p.sf_var >= 0.0 && std::isfinite(p.sf_var) && p.edf >= 0.0 && std::isfinite(p.edf);
}

bool has_geometry(const model::SfPoint& p) {
  return p.has_mean && std::isfinite(p.mean) && p.m > 0U && p.count > 0U && p.decimation > 0U &&
         p.m % p.decimation == 0U;
}

// The fitted polynomial indices k (a_k) of a set: mask[k] for k = 1..4.
void poly_indices(const ComponentSet& set, bool* mask, unsigned& k_min, unsigned& k_max) {
  mask[0] = false;
  mask[1] = set.has(Component::kBias);
  mask[2] = set.has(Component::kRamp);
  mask[3] = mask[4] = set.has(Component::kPoly);
  k_min = 0;
  k_max = 0;
  for (unsigned k = 1; k <= kMaxCoef; ++k) {
    if (!mask[k]) continue;
    if (k_min == 0U) k_min = k;
    k_max = k;
  }
}

ComponentSet random_part(const ComponentSet& set) {
  ComponentSet r = set;
  r.on[static_cast<std::size_t>(Component::kBias)] = false;
  r.on[static_cast<std::size_t>(Component::kRamp)] = false;
  r.on[static_cast<std::size_t>(Component::kPoly)] = false;
  return r;
}

// Slot of coefficient a_k in Params: (component, parameter index).
void coef_slot(unsigned k, Component& c, std::size_t& idx) {
  c = k == 1U ? Component::kBias : (k == 2U ? Component::kRamp : Component::kPoly);
  idx = k == 4U ? 1U : 0U;
}

// Step 1: the random components from the centred second moments at orders >= k_max.
FitStatus fit_random_part(const model::SfPoint* points, std::size_t count, const ComponentSet& random, unsigned k_max,
                          const FitOptions& options, FitResult& inner, std::size_t& bad_point) {
  model::SfPoint cp[kMaxPoints];
  std::size_t map[kMaxPoints];
  std::size_t n = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const model::SfPoint& p = points[i];
    if (p.order < k_max) continue;
    model::SfPoint q = p;
    // sf - mean^2: the sample variance of the increments. Where the deterministic part dominates so much that
    // fewer than ~3 significant digits of the difference survive, the point carries no random information.
    q.sf = p.sf - p.mean * p.mean;
    if (!(q.sf > 1e-13 * p.sf)) continue;
    q.has_mean = false;
    q.mean = 0.0;
    cp[n] = q;
    map[n++] = i;
  }
  const FitStatus st = fit_sf(cp, n, random, options, inner);
  bad_point = (st == FitStatus::kBadPoint || st == FitStatus::kNoWeight) && inner.bad_point < n ? map[inner.bad_point] : 0U;
  return st;
}

}  // namespace

double mean_increment_design(unsigned order, std::uint64_t m, double tau0_s, std::uint64_t count,
                             std::uint32_t decimation, unsigned k) {
  if (k < order || k > kMaxCoef || order < 1U) return 0.0;
  const double tau = static_cast<double>(m) * tau0_s;
  const double step = static_cast<double>(decimation) * tau0_s;
  double x = 0.0;
  for (unsigned q = 0; q + order <= k; ++q) {
    x += model::binomial(static_cast<int>(k), static_cast<int>(q)) * std::pow(tau, static_cast<double>(k - q)) *
         difference_of_power(k - q, order) * std::pow(step, static_cast<double>(q)) * index_power_mean(count, q);
  }
  return x / static_cast<double>(k);
}

double mean_increment_covariance(const model::Params& random_part, const model::SfPoint& a, const model::SfPoint& b) {
  Block ba[2 * model::kMaxSfOrder];
  Block bb[2 * model::kMaxSfOrder];
  const std::size_t na = mean_blocks(a, ba);
  const std::size_t nb = mean_blocks(b, bb);
  const double tau0 = a.tau_s / static_cast<double>(a.m);
  const auto wa_i = static_cast<std::size_t>(Component::kWhiteAngle);
  const double q2 = random_part.present[wa_i] ? random_part.value[wa_i][0] * random_part.value[wa_i][0] : 0.0;
  double smooth = 0.0;
  double white = 0.0;
  for (std::size_t i = 0; i < na; ++i) {
    for (std::size_t j = 0; j < nb; ++j) {
      const double ww = ba[i].w * bb[j].w;
      const double s = ba[i].stride == bb[j].stride
                           ? same_stride_block_sum(random_part, ba[i].start - bb[j].start, ba[i].n, bb[j].n, ba[i].stride, tau0)
                           : mixed_stride_block_sum(random_part, ba[i], bb[j], tau0);
      smooth += ww * s;
      if (q2 > 0.0) white += ww * static_cast<double>(coincidences(ba[i], bb[j]));
    }
  }
  // Var(sum w x) = -1/2 sum w_i w_k G(i - k) for sum w = 0 (and sum w i = 0 for N >= 2, generalised G);
  // white angle: G = 2 q^2 off the diagonal, so the constant cancels and q^2 sum_i w_a(i) w_b(i) remains.
  // The sinusoid in closed form (its variogram oscillates; grouped lags would blur it).
  const auto si = static_cast<std::size_t>(Component::kSinusoid);
  double sinusoid = 0.0;
  if (random_part.present[si] && random_part.value[si][0] > 0.0 && random_part.value[si][1] > 0.0) {
    sinusoid = sinusoid_share(random_part.value[si][0], random_part.value[si][1], tau0, a, b).mean_cov;
  }
  return -0.5 * smooth + q2 * white + sinusoid;
}

bool poly_means_applies(const model::SfPoint* points, std::size_t count, const ComponentSet& set,
                        const FitOptions& options) {
  if (!set.has(Component::kRamp) && !set.has(Component::kPoly)) return false;
  if (options.model.eval != nullptr || options.ln_sd != nullptr || options.ln_bias != nullptr) return false;
  if (count > kMaxPoints || points == nullptr) return false;
  bool any_random = false;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) {
    if (!set.on[ci]) continue;
    const auto c = static_cast<Component>(ci);
    if (!fittable(c)) return false;  // fit_sf reports it
    if (is_random(c)) any_random = true;
    for (std::size_t k = 0; k < model::kMaxParams; ++k) {
      if (is_polynomial(c) && options.fixed[ci][k]) return false;
    }
  }
  if (!any_random) return false;
  bool mask[kMaxCoef + 1];
  unsigned k_min = 0;
  unsigned k_max = 0;
  poly_indices(set, mask, k_min, k_max);
  std::size_t rows = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!point_valid(points[i])) continue;  // fit_sf_poly_means reports it
    if (points[i].order < k_min) continue;
    if (!has_geometry(points[i])) return false;
    ++rows;
  }
  return rows > 0U;
}

FitStatus fit_sf_poly_means(const model::SfPoint* points, std::size_t count, const ComponentSet& set,
                            const FitOptions& options, FitResult& out) {
  out = FitResult{};
  for (std::size_t i = 0; i < count; ++i) {
    if (!point_valid(points[i])) {
      out.bad_point = i;
      return out.status = FitStatus::kBadPoint;
    }
  }
  bool mask[kMaxCoef + 1];
  unsigned k_min = 0;
  unsigned k_max = 0;
  poly_indices(set, mask, k_min, k_max);
  const ComponentSet random = random_part(set);
  const bool generalised = random.has(Component::kRrw) || random.has(Component::kBiasInstability);

  // Step 1: the random part.
  FitResult inner;
  std::size_t bad = 0;
  const FitStatus st = fit_random_part(points, count, random, k_max, options, inner, bad);
  if (st != FitStatus::kOk && st != FitStatus::kNotConverged && st != FitStatus::kSingular) {
    out = inner;
    out.bad_point = bad;
    out.points_skipped = count - inner.points_used;
    return out.status = st;
  }
  out = inner;
  out.points_skipped = count - inner.points_used;
  out.poly_from_mean = true;

  // Step 2: generalised least squares of the means on the polynomial.
  unsigned coef[kMaxCoef];
  std::size_t nk = 0;
  for (unsigned k = 1; k <= kMaxCoef; ++k) {
    if (mask[k]) coef[nk++] = k;
  }
  std::size_t cand[kMaxPoints];
  std::size_t nc = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const model::SfPoint& p = points[i];
    if (p.order < k_min || p.order > k_max || !has_geometry(p)) continue;
    if (p.order == 1U && generalised) continue;
    cand[nc++] = i;
  }
  // Beyond kMaxMeanRows, the smallest taus go first (they carry the least of the polynomial, whose mean grows
  // as tau^N against the noise's).
  while (nc > kMaxMeanRows) {
    std::size_t worst = 0;
    for (std::size_t r = 1; r < nc; ++r) {
      if (points[cand[r]].tau_s < points[cand[worst]].tau_s) worst = r;
    }
    cand[worst] = cand[--nc];
  }
  using MatR = Eigen::Matrix<double, static_cast<int>(kMaxMeanRows), static_cast<int>(kMaxMeanRows)>;
  using MatX = Eigen::Matrix<double, static_cast<int>(kMaxMeanRows), static_cast<int>(kMaxCoef)>;
  using VecR = Eigen::Matrix<double, static_cast<int>(kMaxMeanRows), 1>;
  using MatK = Eigen::Matrix<double, static_cast<int>(kMaxCoef), static_cast<int>(kMaxCoef)>;
  using VecK = Eigen::Matrix<double, static_cast<int>(kMaxCoef), 1>;
  MatR v = MatR::Identity();
  MatX x = MatX::Zero();
  VecR y = VecR::Zero();
  model::Params noise = inner.params;
  for (std::size_t ci = 0; ci < model::kComponentCount; ++ci) noise.present[ci] = random.on[ci];
  for (std::size_t r = 0; r < nc; ++r) {
    const model::SfPoint& p = points[cand[r]];
    const auto ri = static_cast<Eigen::Index>(r);
    y(ri) = p.mean;
    const double tau0 = p.tau_s / static_cast<double>(p.m);
    for (std::size_t j = 0; j < nk; ++j) {
      x(ri, static_cast<Eigen::Index>(j)) = mean_increment_design(p.order, p.m, tau0, p.count, p.decimation, coef[j]);
    }
    for (std::size_t s = 0; s <= r; ++s) {
      const double c = mean_increment_covariance(noise, p, points[cand[s]]);
      v(ri, static_cast<Eigen::Index>(s)) = c;
      v(static_cast<Eigen::Index>(s), ri) = c;
    }
  }
  bool singular = nc == 0U;
  const Eigen::LLT<MatR> llt(v);
  if (llt.info() != Eigen::Success) singular = true;
  MatX xw = MatX::Zero();
  VecR yw = VecR::Zero();
  if (!singular) {
    xw = llt.matrixL().solve(x);
    yw = llt.matrixL().solve(y);
  }
  // Normal equations on unit-norm columns (tau^N spans many decades); a column the rows cannot see (its
  // coefficient reaches none of the orders used) is unresolved.
  VecK scale = VecK::Ones();
  bool seen[kMaxCoef] = {};
  for (std::size_t j = 0; j < nk; ++j) {
    const double nrm = xw.col(static_cast<Eigen::Index>(j)).norm();
    seen[j] = nrm > 0.0 && std::isfinite(nrm);
    scale(static_cast<Eigen::Index>(j)) = seen[j] ? 1.0 / nrm : 0.0;
  }
  MatK a = MatK::Identity();
  VecK g = VecK::Zero();
  for (std::size_t j = 0; j < nk; ++j) {
    if (!seen[j]) continue;
    const auto jj = static_cast<Eigen::Index>(j);
    g(jj) = scale(jj) * xw.col(jj).dot(yw);
    for (std::size_t l = 0; l < nk; ++l) {
      if (!seen[l]) continue;
      const auto ll = static_cast<Eigen::Index>(l);
      a(jj, ll) = scale(jj) * scale(ll) * xw.col(jj).dot(xw.col(ll));
    }
  }
  const Eigen::LDLT<MatK> ldlt(a);
  const VecK dvec = ldlt.vectorD();
  const double dmax = dvec.cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < dvec.size(); ++j) {
    if (!(dvec(j) > 1e-14 * dmax)) singular = true;
  }
  if (ldlt.info() != Eigen::Success) singular = true;
  const VecK sol = ldlt.solve(g);
  const MatK cov = ldlt.solve(MatK::Identity());
  double chi2 = 0.0;
  if (!singular) {
    VecR res = yw;
    for (std::size_t j = 0; j < nk; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      if (seen[j]) res -= xw.col(jj) * (sol(jj) * scale(jj));
    }
    chi2 = res.head(static_cast<Eigen::Index>(nc)).squaredNorm();
  }
  std::size_t resolved = 0;
  for (std::size_t j = 0; j < nk; ++j) {
    Component c = Component::kBias;
    std::size_t idx = 0;
    coef_slot(coef[j], c, idx);
    const auto ci = static_cast<std::size_t>(c);
    const auto jj = static_cast<Eigen::Index>(j);
    out.params.present[ci] = true;
    if (!seen[j] || singular) {
      out.params.value[ci][idx] = 0.0;
      out.stderr_si[ci][idx] = HUGE_VAL;
      out.unresolved[ci][idx] = !singular;
      continue;
    }
    ++resolved;
    out.params.value[ci][idx] = sol(jj) * scale(jj);
    out.stderr_si[ci][idx] = std::sqrt(std::fmax(cov(jj, jj), 0.0)) * scale(jj);
    out.unresolved[ci][idx] = false;
  }
  out.bias_from_mean = mask[1] && out.params.value[static_cast<std::size_t>(Component::kBias)][0] != 0.0;
  out.mean_rows = static_cast<unsigned>(nc);
  out.mean_chi2 = chi2;
  out.mean_dof = nc > resolved ? static_cast<unsigned>(nc - resolved) : 0U;
  out.free_params = inner.free_params + static_cast<unsigned>(resolved);
  if (singular) return out.status = FitStatus::kSingular;
  return out.status = st;
}

}  // namespace driftwatch::fit
