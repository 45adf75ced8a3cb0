#include "sim/component.hpp"

#include <algorithm>
#include <cmath>

#include "sim/det_math.hpp"

namespace driftwatch::sim {
namespace {

using model::Component;

// f(x) = x - 3/2 + 2 e^-x - e^-2x / 2 = integral_0^x (1 - e^-u)^2 du, without cancellation for small x:
// its series is sum_{n>=3} (-1)^n (2 - 2^(n-1)) x^n / n!.
double ou_integral_var_shape(double x) {
  if (x < 1.0) {
    double term = x * x / 2.0;  // x^n / n! at n = 2
    double sum = 0.0;
    double pow2 = 2.0;          // 2^(n-1) at n = 2
    for (int n = 3; n <= 40; ++n) {
      term *= x / static_cast<double>(n);
      pow2 *= 2.0;
      const double c = 2.0 - pow2;
      sum += (n % 2 == 0 ? c : -c) * term;
    }
    return sum;
  }
  const double a = det::exp(-x);
  return x - 1.5 + 2.0 * a - 0.5 * a * a;
}

class Bias final : public sim::Generator {
 public:
  explicit Bias(double a1) : a1_(a1) {}
  double step(std::uint64_t) override { return a1_; }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i) y[i] += a1_;
  }

 private:
  double a1_;
};

// Omega = a2 t; average over ((k-1)h, kh] = a2 (k - 1/2) h.
class Ramp final : public sim::Generator {
 public:
  Ramp(double a2, double h) : a2_(a2), h_(h) {}
  double step(std::uint64_t k) override { return a2_ * ((static_cast<double>(k) - 0.5) * h_); }

 private:
  double a2_, h_;
};

// Omega = a3 t^2 + a4 t^3; averages of t^2 and t^3 over [t0, t0 + h] in the stable expanded form.
class Poly final : public sim::Generator {
 public:
  Poly(double a3, double a4, double h) : a3_(a3), a4_(a4), h_(h) {}
  double step(std::uint64_t k) override {
    const double t0 = static_cast<double>(k - 1U) * h_;
    const double h = h_;
    const double m2 = t0 * t0 + t0 * h + h * h / 3.0;
    const double m3 = t0 * t0 * t0 + 1.5 * t0 * t0 * h + t0 * h * h + h * h * h / 4.0;
    return a3_ * m2 + a4_ * m3;
  }

 private:
  double a3_, a4_, h_;
};

// Angle w_k iid N(0, q^2) at the points t_k (k >= 0); rate = (w_k - w_{k-1}) / h.
class WhiteAngle final : public sim::Generator {
 public:
  WhiteAngle(double q, double h, Normal n) : q_(q), h_(h), n_(n) { prev_ = q_ * n_.next(); }
  double step(std::uint64_t) override {
    const double w = q_ * n_.next();
    const double y = (w - prev_) / h_;
    prev_ = w;
    return y;
  }

 private:
  double q_, h_, prev_ = 0.0;
  Normal n_;
};

// White rate, two-sided PSD N^2: the interval average of N dW/dt is N (W(kh) - W((k-1)h)) / h.
class Arw final : public sim::Generator {
 public:
  Arw(double n_rad_sqrt_s, double h, Normal n) : scale_(n_rad_sqrt_s / std::sqrt(h)), n_(n), g_(kBlock) {}
  double step(std::uint64_t) override { return scale_ * n_.next(); }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    n_.fill(g_.data(), n);
    for (std::size_t i = 0; i < n; ++i) y[i] += scale_ * g_[i];
  }

 private:
  double scale_;
  Normal n_;
  std::vector<double> g_;  // one block's deviates
};

