#include "loop/loop.hpp"

#include <cmath>

#include "model/rate_psd.hpp"
#include "model/structure_function.hpp"
#include "psd/quadrature.hpp"
#include "math_constants.hpp"

namespace driftwatch::loop {

const char* to_string(TfStatus s) {
  switch (s) {
    case TfStatus::kOk: return "ok";
    case TfStatus::kEmpty: return "empty or all-zero polynomial";
    case TfStatus::kTooLong: return "degree above 8";
    case TfStatus::kNotFinite: return "coefficient is not finite";
    case TfStatus::kImproper: return "denominator degree lower than numerator degree (H(s) not proper)";
  }
  return "unknown";
}

const char* to_string(LoopStatus s) {
  switch (s) {
    case LoopStatus::kOk: return "ok";
    case LoopStatus::kUnbounded: return "unbounded";
    case LoopStatus::kUnstable: return "unstable: poles in the closed right half plane, no steady state";
    case LoopStatus::kBadModel: return "invalid model parameters";
    case LoopStatus::kNeedsTau0: return "white_angle needs the sample period tau0";
  }
  return "unknown";
}

namespace {
// Copies a polynomial without leading zeros. Returns its degree, or -1 for all zeros / errors in *st.
int trim(const double* c, std::size_t n, double* out, TfStatus* st) {
  std::size_t first = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(c[i])) {
      *st = TfStatus::kNotFinite;
      return -1;
    }
  }
  while (first < n && c[first] == 0.0) ++first;
  if (first == n) {
    *st = TfStatus::kEmpty;
    return -1;
  }
  const std::size_t deg = n - first - 1U;
  if (deg > kMaxDegree) {
    *st = TfStatus::kTooLong;
    return -1;
  }
  for (std::size_t i = 0; i <= deg; ++i) out[i] = c[first + i];
  return static_cast<int>(deg);
}

std::complex<double> horner(const double* c, unsigned deg, std::complex<double> s) {
  std::complex<double> v = c[0];
  for (unsigned i = 1; i <= deg; ++i) v = v * s + c[i];
  return v;
}

unsigned trailing_zeros(const double* c, unsigned deg) {
  unsigned z = 0;
  while (z < deg && c[deg - z] == 0.0) ++z;
  return z;
}

double lowest_nonzero(const double* c, unsigned deg) { return c[deg - trailing_zeros(c, deg)]; }

bool hurwitz(const double* c_in, unsigned deg) {
  if (deg == 0U) return true;
  double c[kMaxDegree + 1];
  const double sign = c_in[0] < 0.0 ? -1.0 : 1.0;
  for (unsigned i = 0; i <= deg; ++i) {
    c[i] = sign * c_in[i];
    if (!(c[i] > 0.0)) return false;  // necessary condition: all coefficients of one sign, none zero
  }
  // Routh array, rows of width w.
  constexpr unsigned kW = kMaxDegree / 2U + 1U;
  double r0[kW] = {};
  double r1[kW] = {};
  for (unsigned i = 0; i <= deg; ++i) (i % 2U == 0U ? r0 : r1)[i / 2U] = c[i];
  for (unsigned row = 1; row <= deg; ++row) {
    if (!(r1[0] > 0.0)) return false;
    double r2[kW] = {};
    for (unsigned j = 0; j + 1U < kW; ++j) r2[j] = (r1[0] * r0[j + 1U] - r0[0] * r1[j + 1U]) / r1[0];
    for (unsigned j = 0; j < kW; ++j) {
      r0[j] = r1[j];
      r1[j] = r2[j];
    }
  }
  return true;
}
}  // namespace

TfStatus make_transfer_function(const double* num, std::size_t num_count, const double* den,
                                std::size_t den_count, TransferFunction& out) {
  TransferFunction h;
  TfStatus st = TfStatus::kOk;
  const int nd = trim(num, num_count, h.num, &st);
  if (nd < 0) return st;
  const int dd = trim(den, den_count, h.den, &st);
  if (dd < 0) return st;
  if (dd < nd) return TfStatus::kImproper;
  h.num_degree = static_cast<unsigned>(nd);
  h.den_degree = static_cast<unsigned>(dd);
  out = h;
  return TfStatus::kOk;
}

std::complex<double> evaluate(const TransferFunction& h, std::complex<double> s) {
  return horner(h.num, h.num_degree, s) / horner(h.den, h.den_degree, s);
}

unsigned zeros_at_origin(const TransferFunction& h) { return trailing_zeros(h.num, h.num_degree); }
unsigned poles_at_origin(const TransferFunction& h) { return trailing_zeros(h.den, h.den_degree); }

bool stable_apart_from_origin(const TransferFunction& h) {
  return hurwitz(h.den, h.den_degree - poles_at_origin(h));
}

