#include "explain/band.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <atomic>

#include "explain/parallel.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "sim/synth.hpp"

namespace driftwatch::explain {

RecordSf batch_sf(const std::vector<std::int64_t>& counts, const std::vector<std::uint32_t>& m_list, double lsb_rad_s,
                  double tau0_s) {
  RecordSf out;
  out.tau0_s = tau0_s;
  out.samples = counts.size();
  const std::size_t pts = counts.size() + 1U;
  std::vector<std::uint32_t> ms;
  for (std::uint32_t m : m_list) {
    if (kOrders * static_cast<std::size_t>(m) + kMinIncrements > pts) break;
    ms.push_back(m);
  }
  const double angle_lsb = lsb_rad_s * tau0_s;
  // The core estimator itself (full overlap, exact integer sums), fed in blocks: no second copy of Eq. 3-5.
  // At most Estimator::kMaxLevels taus per instance.
  struct alignas(16) Block16 {
    unsigned char b[16];
  };
  for (std::size_t first = 0; first < ms.size(); first += sf::Estimator::kMaxLevels) {
    const std::size_t n = std::min<std::size_t>(sf::Estimator::kMaxLevels, ms.size() - first);
    sf::Config c;
    c.kind = sf::InputKind::kRateCounts;
    c.max_order = kOrders;
    c.m_list = ms.data() + first;
    c.m_count = n;
    const std::size_t bytes = sf::Estimator::state_bytes(c);
    std::vector<Block16> storage(bytes / sizeof(Block16) + 1U);
    sf::Estimator est;
    if (est.init(c, storage.data(), storage.size() * sizeof(Block16)) != sf::ConfigStatus::kOk) break;
    est.push_block(counts.data(), counts.size());
    for (std::size_t level = 0; level < est.level_count(); ++level) {
      for (unsigned order = 1; order <= kOrders; ++order) {
        const sf::Readout r = sf::read(est.cumulative(level, order), sf::Scale{tau0_s, angle_lsb});
        if (r.valid && r.sf > 0.0) out.points.push_back({order, r.m, r.tau_s, r.sf, r.count});
      }
    }
  }
  return out;
}

model::Params to_sim_params(const model::Params& fitted, double duration_s) {
  model::Params p = fitted;
  if (!p.has(model::Component::kBias)) return p;
  double a1 = p.get(model::Component::kBias);
  if (p.has(model::Component::kRamp)) a1 -= p.get(model::Component::kRamp) * duration_s / 2.0;
  if (p.has(model::Component::kBiasStep)) {
    const double at = p.get(model::Component::kBiasStep, 1);
    a1 -= p.get(model::Component::kBiasStep) * std::max(0.0, duration_s - at) / duration_s;
  }
  p.value[static_cast<std::size_t>(model::Component::kBias)][0] = a1;
  return p;
}

Band monte_carlo_band(const model::Params& params, const RecordSf& meas, const BandOptions& options) {
  const std::size_t np = meas.points.size();
  std::map<std::pair<unsigned, std::uint32_t>, std::size_t> where;
  for (std::size_t i = 0; i < np; ++i) where[{meas.points[i].order, meas.points[i].m}] = i;

  std::vector<std::uint32_t> m_list;
  for (const SfPoint& p : meas.points)
    if (m_list.empty() || m_list.back() != p.m) m_list.push_back(p.m);
  const unsigned runs = options.runs;
  std::vector<std::vector<double>> ln(runs, std::vector<double>(np, NAN));
  const double rate_hz = 1.0 / meas.tau0_s;
  sim::SensorEffects fx;
  // Without quantisation the counts need an LSB of their own: 1e-6 of the per-sample rate noise is ample.
  double lsb = options.lsb_rad_s;
  if (!(lsb > 0.0)) {
    const double d1 = meas.points.empty() ? 1e-12 : meas.points.front().sf;
    lsb = std::sqrt(d1) / meas.tau0_s * 1e-6;
  }
  fx.lsb_rad_s = lsb;
  sim::SynthOptions so;
  so.flicker_low_hz = 1.0 / (static_cast<double>(meas.samples) * meas.tau0_s);
  so.draws = options.draws;

  const model::Params sim_params = to_sim_params(params, static_cast<double>(meas.samples) * meas.tau0_s);
  std::atomic<unsigned> finished{0};
  parallel_for(runs, options.threads, [&](std::size_t r) {
    // One buffer per thread for all its replicas (each overwrites every sample): no 8 bytes a sample to
    // allocate and clear per replica.
    thread_local std::vector<std::int64_t> counts;
    counts.resize(static_cast<std::size_t>(meas.samples));
    sim::Synth s(sim_params, rate_hz, options.seed + r, fx, so);
    s.next_counts(counts.data(), counts.size());
    const RecordSf x = batch_sf(counts, m_list, lsb, meas.tau0_s);
    for (const SfPoint& p : x.points) {
      auto it = where.find({p.order, p.m});
      if (it != where.end()) ln[r][it->second] = std::log(p.sf);
    }
    const unsigned done = ++finished;
    if (options.on_run) options.on_run(done, runs);
  });

  Band b;
  b.runs = runs;
  b.replica_ln = ln;
  b.center_ln.assign(np, NAN);
  b.sd_ln.assign(np, NAN);
  for (std::size_t i = 0; i < np; ++i) {
    double s = 0.0;
    double s2 = 0.0;
    unsigned n = 0;
    for (unsigned r = 0; r < runs; ++r) {
      if (!std::isfinite(ln[r][i])) continue;
      s += ln[r][i];
      ++n;
    }
    if (n < 3U) continue;
    const double mean = s / n;
    for (unsigned r = 0; r < runs; ++r)
      if (std::isfinite(ln[r][i])) s2 += (ln[r][i] - mean) * (ln[r][i] - mean);
    b.center_ln[i] = mean;
    b.sd_ln[i] = std::sqrt(s2 / (n - 1U));
  }
  return b;
}

ReplicaChi2 replica_chi2(const Band& band, const std::vector<double>& sd_ln) {
  ReplicaChi2 out;
  std::vector<double> c2;
  for (const std::vector<double>& run : band.replica_ln) {
    double c = 0.0;
    for (std::size_t i = 0; i < run.size() && i < sd_ln.size() && i < band.center_ln.size(); ++i) {
      const double z = (run[i] - band.center_ln[i]) / sd_ln[i];
      if (std::isfinite(z)) c += z * z;
    }
    c2.push_back(c);
  }
  out.runs = static_cast<unsigned>(c2.size());
  if (out.runs < 3U) return out;
  for (double c : c2) out.mean += c;
  out.mean /= static_cast<double>(out.runs);
  for (double c : c2) out.var += (c - out.mean) * (c - out.mean);
  out.var /= static_cast<double>(out.runs - 1U);
  return out;
}

}  // namespace driftwatch::explain