// White rate (PSD N^2) through a moving average of width T (the sensor's output filter), averaged over each
// step h. The angle W of the white rate is a Wiener process of intensity N^2; the filtered rate is
// (W(t) - W(t - T)) / T, and its average over a step is the difference of integrals of W over two intervals
// T apart, divided by h T. On a grid of L = kSubsteps cells per step (T rounded to a whole number j of cells,
// |error| <= h / (2 L)) each cell i gets its exact pair: the increment dW_i ~ N(0, N^2 d) and the integral of
// the Brownian bridge inside it, b_i ~ N(0, N^2 d^3 / 12), independent (d = h / L). Then the integral of
// W(t) - W(t - T) over cell i is d S_i + d (dW_i - dW_{i-j}) / 2 + b_i - b_{i-j}, S_i = W_i - W_{i-j} the sum
// of the j increments before cell i (kept as a sliding sum: no growing W enters). The first j cells are
// drawn before t = 0, so the output is stationary from the first sample. j = 0 (T < h / (2 L)) is plain
// white rate. Cost: 2 L normal draws per step.
class FilteredArw final : public sim::Generator {
 public:
  static constexpr std::size_t kSubsteps = 32;
  FilteredArw(double n_rad_sqrt_s, double inv_t, double h, Normal n)
      : d_(h / static_cast<double>(kSubsteps)), n_(n) {
    const double t_w = 1.0 / inv_t;
    j_ = static_cast<std::size_t>(std::llround(t_w / d_));
    sd_dw_ = n_rad_sqrt_s * std::sqrt(d_);
    sd_b_ = n_rad_sqrt_s * std::sqrt(d_ * d_ * d_ / 12.0);
    plain_ = n_rad_sqrt_s / std::sqrt(h);
    t_ = static_cast<double>(j_) * d_;
    h_ = h;
    dw_.assign(j_ + 1U, 0.0);
    b_.assign(j_ + 1U, 0.0);
    for (std::size_t i = 0; i < j_; ++i) push_cell();
  }
  double step(std::uint64_t) override {
    if (j_ == 0U) return plain_ * n_.next();
    double sum = 0.0;
    for (std::size_t c = 0; c < kSubsteps; ++c) {
      const double s_before = sliding_;  // W_i - W_{i-j}
      push_cell();
      const std::size_t old = (head_ + 1U) % (j_ + 1U);  // cell i - j (the oldest in the ring)
      sum += d_ * s_before + 0.5 * d_ * (dw_[head_] - dw_[old]) + b_[head_] - b_[old];
    }
    return sum / (h_ * t_);
  }

 private:
  // Draws cell i's (dW, b) into the ring (j + 1 entries: cells i - j .. i) and advances the sliding sum to
  // W_{i+1} - W_{i+1-j}.
  void push_cell() {
    head_ = (head_ + 1U) % (j_ + 1U);
    const double leaving = dw_[(head_ + 1U) % (j_ + 1U)];  // dW_{i-j}, overwritten next time round
    dw_[head_] = sd_dw_ * n_.next();
    b_[head_] = sd_b_ * n_.next();
    sliding_ += dw_[head_];
    if (filled_ >= j_) sliding_ -= leaving;
    ++filled_;
  }

  double d_, sd_dw_ = 0.0, sd_b_ = 0.0, plain_ = 0.0, t_ = 0.0, h_ = 0.0, sliding_ = 0.0;
  std::size_t j_ = 0, head_ = 0, filled_ = 0;
  std::vector<double> dw_, b_;
  Normal n_;
};

