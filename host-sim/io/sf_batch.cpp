#include "io/sf_batch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <sys/mman.h>
#include <string>

#include "fixed/wide_arith.hpp"
#include "io/input_error.hpp"
#include "sf/tau_ladder.hpp"

#include "stats/edf.hpp"
#include "stats/interval.hpp"
#include "stats/noise_alpha.hpp"
#include "stats/noise_id.hpp"

namespace driftwatch::io {

namespace {

std::string bytes_text(std::size_t b) {
  char buf[64];
  if (b >= (std::size_t{1} << 30U)) {
    std::snprintf(buf, sizeof buf, "%.2f GiB", static_cast<double>(b) / 1073741824.0);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(b) / 1048576.0);
  }
  return buf;
}

sf::Config config_for(const SfRequest& r, unsigned max_order, const std::vector<std::uint32_t>& m) {
  sf::Config c;
  c.kind = r.kind;
  c.max_order = max_order;
  c.m_list = m.data();
  c.m_count = m.size();
  c.overlap_p = r.overlap_p;
  return c;
}

struct alignas(sf::Estimator::kStorageAlign) Block {
  unsigned char bytes[sf::Estimator::kStorageAlign];
};

// The estimators' storage, allocated once and reused pass after pass. Not zero-filled here: init() clears
// the bytes it lays out. Above 2 MiB (full overlap: tens of MB of history) it is aligned to 2 MiB and offered
// to the kernel as huge pages, so that init()'s clearing takes one page fault per 2 MiB instead of per 4 KiB
// (a third of the whole process's CPU time at 10^7 samples, octave taus, N <= 3, with 4 KiB pages).
class StateStorage {
 public:
  explicit StateStorage(std::size_t bytes) {
    constexpr std::size_t kHuge = std::size_t{2} << 20U;
    if (bytes >= kHuge) {
      const std::size_t rounded = (bytes + kHuge - 1U) / kHuge * kHuge;
      p_ = static_cast<Block*>(std::aligned_alloc(kHuge, rounded));
#ifdef MADV_HUGEPAGE
      if (p_ != nullptr) (void)::madvise(p_, rounded, MADV_HUGEPAGE);
#endif
    } else {
      p_ = static_cast<Block*>(std::aligned_alloc(alignof(Block), (bytes + sizeof(Block) - 1U) / sizeof(Block) * sizeof(Block)));
    }
    if (p_ == nullptr) throw std::bad_alloc();
  }
  ~StateStorage() { std::free(p_); }
  StateStorage(const StateStorage&) = delete;
  StateStorage& operator=(const StateStorage&) = delete;
  Block* blocks() const { return p_; }