MeanError steady_state_mean_error(const TransferFunction& h, const model::Params& m) {
  using model::Component;
  MeanError r;
  r.zeros_net = static_cast<int>(zeros_at_origin(h)) - static_cast<int>(poles_at_origin(h));
  // c_k of Eq. 18: s Phi_D(s) = sum_k c_k / s^k.
  double c[5] = {};
  if (m.has(Component::kBias)) c[1] += m.get(Component::kBias);
  if (m.has(Component::kBiasStep)) c[1] += m.get(Component::kBiasStep);
  if (m.has(Component::kRamp)) c[2] += m.get(Component::kRamp);
  if (m.has(Component::kPoly)) {
    c[3] += 2.0 * m.get(Component::kPoly, 0);
    c[4] += 6.0 * m.get(Component::kPoly, 1);
  }
  for (double v : c) {
    if (!std::isfinite(v)) {
      r.status = LoopStatus::kBadModel;
      return r;
    }
  }
  if (!stable_apart_from_origin(h)) {
    r.status = LoopStatus::kUnstable;
    return r;
  }
  const double h0 = lowest_nonzero(h.num, h.num_degree) / lowest_nonzero(h.den, h.den_degree);
  for (int k = 1; k <= 4; ++k) {
    if (c[k] == 0.0) continue;
    if (r.zeros_net < k) {
      r.status = LoopStatus::kUnbounded;
      return r;
    }
    if (r.zeros_net == k) r.m_yd_rad += c[k] * h0;
  }
  return r;
}

namespace {
struct Exponents {
  int p;        // S_psi ~ omega^-p near 0
  int q;        // S_psi ~ omega^-q at infinity (large: band-limited)
};
Exponents angle_psd_exponents(model::Component c) {
  using model::Component;
  switch (c) {
    case Component::kArw:
    case Component::kFilteredArw: return {2, 2};
    case Component::kBiasInstability: return {3, 3};
    case Component::kRrw: return {4, 4};
    case Component::kGmRate: return {2, 4};
    case Component::kGmAngle: return {0, 2};
    case Component::kWhiteAngle: return {0, 1000};
    default: return {0, 1000};
  }
}
}  // namespace

RandomError random_error_variance(const TransferFunction& h, const model::Params& m, double tau0_s) {
  using model::Component;
  RandomError r;
  if (!stable_apart_from_origin(h)) {
    r.status = LoopStatus::kUnstable;
    return r;
  }
  const int z = static_cast<int>(zeros_at_origin(h)) - static_cast<int>(poles_at_origin(h));
  const int rel = static_cast<int>(h.den_degree) - static_cast<int>(h.num_degree);
  const psd::GaussRule g = psd::gauss_legendre(8);
  const double ln_lo = std::log(1e-14);
  const double ln_hi = std::log(1e14);
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    if (!m.present[i]) continue;
    const auto c = static_cast<Component>(i);
    const double* p = m.value[i];
    if (!model::params_valid(c, p)) {
      r.status = LoopStatus::kBadModel;
      r.culprit = c;
      return r;
    }
    if (c == Component::kSinusoid) {
      const model::RateLine line = model::rate_line(c, p);
      const double w0 = line.omega_rad_s;
      r.sigma2_yr_rad2 += line.power / (w0 * w0) * std::norm(evaluate(h, {0.0, w0}));
      continue;
    }
    if (!model::has_rate_psd(c)) continue;
    if (c == Component::kWhiteAngle && !(tau0_s > 0.0)) {
      r.status = LoopStatus::kNeedsTau0;
      r.culprit = c;
      return r;
    }
    if (p[0] == 0.0) continue;
    const Exponents e = angle_psd_exponents(c);
    if (2 * z - e.p <= -1 || 2 * rel + e.q <= 1) {
      r.status = LoopStatus::kUnbounded;
      r.culprit = c;
      return r;
    }
    // (1/pi) integral_0^inf S_rate / omega^2 |H|^2 d omega, in u = ln omega.
    auto f = [&](double u) {
      const double w = std::exp(u);
      const double s_psi = model::rate_psd(c, p, w, tau0_s) / (w * w);
      return w * s_psi * std::norm(evaluate(h, {0.0, w}));
    };
    const double top = (c == Component::kWhiteAngle) ? std::log(kPi / tau0_s) : ln_hi;
    const double width = 0.1;
    double sum = 0.0;
    for (double a = ln_lo; a < top; a += width) sum += psd::integrate(g, a, std::fmin(a + width, top), f);
    r.sigma2_yr_rad2 += sum / kPi;
  }
  return r;
}

LoopEffect loop_effect(const TransferFunction& h, const model::Params& m, double tau0_s) {
  LoopEffect e;
  e.mean = steady_state_mean_error(h, m);
  e.random = random_error_variance(h, m, tau0_s);
  e.status = e.mean.status != LoopStatus::kOk ? e.mean.status : e.random.status;
  e.m_yd_rad = e.mean.m_yd_rad;
  e.sigma_yr_rad = std::sqrt(e.random.sigma2_yr_rad2);
  e.sigma_y_rad = std::sqrt(e.random.sigma2_yr_rad2 + e.m_yd_rad * e.m_yd_rad);
  return e;
}

}  // namespace driftwatch::loop