// The same filtered white rate drawn exactly for any T with 4 normals per step (DrawMode::kFast). The step
// average is y_k = (1 / (h T)) integral w(s) K(s - (k-1) h) ds, w the white rate (intensity N^2) and
// K(u) = |[0, h] intersect [u, u + T]| the overlap of the step with the window that ends at u + T: a trapezoid
// on [-T, h] with breakpoints -T, h - T, 0, h. With T = (j + phi) h (j whole, 0 <= phi < 1) every breakpoint
// falls on the sample boundaries or at the point (1 - phi) h into a step, so each step is split there into
// two cells (A, then B of length phi h) on which K is linear. On a cell of length l and centre c the
// integral of w against a + b (s - c) is a G0 + b G1, with G0 = integral w ~ N(0, N^2 l) and
// G1 = integral w (s - c) ~ N(0, N^2 l^3 / 12) independent of G0 and of every other cell. So y_k is a fixed
// linear combination of the (G0, G1) of the cells of the last ceil(T / h) + 1 steps, kept in a ring; the
// steps before t = 0 are drawn first, so the output is stationary from the first sample. phi = 0: one
// cell per step (2 normals). Cost per step: 4 normals and 4 (ceil(T / h) + 1) multiply-adds.
class FilteredArwCells final : public sim::Generator {
 public:
  FilteredArwCells(double n_rad_sqrt_s, double inv_t, double h, Normal n) : n_(n) {
    const double t_w = 1.0 / inv_t;
    const double ratio = t_w / h;
    double whole = std::floor(ratio);
    double phi = ratio - whole;
    if (phi > 1.0 - 1e-12) {  // T a whole number of steps up to rounding
      whole += 1.0;
      phi = 0.0;
    }
    if (phi < 1e-12) phi = 0.0;
    if (whole == 0.0 && phi == 0.0) {  // T below 1e-12 h: the white rate itself, one cell of K = T
      coef_.assign(2U, 0.0);
      coef_[0] = n_rad_sqrt_s / std::sqrt(h);
      hist_.assign(kBlock * 2U, 0.0);
      return;
    }
    cells_ = phi > 0.0 ? 2U : 1U;
    steps_ = static_cast<std::size_t>(whole) + (phi > 0.0 ? 1U : 0U) + 1U;  // d = 0 .. ceil(T / h)
    const double len[2] = {(1.0 - phi) * h, phi * h};
    // K(u) of the current step (u relative to its start).
    auto kernel = [h, t_w](double u) { return std::max(0.0, std::min(h, u + t_w) - std::max(0.0, u)); };
    coef_.assign(steps_ * cells_ * 2U, 0.0);
    for (std::size_t d = 0; d < steps_; ++d) {
      double a = -static_cast<double>(d) * h;  // start of step k - d, relative to step k's start
      for (std::size_t c = 0; c < cells_; ++c) {
        const double b = a + len[c];
        const double l = len[c];
        const double k_mid = 0.5 * (kernel(a) + kernel(b));  // K is linear on the cell
        const double slope = (kernel(b) - kernel(a)) / l;
        coef_[(d * cells_ + c) * 2U] = n_rad_sqrt_s * std::sqrt(l) * k_mid / (h * t_w);
        coef_[(d * cells_ + c) * 2U + 1U] = n_rad_sqrt_s * std::sqrt(l * l * l / 12.0) * slope / (h * t_w);
        a = b;
      }
    }
    const std::size_t per = cells_ * 2U;
    hist_.assign((steps_ - 1U + kBlock) * per, 0.0);
    n_.fill(hist_.data(), (steps_ - 1U) * per);  // the steps before t = 0, oldest first
  }
  double step(std::uint64_t) override {
    draw(1U);
    const double y = output(steps_ - 1U);
    keep_last(1U);
    return y;
  }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    draw(n);
    for (std::size_t i = 0; i < n; ++i) y[i] += output(steps_ - 1U + i);
    keep_last(n);
  }

 private:
  // hist_ holds the deviates by step, oldest first: the steps_ - 1 steps before the block, then the block's.
  void draw(std::size_t n) {
    const std::size_t per = cells_ * 2U;
    n_.fill(&hist_[(steps_ - 1U) * per], n * per);
  }
  // The output of the step at hist_ position s: step s - d weighted by coef_[d], d = 0 .. steps_ - 1.
  double output(std::size_t s) const {
    const std::size_t per = cells_ * 2U;
    double y = 0.0;
    for (std::size_t d = 0; d < steps_; ++d) {
      const double* g = &hist_[(s - d) * per];
      const double* c = &coef_[d * per];
      for (std::size_t i = 0; i < per; ++i) y += c[i] * g[i];
    }
    return y;
  }
  // After n steps: their last steps_ - 1 move to the front, the history of the next block.
  void keep_last(std::size_t n) {
    const std::size_t per = cells_ * 2U;
    std::copy(hist_.begin() + static_cast<std::ptrdiff_t>(n * per),
              hist_.begin() + static_cast<std::ptrdiff_t>((n + steps_ - 1U) * per), hist_.begin());
  }

  std::size_t cells_ = 1, steps_ = 1;
  std::vector<double> coef_;  // [d][cell][G0, G1]: the weights of the standard normals behind G0, G1
  std::vector<double> hist_;  // [step][cell][G0, G1] standard normals, (steps_ - 1 + kBlock) steps
  Normal n_;
};