 private:
  Block* p_ = nullptr;
};

// Eq. 3: every used first increment of the de-biased angle lacks exactly b m counts (it spans m valid
// rates). Restores the exact sums of the original increments: sum += count b m, sumsq += 2 b m sum +
// count (b m)^2, so the readout is bit for bit the one of the biased input. False (raw unchanged) when
// they do not fit 128 bits. Exact 128-bit arithmetic on every target (core/fixed/wide_arith.hpp).
bool restore_bias(sf::RawEstimate& raw, std::int64_t bias) {
  wide::I128 bm{};  // |b m| < 2^95
  if (!wide::checked_mul(bm, wide::from_int64(bias), wide::I128{raw.m, 0})) return false;
  const wide::I128 s1 = raw.sum;
  const wide::I128 cnt{raw.count, 0};
  wide::I128 add_sum{};
  wide::I128 sum = s1;
  if (!wide::checked_mul(add_sum, cnt, bm) || !wide::checked_add(sum, add_sum)) return false;
  // sumsq' = s2 + bm (2 s1 + count bm) = s2 + bm (s1 + sum)
  wide::I128 both = s1;
  wide::I128 cross{};
  if (!wide::checked_add(both, sum) || !wide::checked_mul(cross, bm, both)) return false;
  wide::U128 s2_new = raw.sumsq;
  if (!wide::is_negative(cross)) {
    if (!wide::add(s2_new, wide::magnitude(cross))) return false;
  } else {
    // False when |cross| > s2, which cannot happen for exact sums of squares.
    if (!wide::sub(s2_new, wide::magnitude(cross))) return false;
  }
  raw.sum = sum;
  raw.sumsq = s2_new;
  return true;
}

// EDF and intervals for every estimate of one order, in ascending m (noise id needs the neighbours).
void add_statistics(std::vector<SfEstimate>& all, unsigned order, bool stable32_edf) {
  std::vector<SfEstimate*> row;
  for (SfEstimate& e : all) {
    if (e.readout.order == order) row.push_back(&e);
  }
  std::vector<double> m(row.size());
  std::vector<double> sfv(row.size());
  std::vector<int> alpha(row.size(), stats::kAlphaUnknown);
  for (std::size_t i = 0; i < row.size(); ++i) {
    m[i] = static_cast<double>(row[i]->readout.m);
    sfv[i] = row[i]->readout.valid ? row[i]->readout.sf : 0.0;
  }
  if (!row.empty()) stats::identify_ladder(order, m.data(), sfv.data(), row.size(), alpha.data());
  for (std::size_t i = 0; i < row.size(); ++i) {
    SfEstimate& e = *row[i];
    if (!e.readout.valid) continue;
    e.have_stats = true;
    e.alpha = alpha[i];
    e.alpha_known = alpha[i] != stats::kAlphaUnknown;
    const stats::EdfDetail d =
        stats::edf_sf_detail(alpha[i], order, e.readout.m, e.readout.count, e.decimation,
                             stable32_edf ? stats::EdfModel::kStable32 : stats::EdfModel::kPointSampled);
    e.edf = d.edf;
    e.edf_fallback = d.method == stats::EdfCase::kFallback;
    const stats::Interval ci = stats::sf_interval(e.readout.sf, d.edf, stats::kOneSigma);
    const stats::Interval cd = stats::dev_interval(e.readout.dev, d.edf, stats::kOneSigma);
    e.ci_low = ci.low;
    e.ci_high = ci.high;
    e.dev_low = cd.low;
    e.dev_high = cd.high;
  }
}

// The estimates of one instance, by level then order, appended to res.estimates.
void read_out(const sf::Estimator& est, const SfRequest& r, std::int64_t bias, const sf::Scale& scale, SfResult& res) {
  const bool rate = r.kind == sf::InputKind::kRateCounts;
  for (std::size_t level = 0; level < est.level_count(); ++level) {
    for (unsigned n : r.orders) {
      SfEstimate e;
      sf::RawEstimate raw = est.cumulative(level, n);
      bool restored = true;
      if (n == 1U && bias != 0 && raw.count > 0U) restored = restore_bias(raw, bias);
      e.readout = sf::read(raw, scale);
      if (!restored) {
        // The exact sums of the biased increments exceed 128 bits (the reason for de-biasing): restore in
        // double. The variance is unchanged; the mean gets b m back.
        sf::Readout& ro = e.readout;
        ro.mean += static_cast<double>(bias) * static_cast<double>(raw.m) * res.angle_lsb;
        ro.sf = ro.var + ro.mean * ro.mean;
        ro.dev = sf::dev_from_sf(1U, ro.sf, ro.tau_s);
      }
      e.decimation = raw.decimation;
      const double inc_err = rate ? std::ldexp(1.0, static_cast<int>(n) - 1) * static_cast<double>(raw.m) *
                                        r.sample_error_bound * r.tau0_s
                                  : std::ldexp(1.0, static_cast<int>(n)) * r.sample_error_bound;
      const double root = std::sqrt(e.readout.sf);
      e.quant_rel_bound = inc_err == 0.0 ? 0.0 : (root > 0.0 ? inc_err / root : HUGE_VAL);
      res.estimates.push_back(e);
    }
  }
}

}  // namespace

std::int64_t rate_bias_counts(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status) {
  RateBias b;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (status.empty() || status[i] == sf::SampleStatus::kValid) b.add(counts[i]);
  }
  return b.counts();
}