// Eq. 13: stationary OU angle, psi_k = a psi_{k-1} + sigma sqrt(1 - a^2) g_k, a = exp(-alpha h), psi_0 ~ N(0, sigma^2).
class GmAngle final : public sim::Generator {
 public:
  GmAngle(double sigma, double alpha, double h, Normal n) : h_(h), n_(n), g_(kBlock) {
    const double e1 = -det::expm1(-alpha * h);  // 1 - a
    a_ = 1.0 - e1;
    innov_ = sigma * std::sqrt(e1 * (2.0 - e1));
    prev_ = sigma * n_.next();
  }
  double step(std::uint64_t) override { return advance(n_.next()); }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    n_.fill(g_.data(), n);
    for (std::size_t i = 0; i < n; ++i) y[i] += advance(g_[i]);
  }

 private:
  double advance(double g) {
    const double psi = a_ * prev_ + innov_ * g;
    const double y = (psi - prev_) / h_;
    prev_ = psi;
    return y;
  }
  double h_, a_ = 0.0, innov_ = 0.0, prev_ = 0.0;
  Normal n_;
  std::vector<double> g_;  // one block's deviates
};

// One OU rate state advanced exactly by the kernel; returns the average over the step.
struct OuState {
  double rate = 0.0;
  double step(const OuRateKernel& kk, Normal& n, double inv_h) {
    const double g1 = n.next();
    const double g2 = n.next();
    return advance(kk, g1, g2, inv_h);
  }
  // The same step from given deviates (g1 the rate's, g2 the integral's own).
  double advance(const OuRateKernel& kk, double g1, double g2, double inv_h) {
    const double integral = rate * kk.mean_gain + kk.l21 * g1 + kk.l22 * g2;
    rate = kk.decay * rate + kk.l11 * g1;
    return integral * inv_h;
  }
};

class GmRate final : public sim::Generator {
 public:
  GmRate(double sigma, double beta, double h, Normal n)
      : k_(OuRateKernel::make(sigma, beta, h)), inv_h_(1.0 / h), n_(n), g_(2U * kBlock) {
    s_.rate = k_.sigma * n_.next();
  }
  double step(std::uint64_t) override { return s_.step(k_, n_, inv_h_); }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    n_.fill(g_.data(), 2U * n);
    for (std::size_t i = 0; i < n; ++i) y[i] += s_.advance(k_, g_[2U * i], g_[2U * i + 1U], inv_h_);
  }

 private:
  OuRateKernel k_;
  double inv_h_;
  Normal n_;
  OuState s_;
  std::vector<double> g_;  // one block's deviates, (g1, g2) per step
};

// Flicker rate as a sum of OU rates on a log-spaced pole grid (docs/driftsim.md for the accuracy).
class Flicker final : public sim::Generator {
 public:
  // merged: the integral innovations of all poles as one normal (DrawMode::kFast, synth.hpp).
  Flicker(double b, double h, Normal n, double f_low, double f_high, unsigned ppd, bool merged)
      : inv_h_(1.0 / h), merged_(merged), n_(n) {
    const double sigma = std::sqrt(flicker_pole_variance(b, ppd));
    for (double beta : flicker_pole_rates(f_low, f_high, ppd)) kernels_.push_back(OuRateKernel::make(sigma, beta, h));
    states_.resize(kernels_.size());
    for (std::size_t i = 0; i < states_.size(); ++i) states_[i].rate = kernels_[i].sigma * n_.next();
    double v = 0.0;
    for (const OuRateKernel& k : kernels_) v += k.l22 * k.l22;
    l22_merged_ = std::sqrt(v);
    chunk_ = std::max<std::size_t>(1U, std::min(kBlock, kMaxChunkDeviates / per_step()));
    g_.assign(chunk_ * per_step(), 0.0);
  }
  double step(std::uint64_t) override {
    n_.fill(g_.data(), per_step());
    return advance(g_.data());
  }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    const std::size_t per = per_step();
    for (std::size_t first = 0; first < n; first += chunk_) {
      const std::size_t m = std::min(chunk_, n - first);
      n_.fill(g_.data(), m * per);
      for (std::size_t i = 0; i < m; ++i) y[first + i] += advance(&g_[i * per]);
    }
  }

 private:
  // Deviates a step takes, in draw order: merged, one g1 per pole then the merged integral noise; else
  // (g1, g2) per pole.
  std::size_t per_step() const { return merged_ ? states_.size() + 1U : 2U * states_.size(); }
  double advance(const double* g) {
    double y = 0.0;
    const std::size_t poles = states_.size();
    if (!merged_) {
      for (std::size_t i = 0; i < poles; ++i) y += states_[i].advance(kernels_[i], g[2U * i], g[2U * i + 1U], inv_h_);
      return y;
    }
    for (std::size_t i = 0; i < poles; ++i) {
      const OuRateKernel& k = kernels_[i];
      double& rate = states_[i].rate;
      const double g1 = g[i];
      y += rate * k.mean_gain + k.l21 * g1;
      rate = k.decay * rate + k.l11 * g1;
    }
    return (y + l22_merged_ * g[poles]) * inv_h_;
  }

  static constexpr std::size_t kMaxChunkDeviates = 8192;  // g_'s size: 64 KB whatever the pole count
  double inv_h_;
  bool merged_;
  std::size_t chunk_ = 1;  // steps per fill of g_
  double l22_merged_ = 0.0;
  Normal n_;
  std::vector<OuRateKernel> kernels_;
  std::vector<OuState> states_;
  std::vector<double> g_;  // chunk_ steps' deviates, per_step() a step
};

// Rate random walk Omega = K W(t), Omega(0) = 0. Per step: dW = sqrt(h) g1, integral of (W - W_start) over
// the step = h/2 dW + sqrt(h^3 / 12) g2 (exact joint Gaussian: var h^3/3, cov with dW h^2/2).
class Rrw final : public sim::Generator {
 public:
  Rrw(double k, double h, Normal n)
      : k_(k), sqrt_h_(std::sqrt(h)), c2_(std::sqrt(h / 12.0)), n_(n), g_(2U * kBlock) {}
  double step(std::uint64_t) override {
    const double g1 = n_.next();
    const double g2 = n_.next();
    return advance(g1, g2);
  }
  void add_block(std::uint64_t, double* y, std::size_t n) override {
    n_.fill(g_.data(), 2U * n);
    for (std::size_t i = 0; i < n; ++i) y[i] += advance(g_[2U * i], g_[2U * i + 1U]);
  }

 private:
  double advance(double g1, double g2) {
    // average of K (W - W_start) over the step = K (dW / 2 + sqrt(h/12) g2), dW = sqrt(h) g1
    const double dw = sqrt_h_ * g1;
    const double y = rate_ + k_ * (0.5 * dw + c2_ * g2);
    rate_ += k_ * dw;
    return y;
  }
  double k_, sqrt_h_, c2_, rate_ = 0.0;
  Normal n_;
  std::vector<double> g_;  // one block's deviates, (g1, g2) per step
};

// A sin(2 pi f t): average over ((k-1)h, kh] = A sinc(pi f h) sin(2 pi f (k - 1/2) h).
class Sinusoid final : public sim::Generator {
 public:
  Sinusoid(double a, double f, double h) : fh_(f * h) {
    const double x = det::kPi * f * h;
    gain_ = x == 0.0 ? 0.0 : a * det::sin_2pi(0.5 * fh_) / x;
  }
  double step(std::uint64_t k) override {
    return gain_ * det::sin_2pi(det::frac_of_product(fh_, static_cast<double>(k) - 0.5));
  }

 private:
  double fh_, gain_ = 0.0;
};

// size * [t >= at]: average over ((k-1)h, kh] = size * clamp((k h - at) / h, 0, 1).
class BiasStep final : public sim::Generator {
 public:
  BiasStep(double size, double at, double h) : size_(size), at_(at), h_(h) {}
  double step(std::uint64_t k) override {
    const double frac = (static_cast<double>(k) * h_ - at_) / h_;
    return size_ * std::clamp(frac, 0.0, 1.0);
  }

 private:
  double size_, at_, h_;
};