double sf_confidence() { return 0.68268949213708589717; }

SfPlan plan_sf(std::uint64_t samples, const SfRequest& r) {
  SfPlan p;
  p.samples = samples;
  p.points = r.kind == sf::InputKind::kRateCounts ? samples + 1U : samples;
  if (r.orders.empty()) throw InputError("no structure-function order requested");
  for (unsigned n : r.orders) {
    if (n < 1U || n > sf::kMaxOrder) {
      throw InputError("order " + std::to_string(n) + " is not available: orders are 1.." + std::to_string(sf::kMaxOrder));
    }
  }
  p.max_order = *std::max_element(r.orders.begin(), r.orders.end());
  const std::uint64_t record_m = p.points > 0U ? (p.points - 1U) / p.max_order : 0U;
  const std::string record = std::to_string(samples) + " sample" + (samples == 1U ? "" : "s") + " (" +
                             std::to_string(p.points) + " angle points)";
  if (record_m == 0U) {
    throw InputError("record too short: " + record + "; order " + std::to_string(p.max_order) + " needs at least " +
                     std::to_string(p.max_order + 1U) + " angle points");
  }
  const std::uint32_t m_max = static_cast<std::uint32_t>(std::min<std::uint64_t>(record_m, 0xFFFFFFFFU));
  switch (r.ladder) {
    case TauLadder::kOctave:
      p.m_values.resize(sf::octave_count(m_max));
      p.m_values.resize(sf::octave_ladder(m_max, p.m_values.data(), p.m_values.size()));
      break;
    case TauLadder::kDecade:
      p.m_values.resize(3U * 11U);
      p.m_values.resize(sf::decade_ladder(m_max, p.m_values.data(), p.m_values.size()));
      break;
    case TauLadder::kAll:
      p.m_values.resize(m_max);
      p.m_values.resize(sf::all_ladder(m_max, p.m_values.data(), p.m_values.size()));
      break;
    case TauLadder::kList: {
      p.m_values = r.m_list;
      std::sort(p.m_values.begin(), p.m_values.end());
      p.m_values.erase(std::unique(p.m_values.begin(), p.m_values.end()), p.m_values.end());
      if (p.m_values.empty()) throw InputError("empty list of taus");
      for (std::uint32_t m : p.m_values) {
        if (m == 0U) throw InputError("tau multiple m = 0 is not allowed (m >= 1)");
        if (m > m_max) {
          throw InputError("tau m = " + std::to_string(m) + " is too long for the record: order " +
                           std::to_string(p.max_order) + " needs " + std::to_string(p.max_order) + " * " +
                           std::to_string(m) + " + 1 = " +
                           std::to_string(static_cast<std::uint64_t>(p.max_order) * m + 1U) +
                           " angle points, the record has " + record + "; the largest usable m is " +
                           std::to_string(m_max));
        }
      }
      break;
    }
  }
  for (std::size_t i = 0; i < p.m_values.size(); i += sf::Estimator::kMaxLevels) {
    const std::size_t end = std::min(p.m_values.size(), i + sf::Estimator::kMaxLevels);
    p.groups.emplace_back(p.m_values.begin() + static_cast<std::ptrdiff_t>(i),
                          p.m_values.begin() + static_cast<std::ptrdiff_t>(end));
  }
  for (const auto& g : p.groups) {
    const sf::Config c = config_for(r, p.max_order, g);
    const std::size_t b = sf::Estimator::state_bytes(c);
    if (b == 0U || b > r.max_state_bytes) {
      throw InputError("estimator state for m up to " + std::to_string(g.back()) +
                       (r.overlap_p == 0U ? " with full overlap" : " with overlap " + std::to_string(r.overlap_p)) +
                       " would need " + (b == 0U ? std::string("more than 4 GiB") : bytes_text(b)) + " (limit " +
                       bytes_text(r.max_state_bytes) + "); use --overlap P or fewer/shorter taus");
    }
    p.state_bytes = std::max(p.state_bytes, b);
  }
  return p;
}