// Narrow-band rate x = Re z of the complex OU state dz = -lambda z dt + sigma sqrt(2 beta) dW_c, lambda =
// beta - i w0, dW_c = dW_1 + i dW_2: autocovariance sigma^2 e^(-beta|t|) cos(w0 t) (model/rate_psd.hpp). Exact
// over a step h: z' = e^{-lambda h} z + eps and integral of x over the step = Re(g z) + eps_I,
// g = (1 - e^{-lambda h}) / lambda, with (Re eps, Im eps, eps_I) jointly Gaussian: with kernels
// a(v) = e^{-lambda v}, b(v) = (1 - e^{-lambda v}) / lambda (v = h - u) and s = 2 beta sigma^2,
//   var Re eps = var Im eps = s int |a|^2 = sigma^2 (1 - e^{-2 beta h}),   cov(Re eps, Im eps) = 0,
//   cov(Re eps, eps_I) = s Re int a conj(b),   cov(Im eps, eps_I) = s Im int a conj(b),   var eps_I = s int |b|^2,
//   int a conj(b) = [(1 - e^{-lambda h}) / lambda - (1 - e^{-2 beta h}) / (2 beta)] / conj(lambda),
//   int |b|^2 = [h - 2 Re((1 - e^{-lambda h}) / lambda) + (1 - e^{-2 beta h}) / (2 beta)] / |lambda|^2
// (var eps_I ~ h^3 at |lambda| h << 1 is a difference of O(h) terms: ~1e-16 / (|lambda| h)^2 relative error).
// z_0 from the stationary law (Re, Im iid N(0, sigma^2)). Cost: 3 normal draws per step.
class Resonance final : public sim::Generator {
 public:
  Resonance(double sigma, double beta, double f0, double h, Normal n) : inv_h_(1.0 / h), n_(n) {
    const double decay = det::exp(-beta * h);
    const double c = det::cos_2pi(f0 * h);
    const double s = det::sin_2pi(f0 * h);
    // e^{-lambda h} = e^{-beta h} e^{i w0 h}
    er_ = decay * c;
    ei_ = decay * s;
    const double w0 = 2.0 * det::kPi * f0;
    const double l2 = beta * beta + w0 * w0;
    // g = (1 - e^{-lambda h}) / lambda = (1 - e) conj(lambda) / |lambda|^2, conj(lambda) = beta + i w0
    const double ur = 1.0 - er_;
    const double ui = -ei_;
    gr_ = (ur * beta - ui * w0) / l2;
    gi_ = (ur * w0 + ui * beta) / l2;
    const double one_m_e2 = -det::expm1(-2.0 * beta * h);  // 1 - e^{-2 beta h}
    const double q = one_m_e2 / (2.0 * beta);
    // int a conj(b) = (g - q) / conj(lambda) = (g - q) lambda / |lambda|^2, lambda = beta - i w0
    const double dr = gr_ - q;
    const double di = gi_;
    const double abr = (dr * beta + di * w0) / l2;
    const double abi = (di * beta - dr * w0) / l2;
    const double bb = (h - 2.0 * gr_ + q) / l2;
    const double sc = 2.0 * beta * sigma * sigma;
    const double var_e = sigma * sigma * one_m_e2;
    l11_ = std::sqrt(var_e);
    l31_ = l11_ > 0.0 ? sc * abr / l11_ : 0.0;
    l32_ = l11_ > 0.0 ? sc * abi / l11_ : 0.0;
    l33_ = std::sqrt(std::max(0.0, sc * bb - l31_ * l31_ - l32_ * l32_));
    zr_ = sigma * n_.next();
    zi_ = sigma * n_.next();
  }
  double step(std::uint64_t) override {
    const double g1 = n_.next();
    const double g2 = n_.next();
    const double g3 = n_.next();
    const double integral = gr_ * zr_ - gi_ * zi_ + l31_ * g1 + l32_ * g2 + l33_ * g3;
    const double zr = er_ * zr_ - ei_ * zi_ + l11_ * g1;
    const double zi = er_ * zi_ + ei_ * zr_ + l11_ * g2;
    zr_ = zr;
    zi_ = zi;
    return integral * inv_h_;
  }

 private:
  double inv_h_, er_ = 0.0, ei_ = 0.0, gr_ = 0.0, gi_ = 0.0;
  double l11_ = 0.0, l31_ = 0.0, l32_ = 0.0, l33_ = 0.0, zr_ = 0.0, zi_ = 0.0;
  Normal n_;
};

}  // namespace

void Generator::add_block(std::uint64_t k0, double* y, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) y[i] += step(k0 + i);
}

OuRateKernel OuRateKernel::make(double sigma, double beta, double h) {
  OuRateKernel k;
  const double x = beta * h;
  const double e1 = -det::expm1(-x);  // 1 - a
  k.decay = 1.0 - e1;
  k.mean_gain = x < 1e-300 ? h : e1 / beta;
  const double s2 = sigma * sigma;
  const double var_rate = s2 * e1 * (2.0 - e1);                      // sigma^2 (1 - a^2)
  const double var_int = 2.0 * s2 / (beta * beta) * ou_integral_var_shape(x);  // 2 sigma^2 / beta^2 f(x)
  const double cov = s2 * e1 * e1 / beta;                            // 2 beta sigma^2 (1 - a)^2 / (2 beta^2)
  k.l11 = std::sqrt(var_rate);
  k.l21 = k.l11 > 0.0 ? cov / k.l11 : 0.0;
  k.l22 = std::sqrt(std::max(0.0, var_int - k.l21 * k.l21));
  k.sigma = sigma;
  return k;
}

std::vector<double> flicker_pole_rates(double f_low_hz, double f_high_hz, unsigned poles_per_decade) {
  std::vector<double> out;
  const double step = det::log(10.0) / static_cast<double>(poles_per_decade);
  for (int i = 0; i < 4096; ++i) {
    const double f = f_low_hz * det::exp(step * static_cast<double>(i));
    out.push_back(2.0 * det::kPi * f);
    if (f >= f_high_hz * (1.0 - 1e-12)) break;  // the last pole is the first at or above f_high
  }
  return out;
}

double flicker_pole_variance(double b_rad_s, unsigned poles_per_decade) {
  // Equal variances c on poles spaced by ratio r give S(f) = sum 2 c beta / (beta^2 + w^2) ~ c / (2 f ln r)
  // (two-sided); matching B^2 / (2 pi f) gives c = B^2 ln r / pi.
  const double ln_r = det::log(10.0) / static_cast<double>(poles_per_decade);
  return b_rad_s * b_rad_s * ln_r / det::kPi;
}

std::unique_ptr<sim::Generator> make_generator(model::Component c, const double* p, double h, std::uint64_t seed,
                                               double flicker_low_hz, double flicker_high_hz, unsigned flicker_ppd,
                                               DrawMode draws) {
  const double p0 = p[0];
  const double p1 = p[1];
  const Normal n(seed, draws == DrawMode::kFast ? NormalMethod::kZiggurat : NormalMethod::kPolar);
  switch (c) {
    case Component::kBias: return std::make_unique<Bias>(p0);
    case Component::kRamp: return std::make_unique<Ramp>(p0, h);
    case Component::kPoly: return std::make_unique<Poly>(p0, p1, h);
    case Component::kWhiteAngle: return std::make_unique<WhiteAngle>(p0, h, n);
    case Component::kArw: return std::make_unique<Arw>(p0, h, n);
    case Component::kGmAngle: return std::make_unique<GmAngle>(p0, p1, h, n);
    case Component::kGmRate: return std::make_unique<GmRate>(p0, p1, h, n);
    case Component::kBiasInstability:
      return std::make_unique<Flicker>(p0, h, n, flicker_low_hz, flicker_high_hz, flicker_ppd,
                                       draws == DrawMode::kFast);
    case Component::kRrw: return std::make_unique<Rrw>(p0, h, n);
    case Component::kSinusoid: return std::make_unique<Sinusoid>(p0, p1, h);
    case Component::kBiasStep: return std::make_unique<BiasStep>(p0, p1, h);
    case Component::kFilteredArw:
      if (draws == DrawMode::kFast) return std::make_unique<FilteredArwCells>(p0, p1, h, n);
      return std::make_unique<FilteredArw>(p0, p1, h, n);
    case Component::kResonance: return std::make_unique<Resonance>(p0, p1, p[2], h, n);
    case Component::kCount: break;
  }
  return nullptr;
}

}  // namespace driftwatch::sim