SfResult run_sf(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status,
                const SfRequest& r) {
  return run_sf(counts, status, r, plan_sf(counts.size(), r));
}

SfResult run_sf(const std::vector<std::int64_t>& counts, const std::vector<sf::SampleStatus>& status,
                const SfRequest& r, const SfPlan& plan) {
  if (!status.empty() && status.size() != counts.size()) throw InputError("internal: status and counts differ in length");
  const bool rate = r.kind == sf::InputKind::kRateCounts;
  const BlockReader held = [&](const BlockSink& sink) {
    constexpr std::size_t kBlock = 4096;
    for (std::size_t i = 0; i < counts.size(); i += kBlock) {
      const std::size_t n = std::min(kBlock, counts.size() - i);
      sink(counts.data() + i, status.empty() ? nullptr : status.data() + i, n);
    }
  };
  return run_sf_blocks(held, rate ? rate_bias_counts(counts, status) : 0, r, plan, 0U);
}

SfResult run_sf_blocks(const BlockReader& read, std::int64_t bias, const SfRequest& r, const SfPlan& plan,
                       std::size_t pass_storage_bytes) {
  SfResult res;
  res.plan = plan;
  const bool rate = r.kind == sf::InputKind::kRateCounts;
  res.angle_lsb = rate ? r.lsb * r.tau0_s : r.lsb;
  const sf::Scale scale{r.tau0_s, res.angle_lsb};
  res.rate_bias_counts = bias;
  const std::size_t blocks = plan.state_bytes / sizeof(Block) + 1U;  // per instance
  const std::size_t instances = plan.groups.size();
  const std::size_t per_pass =
      std::min(instances, std::max<std::size_t>(1U, pass_storage_bytes / (blocks * sizeof(Block))));
  const StateStorage storage(blocks * per_pass * sizeof(Block));
  std::vector<sf::Estimator> est(per_pass);
  // Runs of valid samples go through push_block (same state as push(), several times faster);
  // missing or saturated samples one by one.
  constexpr std::size_t kRun = 4096;
  std::vector<std::int64_t> run(kRun);
  std::size_t used = 0;  // of run
  std::size_t live = 0;  // instances of this pass
  auto flush = [&]() {
    for (std::size_t k = 0; k < live; ++k) est[k].push_block(run.data(), used);
    used = 0;
  };
  const BlockSink sink = [&](const std::int64_t* counts, const sf::SampleStatus* status, std::size_t n) {
    if (status == nullptr) {  // all valid: de-biased into runs of kRun in one vectorisable loop per run
      for (std::size_t i = 0; i < n;) {
        const std::size_t take = std::min(n - i, kRun - used);
        std::int64_t* out = run.data() + used;
        for (std::size_t j = 0; j < take; ++j) out[j] = counts[i + j] - bias;
        i += take;
        used += take;
        if (used == kRun) flush();
      }
      flush();
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (status[i] == sf::SampleStatus::kValid) {
        run[used++] = counts[i] - bias;
        if (used == kRun) flush();
      } else {
        flush();
        for (std::size_t k = 0; k < live; ++k) est[k].push(counts[i] - bias, status[i]);
      }
    }
    flush();
  };
  for (std::size_t first = 0; first < instances; first += per_pass) {
    live = std::min(per_pass, instances - first);
    for (std::size_t k = 0; k < live; ++k) {
      const sf::Config c = config_for(r, plan.max_order, plan.groups[first + k]);
      const sf::ConfigStatus st = est[k].init(c, storage.blocks() + k * blocks, blocks * sizeof(Block));
      if (st != sf::ConfigStatus::kOk) throw InputError(std::string("estimator configuration: ") + sf::to_string(st));
    }
    read(sink);
    if (first == 0U) res.counters = est[0].counters();
    for (std::size_t k = 0; k < live; ++k) read_out(est[k], r, bias, scale, res);
  }
  for (unsigned n : r.orders) add_statistics(res.estimates, n, r.stable32_edf);
  return res;
}

}  // namespace driftwatch::io
