#include "monitor.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>

#include "model/structure_function.hpp"
#include "period.hpp"
#include "protocol/ari.hpp"
#include "protocol/counter.hpp"
#include "protocol/health.hpp"
#include "protocol/j1939_id.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/telemetry.hpp"
#include "sf/readout.hpp"
#include "stats/chi2.hpp"
#include "stats/edf.hpp"
#include "stats/noise_alpha.hpp"

namespace driftwatch::firmware {
namespace {

double effective_count(std::uint64_t count, unsigned order, std::uint32_t m) {
  return static_cast<double>(count) / (static_cast<double>(order) * static_cast<double>(m));
}

std::uint8_t log2_u32(std::uint32_t m) {
  std::uint8_t k = 0;
  while ((m >> k) > 1U) ++k;
  return k;
}

}  // namespace

health::Interval sf_interval(double sf, std::uint64_t count, unsigned order, std::uint32_t m, std::uint32_t decimation,
                             int alpha, double confidence) {
  health::Interval ci;
  // Greenhall & Riley 2003 EDF (core/stats) for the noise that dominates this tau in the reference model.
  const double nu = stats::edf_sf(alpha, order, m, count, decimation);
  if (!(nu > 0.0) || !std::isfinite(sf) || sf < 0.0) return ci;
  const double alpha_ci = 1.0 - confidence;
  // NIST SP 1065 Eq. 45.
  ci.value = sf;
  ci.lo = nu * sf / stats::chi2_quantile(1.0 - alpha_ci / 2.0, nu);
  ci.hi = nu * sf / stats::chi2_quantile(alpha_ci / 2.0, nu);
  ci.valid = std::isfinite(ci.lo) && std::isfinite(ci.hi);
  return ci;
}

health::Interval mean_interval(double mean, double var, std::uint64_t count, unsigned order, std::uint32_t m, double confidence) {
  health::Interval ci;
  const double n = effective_count(count, order, m);
  if (n < 1.0 || !std::isfinite(mean) || !std::isfinite(var)) return ci;
  const double z = stats::normal_quantile(1.0 - (1.0 - confidence) / 2.0);
  const double half = z * std::sqrt(std::max(var, 0.0) / n);
  ci.value = mean;
  ci.lo = mean - half;
  ci.hi = mean + half;
  ci.valid = true;
  return ci;
}

struct Monitor::Axis {
  unsigned index = 0;
  // Valid samples wait in `pending` and go into the estimator by push_block() (byte-identical to push() per
  // sample, a fraction of the cost) when it is full and before anything else touches the estimator: every
  // access goes through est(), so nothing ever sees the estimator without the samples already taken.
  sf::Estimator estimator_;
  std::int64_t pending[kPushBatchMax];
  std::size_t pending_n = 0;
  std::size_t batch = kPushBatchMax;  // 0: every sample through push() at once
  void flush() {
    if (pending_n == 0U) return;
    estimator_.push_block(pending, pending_n);
    pending_n = 0;
  }
  sf::Estimator& est() {
    flush();
    return estimator_;
  }
  void take_valid(std::int64_t counts) {
    if (batch == 0U) {
      estimator_.push(counts, sf::SampleStatus::kValid);
      return;
    }
    pending[pending_n++] = counts;
    if (pending_n >= batch) flush();
  }
  unsigned char* storage = nullptr;
  std::size_t storage_bytes = 0;
  protocol::SequenceTracker sequence;
  bool held = false;  // a frame with a far sequence or a far step waits for the next frame's confirmation
  bool held_for_step = false;  // held because of its value, not its sequence
  protocol::NativeSample held_sample;
  std::int64_t held_ns = 0;
  // The frames taken most recently, by sequence modulo kWindow: a repeated sequence within the tracker's window
  // is compared with what was taken for it (sequences further back are stale and dropped anyway).
  struct Recent {
    std::uint32_t sequence = 0;
    std::uint32_t payload = 0;  // payload_of()
    bool used = false;
  };
  Recent recent[protocol::SequenceTracker::kWindow];
  bool have_last = false;  // a valid sample taken since the start or the last resync: the step check's base
  protocol::NativeSample last;
  health::AxisMonitor monitor;
  health::ModelObservation last_obs;
  // The cumulative sums at the bias_instability and rrw checks at the last evaluation (level shifts: each
  // block's increments are the difference); none after init or a resume.
  sf::RawEstimate shift_prev[2];
  bool shift_prev_valid = false;
  std::int64_t next_index = -1;
  std::uint64_t samples = 0;
  bool dirty = true;
  std::uint8_t counter = 0;
  ~Axis() { ::operator delete[](storage, std::align_val_t{sf::Estimator::kStorageAlign}); }
};

Monitor::Monitor() = default;
Monitor::~Monitor() = default;

std::string Monitor::init(const DaemonConfig& config, const model::Params& reference, SendFn send,
                          const ReferenceQuality* quality) {
  config_ = config;
  send_ = std::move(send);
  publish_period_ns_ = period_ns(config.publish_period_s);
  if (publish_period_ns_ < 0) return "[health] publish_period_s: " + std::to_string(config.publish_period_s) + " s is outside 0..1 week";
  if (period_ns(config.telemetry.period_s) < 0) return "[telemetry] period_s: " + std::to_string(config.telemetry.period_s) + " s is outside 0..1 week";
  if (period_ns(config.tick_period_s) <= 0) return "[health] tick_period_s: " + std::to_string(config.tick_period_s) + " s is outside (0, 1 week]";
  publish_grid_.configure(publish_period_ns_, period_ns(config.tick_period_s));
  m_list_.clear();
  for (std::uint32_t m = 1; m <= config.max_m; m *= 2U) m_list_.push_back(m);
  const TelemetryConfig& tc = config.telemetry;
  const bool reports = tc.period_s > 0.0;
  // The health checks need D^1 and D^2; the telemetry may ask for higher orders (a different estimator
  // configuration: a persisted state of the other one is refused at import, never misread).
  unsigned max_order = 2;
  if (reports)
    for (unsigned n = 1; n <= protocol::kMaxSfOrder; ++n)
      if ((tc.order_mask & (1U << (n - 1U))) != 0U) max_order = std::max(max_order, n);
  sf::Config ec;
  ec.kind = sf::InputKind::kRateCounts;
  ec.max_order = max_order;
  ec.m_list = m_list_.data();
  ec.m_count = m_list_.size();
  ec.overlap_p = config.overlap_p;
  ec.live_window_points = config.live_window_points;
  const sf::ConfigStatus vs = sf::Estimator::validate(ec);
  if (vs != sf::ConfigStatus::kOk) return std::string("estimator configuration: ") + sf::to_string(vs);
  // The longest increment spans max_order * max_m samples: that many missing samples end every increment.
  break_samples_ = max_order * config.max_m;
  // In counts of the native frame (a bound beyond the int24 field is no bound).
  auto counts_of = [&](double rad_s) {
    const double c = rad_s / config.rate_lsb_rad_s;
    return rad_s > 0.0 && c < static_cast<double>(protocol::kSequenceModulus) ? static_cast<std::int64_t>(std::floor(c)) : 0;
  };
  full_scale_counts_ = counts_of(config.full_scale_rad_s);
  max_step_counts_ = counts_of(config.max_step_rad_s);
  log_.clear();
  log_dropped_ = 0;

  const double tau0 = 1.0 / config.rate_hz;
  health::Reference ref;
  struct Check {
    const char* name;
    std::uint32_t m;
    double* out;
  } checks[] = {{"arw", config.arw_m, &ref.arw_sf},
                {"bias_instability", config.bias_instability_m, &ref.bias_instability_sf},
                {"rrw", config.rrw_m, &ref.rrw_sf}};
  std::string no_noise;  // checks whose reference has no noise component at their tau
  for (std::size_t ci = 0; ci < 3; ++ci) {
    const Check& c = checks[ci];
    // The EDF of the check's interval assumes the noise that dominates D^2 at this tau in the reference.
    const double tau = static_cast<double>(c.m) * tau0;
    const struct {
      model::Component comp;
      int alpha;
    } noises[] = {{model::Component::kWhiteAngle, stats::kAlphaWhiteAngle},
                  {model::Component::kArw, stats::kAlphaWhiteRate},
                  {model::Component::kBiasInstability, stats::kAlphaFlickerRate},
                  {model::Component::kRrw, stats::kAlphaRateRandomWalk}};
    double best = -1.0;
    check_alpha_[ci] = stats::kAlphaWhiteRate;
    for (const auto& nz : noises) {
      if (!reference.has(nz.comp)) continue;
      const model::SfValue cv = model::component_sf(nz.comp, reference.value[static_cast<std::size_t>(nz.comp)], 2, tau);
      if (cv.ok() && cv.value > best) {
        best = cv.value;
        check_alpha_[ci] = nz.alpha;
      }
    }
    const model::SfValue v = model::model_sf(reference, 2, static_cast<double>(c.m) * tau0);
    if (!v.ok())
      return std::string("reference model: D^2 at the ") + c.name + " tau (" + std::to_string(static_cast<double>(c.m) * tau0) +
             " s): " + model::to_string(v.status);
    *c.out = v.value;
    // A check against a reference without noise at its tau would never raise (an empty model {} passed).
    double noise = 0.0;
    for (const model::Component comp : {model::Component::kWhiteAngle, model::Component::kArw, model::Component::kGmAngle,
                                        model::Component::kGmRate, model::Component::kBiasInstability, model::Component::kRrw}) {
      if (!reference.has(comp)) continue;
      const model::SfValue cv = model::component_sf(comp, reference.value[static_cast<std::size_t>(comp)], 2, tau);
      if (cv.ok()) noise += cv.value;
    }
    if (!(noise > 0.0)) {
      if (!no_noise.empty()) no_noise += ", ";
      no_noise += c.name;
    }
  }
  if (!no_noise.empty())
    return "reference model: no noise at the tau of the " + no_noise +
           " check(s) (D^2 of white_angle, arw, gm_angle, gm_rate, bias_instability and rrw is 0 there), so they could never "
           "raise; the model needs at least arw.N (driftlab fit --json of a calibration recording gives it)";
  // Attribution parts (core/health/axis_monitor.hpp, attribute()): the white-rate and flicker components' D^2.
  auto part = [&](model::Component comp, std::uint32_t m) {
    if (!reference.has(comp)) return 0.0;
    const model::SfValue cv = model::component_sf(comp, reference.value[static_cast<std::size_t>(comp)], 2, static_cast<double>(m) * tau0);
    return cv.ok() ? cv.value : 0.0;
  };
  ref.arw_white_sf = part(model::Component::kArw, config.arw_m);
  ref.bias_instability_white_sf = part(model::Component::kArw, config.bias_instability_m);
  ref.bias_instability_flicker_sf = part(model::Component::kBiasInstability, config.bias_instability_m);
  ref.rrw_white_sf = part(model::Component::kArw, config.rrw_m);
  ref.rrw_flicker_sf = part(model::Component::kBiasInstability, config.rrw_m);
  ref.bias_rad_s = reference.has(model::Component::kBias) ? reference.get(model::Component::kBias) : 0.0;
  ref.ramp_rad_s2 = reference.has(model::Component::kRamp) ? reference.get(model::Component::kRamp) : 0.0;
  // The rules' references are the model's; a bias or ramp check of a model with rate random walk or flicker
  // still works because the interval comes from the data's own variance.
  ref.check_bias = true;
  ref.check_ramp = true;

  axes_.clear();
  for (unsigned i = 0; i < config.axes; ++i) {
    auto a = std::make_unique<Axis>();
    a->index = i;
    a->storage_bytes = sf::Estimator::state_bytes(ec);
    a->storage = static_cast<unsigned char*>(::operator new[](a->storage_bytes, std::align_val_t{sf::Estimator::kStorageAlign}));
    const sf::ConfigStatus st = a->est().init(ec, a->storage, a->storage_bytes);
    if (st != sf::ConfigStatus::kOk) return std::string("estimator init: ") + sf::to_string(st);
    a->monitor.configure(config.monitor, ref);
    a->batch = push_batch_;
    axes_.push_back(std::move(a));
  }

  // The report's frames in send order: model parameters (per axis), then per axis, window (live, cumulative),
  // order and tau the SF estimates. The values are filled at each snapshot.
  report_.clear();
  report_period_ns_ = reports ? period_ns(tc.period_s) : 0;
  ticked_ = false;
  report_active_ = false;
  if (reports) {
    for (unsigned ax = 0; ax < config.axes && tc.model_params; ++ax) {
      for (std::size_t c = 0; c < model::kComponentCount; ++c) {
        if (!reference.present[c]) continue;
        for (std::size_t k = 0; k < model::kComponents[c].param_count; ++k) {
          const double v = reference.value[c][k];
          if (!(std::fabs(v) <= static_cast<double>(FLT_MAX)))
            return std::string("reference model: ") + model::kComponents[c].name + "." + model::kComponents[c].params[k].name +
                   " = " + std::to_string(v) + " does not fit the binary32 model-parameter frame";
          Pending p;
          p.model = true;
          p.mp.axis = static_cast<std::uint8_t>(ax);
          p.mp.component = static_cast<std::uint8_t>(c);
          p.mp.param_index = static_cast<std::uint8_t>(k);
          // The daemon does not fit: its model is the reference it compares against (a driftlab fit or given
          // by hand), "fitted" unless the file says the parameter is poorly constrained.
          p.mp.state = quality != nullptr && quality->poorly_constrained[c][k] ? protocol::Level::kDegraded : protocol::Level::kNominal;
          p.mp.value = static_cast<float>(v);
          p.mp.source_address = config.monitor_address;
          report_.push_back(p);
        }
      }
    }
    for (unsigned ax = 0; ax < config.axes; ++ax) {
      for (int w = 0; w < 2; ++w) {
        const bool live = w == 0;
        if (live ? !tc.live : !tc.cumulative) continue;
        for (unsigned n = 1; n <= protocol::kMaxSfOrder; ++n) {
          if ((tc.order_mask & (1U << (n - 1U))) == 0U) continue;
          for (std::size_t level = 0; level < m_list_.size(); ++level) {
            Pending p;
            p.sf.axis = static_cast<std::uint8_t>(ax);
            p.sf.order = static_cast<std::uint8_t>(n);
            p.sf.window = live ? protocol::SfWindow::kLive : protocol::SfWindow::kCumulative;
            p.sf.tau_index = static_cast<std::uint8_t>(level);
            p.sf.state = protocol::Level::kNotAvailable;
            p.sf.source_address = config.monitor_address;
            report_.push_back(p);
          }
        }
      }
    }
    const double need = static_cast<double>(report_.size()) / tc.period_s;
    if (need > tc.max_frames_per_s) {
      char msg[256];
      std::snprintf(msg, sizeof(msg),
                    "[telemetry] max_frames_per_s: a report of %zu frames every %g s needs %.2f frames/s, above the cap of %g "
                    "(fewer orders, windows or axes, a smaller max_m, a longer period_s, or a higher cap)",
                    report_.size(), tc.period_s, need, tc.max_frames_per_s);
      return msg;
    }
    pacer_.configure(report_period_ns_, tc.max_frames_per_s, std::max(1.0, tc.max_frames_per_s * config.tick_period_s));
  }
  return "";
}

void Monitor::push_sample(Axis& a, std::int64_t counts, sf::SampleStatus status, bool saturated, std::int64_t now_ns) {
  if (status == sf::SampleStatus::kValid)
    a.take_valid(counts);
  else
    a.est().push(counts, status);
  ++a.samples;
  ++counters_.samples;
  if (saturated) ++counters_.saturated;
  if (a.monitor.on_sample(counts, saturated, now_ns)) evaluate(a);
}

void Monitor::on_frame(const protocol::CanFrame& frame, std::int64_t now_ns) {
  ++counters_.frames;
  if (!frame.extended) {
    ++counters_.foreign;
    return;
  }
  const protocol::J1939Id id = protocol::parse_j1939_id(frame.id);
  if (config_.sensor_address >= 0 && id.source_address != static_cast<std::uint8_t>(config_.sensor_address)) {
    ++counters_.foreign;
    return;
  }
  const protocol::MessageKind kind = protocol::identify(frame);
  if (config_.input == InputFormat::kNativeRate && kind == protocol::MessageKind::kNativeRate) {
    protocol::NativeSample s;
    const protocol::DecodeStatus ds = protocol::decode(frame, s);
    const std::uint8_t axis = ds == protocol::DecodeStatus::kOk ? s.axis : protocol::axis_of(frame);
    if (axis >= axes_.size()) {
      ++counters_.foreign;
      return;
    }
    Axis& a = *axes_[axis];
    if (ds != protocol::DecodeStatus::kOk) {
      ++counters_.rejected;
      a.monitor.on_lost(1);
      return;
    }
    on_native(a, s, now_ns);
    return;
  }
  if (config_.input == InputFormat::kAri && kind == protocol::MessageKind::kAri) {
    protocol::AngularRateInfo ari;
    if (protocol::decode(frame, ari) != protocol::DecodeStatus::kOk) {
      ++counters_.rejected;
      for (auto& a : axes_) a->monitor.on_lost(1);
      return;
    }
    for (auto& a : axes_) {
      const unsigned i = a->index;
      const bool ok = ari.rate_state[i] == protocol::AriRateState::kValid;
      const bool sat = ok && (ari.rate_counts[i] <= -protocol::kAriRateOffsetCounts || ari.rate_counts[i] >= 0xFAFF - protocol::kAriRateOffsetCounts);
      if (!ok) {
        ++counters_.invalid;
        a->est().push(0, sf::SampleStatus::kMissing);
        continue;
      }
      ++a->next_index;
      push_sample(*a, ari.rate_counts[i], sat ? sf::SampleStatus::kSaturated : sf::SampleStatus::kValid, sat, now_ns);
    }
    return;
  }
  if (kind == protocol::MessageKind::kNativeSensorInfo || kind == protocol::MessageKind::kHealth ||
      kind == protocol::MessageKind::kHeartbeat || kind == protocol::MessageKind::kSfTelemetry ||
      kind == protocol::MessageKind::kModelParam || kind == protocol::MessageKind::kUnknown) {
    ++counters_.foreign;
    return;
  }
  ++counters_.foreign;
}

namespace {
// Sequence distance of `s` ahead of `from`, modulo 2^24: 1 .. 2^23 - 1 ahead, 0 equal, >= 2^23 behind.
std::uint32_t ahead24(std::uint32_t s, std::uint32_t from) { return (s - from) & protocol::kSequenceMask; }

// What a frame says about its sample (value and status bits), compared when a sequence repeats.
std::uint32_t payload_of(const protocol::NativeSample& s) {
  return (static_cast<std::uint32_t>(s.rate_counts) & 0xFFFFFFU) | (s.saturated ? 1U << 24 : 0U) | (s.invalid ? 1U << 25 : 0U) |
         (s.initialising ? 1U << 26 : 0U);
}

bool value_usable(const protocol::NativeSample& s) { return !s.invalid && !s.initialising; }
}  // namespace

bool Monitor::beyond_full_scale(const protocol::NativeSample& s) const {
  return full_scale_counts_ > 0 && value_usable(s) && std::fabs(static_cast<double>(s.rate_counts)) > static_cast<double>(full_scale_counts_);
}

// A step of more than max_step_rad_s per sample between two usable values `samples` apart.
bool Monitor::steps_too_far(const protocol::NativeSample& from, const protocol::NativeSample& to, std::uint32_t samples) const {
  if (max_step_counts_ <= 0 || !value_usable(from) || !value_usable(to)) return false;
  const std::int64_t step = std::llabs(static_cast<std::int64_t>(to.rate_counts) - static_cast<std::int64_t>(from.rate_counts));
  return static_cast<double>(step) > static_cast<double>(max_step_counts_) * static_cast<double>(samples);
}

bool Monitor::conflicts(const Axis& a, const protocol::NativeSample& s) const {
  const Axis::Recent& r = a.recent[s.sequence % protocol::SequenceTracker::kWindow];
  return r.used && r.sequence == s.sequence && r.payload != payload_of(s);
}

void Monitor::integrity_fault(Axis& a, const protocol::NativeSample& s, const char* against) {
  ++counters_.integrity;
  a.monitor.on_integrity_fault();
  char line[200];
  std::snprintf(line, sizeof(line), "axis %u: conflicting frame dropped: sequence %u with value %d (status %u), unlike %s", a.index,
                s.sequence, static_cast<int>(s.rate_counts), static_cast<unsigned>(payload_of(s) >> 24), against);
  note(line);
}

void Monitor::implausible(Axis& a, const protocol::NativeSample& s, const char* why) {
  ++counters_.implausible;
  char line[200];
  std::snprintf(line, sizeof(line), "axis %u: implausible frame dropped: sequence %u, value %d counts (%s)", a.index, s.sequence,
                static_cast<int>(s.rate_counts), why);
  note(line);
}

// The newest sample's sequence: the stream's, or (resumed from a state file, no frame taken yet) the state's
// last one.
std::uint32_t Monitor::newest_sequence(const Axis& a) {
  return a.sequence.started() ? static_cast<std::uint32_t>(a.sequence.newest()) & protocol::kSequenceMask
                              : static_cast<std::uint32_t>(a.next_index - 1) & protocol::kSequenceMask;
}

void Monitor::note(const std::string& line) {
  if (log_.size() < kMaxLogLines)
    log_.push_back(line);
  else
    ++log_dropped_;
}

std::vector<std::string> Monitor::take_log() {
  std::vector<std::string> out;
  out.swap(log_);
  if (log_dropped_ > 0U) {
    out.push_back("... and " + std::to_string(log_dropped_) + " more input events (see the counters)");
    log_dropped_ = 0;
  }
  return out;
}

void Monitor::on_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns) {
  // Beyond full scale: never a sample, whatever else holds; a held frame waits for the next plausible one.
  if (beyond_full_scale(s)) {
    implausible(a, s, "beyond [sensor] full_scale_rad_s");
    return;
  }
  char line[200];
  if (a.held) {
    a.held = false;
    const std::uint32_t d = ahead24(s.sequence, a.held_sample.sequence);
    if (d >= 1U && d <= kConfirmSpan && !steps_too_far(a.held_sample, s, d)) {
      // Confirmed: the stream really continues from the held frame's sequence (and value).
      bool resync = false;
      if (!a.held_for_step) {
        const std::uint32_t newest = newest_sequence(a);
        const std::uint32_t jump = ahead24(a.held_sample.sequence, newest);
        resync = jump >= (1U << 23) || jump - 1U > kMaxGapSamples;
        if (resync) {
          ++counters_.resyncs;
          std::snprintf(line, sizeof(line), "axis %u: sequence resync: %u -> %u (%s %u, confirmed by %u); a break of %u samples",
                        a.index, newest, a.held_sample.sequence, jump >= (1U << 23) ? "back" : "ahead",
                        jump >= (1U << 23) ? protocol::kSequenceModulus - jump : jump, s.sequence, break_samples_);
          note(line);
          a.sequence.reset();
          for (Axis::Recent& r : a.recent) r.used = false;
          a.have_last = false;
          a.monitor.on_lost(1);
          for (std::uint32_t k = 0; k < break_samples_; ++k) a.est().push(0, sf::SampleStatus::kMissing);
        }
      }
      take_native(a, a.held_sample, a.held_ns, resync);
      take_native(a, s, now_ns, false);
      return;
    }
    if (d == 0U && payload_of(s) != payload_of(a.held_sample)) {
      // Two frames for one sample: the held one is dropped as the conflict, the next one judged on its own.
      integrity_fault(a, a.held_sample, "the next frame for it");
    } else if (a.held_for_step) {
      implausible(a, a.held_sample, "a step beyond [sensor] max_step_rad_s the next frame did not confirm");
    } else {
      ++counters_.outliers;
      a.monitor.on_lost(1);
      std::snprintf(line, sizeof(line), "axis %u: outlier frame dropped: sequence %u, newest %u, next %u", a.index,
                    a.held_sample.sequence, static_cast<unsigned>(newest_sequence(a)), s.sequence);
      note(line);
    }
  }
  // The newest sample so far: the stream's, or (resumed from a state file, no frame yet) the state's last one,
  // so that the first frame after a resume is judged like any other (taken at once, a forged first frame
  // would count its distance from the state as a gap of up to kMaxGapPush samples).
  const bool resumed = !a.sequence.started() && a.next_index > 0;
  if (a.sequence.started() || resumed) {
    const std::uint32_t d = ahead24(s.sequence, newest_sequence(a));
    const bool far_ahead = d < (1U << 23) && d > kConfirmSpan;
    const bool far_behind = d >= (1U << 23) && protocol::kSequenceModulus - d >= protocol::SequenceTracker::kWindow;
    if (far_ahead || far_behind) {
      a.held = true;
      a.held_for_step = false;
      a.held_sample = s;
      a.held_ns = now_ns;
      return;
    }
  }
  if (conflicts(a, s)) {
    integrity_fault(a, s, "the frame taken for it");
    return;
  }
  if (a.have_last) {
    const std::uint32_t d = ahead24(s.sequence, a.last.sequence);
    if (d >= 1U && d < (1U << 23) && steps_too_far(a.last, s, d)) {
      a.held = true;
      a.held_for_step = true;
      a.held_sample = s;
      a.held_ns = now_ns;
      return;
    }
  }
  take_native(a, s, now_ns, false);
}

void Monitor::take_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns, bool resync) {
  const protocol::SequenceResult r = a.sequence.push(s.sequence);
  switch (r.event) {
    case protocol::SequenceEvent::kFirst:
      if (a.next_index >= 0 && !resync) {
        // Resumed from a persisted state: the sample index continues modulo 2^24.
        const std::int64_t d = protocol::wrap_delta24(static_cast<std::uint32_t>(r.index), static_cast<std::uint32_t>(a.next_index & 0xFFFFFF));
        if (d > 0) {
          ++counters_.gaps;
          counters_.missing += static_cast<std::uint64_t>(d);
          a.monitor.on_lost(static_cast<std::uint64_t>(d));
          const std::uint64_t push = std::min<std::uint64_t>(static_cast<std::uint64_t>(d), kMaxGapPush);
          for (std::uint64_t k = 0; k < push; ++k) a.est().push(0, sf::SampleStatus::kMissing);
        }
      }
      break;
    case protocol::SequenceEvent::kNext: break;
    case protocol::SequenceEvent::kGap: {
      // At most kMaxGapSamples: on_native() holds a longer jump and turns it into a resync.
      ++counters_.gaps;
      counters_.missing += r.missing;
      a.monitor.on_lost(r.missing);
      for (std::uint32_t k = 0; k < r.missing; ++k) a.est().push(0, sf::SampleStatus::kMissing);
      break;
    }
    case protocol::SequenceEvent::kDuplicate: ++counters_.duplicates; return;
    case protocol::SequenceEvent::kLate:
    case protocol::SequenceEvent::kStale: ++counters_.late; return;
  }
  a.next_index = r.index + 1;
  Axis::Recent& recent = a.recent[s.sequence % protocol::SequenceTracker::kWindow];
  recent.sequence = s.sequence;
  recent.payload = payload_of(s);
  recent.used = true;
  if (s.invalid || s.initialising) {
    ++counters_.invalid;
    a.est().push(0, sf::SampleStatus::kMissing);
    return;
  }
  a.last = s;
  a.have_last = true;
  push_sample(a, s.rate_counts, s.saturated ? sf::SampleStatus::kSaturated : sf::SampleStatus::kValid, s.saturated, now_ns);
}

void Monitor::set_push_batch(std::size_t samples) {
  push_batch_ = std::min(samples, kPushBatchMax);
  for (auto& a : axes_) {
    a->flush();
    a->batch = push_batch_;
  }
}

void Monitor::reset_estimates() {
  for (auto& a : axes_) a->est().reset();
}

void Monitor::on_socket_drops(std::uint64_t n) {
  counters_.socket_drops += n;
  // Native frames show drops as sequence gaps already; ARI has no sequence, so the socket count is all we have.
  if (config_.input == InputFormat::kAri)
    for (auto& a : axes_) a->monitor.on_lost(n);
}

sf::Scale Monitor::scale() const {
  const double tau0 = 1.0 / config_.rate_hz;
  const double lsb = config_.input == InputFormat::kAri ? protocol::kAriRateLsbDegS * M_PI / 180.0 : config_.rate_lsb_rad_s;
  return sf::Scale{tau0, lsb * tau0};
}

void Monitor::evaluate(Axis& a) {
  const sf::Scale scale = this->scale();
  auto level_of = [](std::uint32_t m) { return static_cast<std::size_t>(log2_u32(m)); };
  auto sf_check = [&](std::uint32_t m, int alpha) {
    const sf::RawEstimate raw = a.est().live(level_of(m), 2);
    const sf::Readout r = sf::read(raw, scale);
    if (!r.valid) return health::Interval{};
    return sf_interval(r.sf, r.count, 2, m, raw.decimation, alpha, config_.confidence);
  };
  health::ModelObservation obs;
  obs.arw_sf = sf_check(config_.arw_m, check_alpha_[0]);
  obs.bias_instability_sf = sf_check(config_.bias_instability_m, check_alpha_[1]);
  obs.rrw_sf = sf_check(config_.rrw_m, check_alpha_[2]);
  {
    // Eq. 8 deterministic term: a rate ramp a2 makes E[d^2 Phi] = a2 tau^2.
    const sf::Readout r = sf::read(a.est().live(level_of(config_.ramp_m), 2), scale);
    if (r.valid) {
      const double tau2 = r.tau_s * r.tau_s;
      health::Interval ci = mean_interval(r.mean, r.var, r.count, 2, config_.ramp_m, config_.confidence);
      obs.ramp_rad_s2 = health::Interval{ci.value / tau2, ci.lo / tau2, ci.hi / tau2, ci.valid};
    }
  }
  {
    // E[d^1 Phi] = a1 tau (plus the ramp's a2 t tau, which the ramp check sees).
    const sf::Readout r = sf::read(a.est().live(level_of(config_.bias_m), 1), scale);
    if (r.valid) {
      health::Interval ci = mean_interval(r.mean, r.var, r.count, 1, config_.bias_m, config_.confidence);
      obs.bias_rad_s = health::Interval{ci.value / r.tau_s, ci.lo / r.tau_s, ci.hi / r.tau_s, ci.valid};
    }
  }
  {
    // Level shifts (core/health/level_shift.hpp): this block's increments at the two long-tau checks.
    const std::uint32_t ms[2] = {config_.bias_instability_m, config_.rrw_m};
    health::LevelShiftInput* in[2] = {&obs.bias_instability_shift, &obs.rrw_shift};
    const double lsb2 = scale.angle_lsb * scale.angle_lsb;
    for (std::size_t k = 0; k < 2; ++k) {
      const sf::RawEstimate cum = a.est().cumulative(level_of(ms[k]), 2);
      const sf::RawEstimate live = a.est().live(level_of(ms[k]), 2);
      const sf::RawEstimate& prev = a.shift_prev[k];
      if (a.shift_prev_valid && cum.count >= prev.count && !cum.overflowed && !live.overflowed) {
        wide::U128 block = cum.sumsq;
        (void)wide::sub(block, prev.sumsq);
        in[k]->valid = true;
        in[k]->block_sumsq = wide::to_double(block) * lsb2;
        in[k]->block_count = cum.count - prev.count;
        in[k]->live_sumsq = wide::to_double(live.sumsq) * lsb2;
        in[k]->live_count = live.count;
        in[k]->span_samples = 2U * ms[k];
      }
      a.shift_prev[k] = cum;
    }
    a.shift_prev_valid = true;
  }
  a.last_obs = obs;
  ++counters_.evaluations;
  if (a.monitor.evaluate_block(obs)) a.dirty = true;
}

void Monitor::publish(Axis& a) {
  protocol::HealthFlags h;
  h.axis = static_cast<std::uint8_t>(a.index);
  const health::AxisFlags f = a.monitor.flags();
  for (std::size_t i = 0; i < health::kFlagCount && i < protocol::kHealthCheckCount; ++i)
    h.check[i] = static_cast<protocol::Level>(f.level[i]);
  h.overall = static_cast<protocol::Level>(f.overall());
  h.sample_index = static_cast<std::uint32_t>(std::max<std::int64_t>(a.next_index - 1, 0) & 0xFFFFFF);
  h.counter = a.counter;
  h.source_address = config_.monitor_address;
  protocol::CanFrame out;
  if (protocol::encode(h, out) != protocol::EncodeStatus::kOk) return;
  a.counter = protocol::next_counter(a.counter);
  ++counters_.health_frames;
  if (send_) send_(out);
}

void Monitor::tick(std::int64_t now_ns) {
  const health::Level bus = bus_.verdict();
  const bool periodic = publish_grid_.due(now_ns);
  for (auto& ap : axes_) {
    Axis& a = *ap;
    if (a.monitor.tick(now_ns, bus)) a.dirty = true;
    if (a.dirty || periodic) {
      publish(a);
      a.dirty = false;
    }
  }
  // After the health frames, so that they leave first in every tick.
  telemetry_tick(now_ns);
}

protocol::MonitorMode Monitor::mode() const {
  if (counters_.samples == 0U) return protocol::MonitorMode::kStarting;
  health::Level data = health::Level::kNominal;
  bool warm = true;
  for (const auto& a : axes_) {
    const health::AxisFlags f = a->monitor.flags();
    for (std::size_t i = health::kFirstDataFlag; i < health::kFlagCount; ++i) data = health::worse(data, f.level[i]);
    if (a->est().counters().points < config_.live_window_points) warm = false;
  }
  if (data == health::Level::kFault) return protocol::MonitorMode::kFault;
  if (data == health::Level::kDegraded) return protocol::MonitorMode::kDegradedInput;
  return warm ? protocol::MonitorMode::kMonitoring : protocol::MonitorMode::kWarmingUp;
}

void Monitor::send_heartbeat(std::int64_t now_ns) {
  protocol::Heartbeat hb;
  const std::int64_t up_s = (now_ns - first_tick_ns_) / 1'000'000'000;
  hb.uptime_s = static_cast<std::uint32_t>(std::min<std::int64_t>(std::max<std::int64_t>(up_s, 0), 0xFFFFFFFFLL));
  hb.mode = mode();
  health::Level worst = health::Level::kNominal;
  for (const auto& a : axes_) worst = health::worse(worst, a->monitor.flags().overall());
  hb.overall = static_cast<protocol::Level>(worst);
  hb.counter = hb_counter_;
  hb.source_address = config_.monitor_address;
  protocol::CanFrame out;
  if (protocol::encode(hb, out) != protocol::EncodeStatus::kOk) return;
  hb_counter_ = protocol::next_counter(hb_counter_);
  ++counters_.heartbeats;
  if (send_) send_(out);
}

void Monitor::snapshot_report() {
  const sf::Scale sc = scale();
  for (Pending& p : report_) {
    if (p.model) continue;
    Axis& a = *axes_[p.sf.axis];
    const sf::RawEstimate raw = p.sf.window == protocol::SfWindow::kLive ? a.est().live(p.sf.tau_index, p.sf.order)
                                                                         : a.est().cumulative(p.sf.tau_index, p.sf.order);
    const sf::Readout r = sf::read(raw, sc);
    p.sf.value_rad2 = 0.0f;
    if (raw.count == 0U) {
      p.sf.state = protocol::Level::kNotAvailable;
      continue;
    }
    // Eq. 5 from the exact sums; binary32 on the bus (a value beyond its range is saturated and flagged).
    if (!(r.sf <= static_cast<double>(FLT_MAX))) {
      p.sf.value_rad2 = FLT_MAX;
      p.sf.state = protocol::Level::kFault;
      continue;
    }
    p.sf.value_rad2 = static_cast<float>(r.sf);
    const double independent = static_cast<double>(raw.count) * static_cast<double>(raw.decimation) /
                               (static_cast<double>(raw.order) * static_cast<double>(raw.m));
    if (raw.overflowed)
      p.sf.state = protocol::Level::kFault;
    else if (independent < kMinIndependentTerms)
      p.sf.state = protocol::Level::kDegraded;
    else
      p.sf.state = protocol::Level::kNominal;
  }
}

void Monitor::send_report_frame(std::size_t i) {
  Pending& p = report_[i];
  protocol::CanFrame out;
  if (p.model) {
    p.mp.counter = mp_counter_;
    if (protocol::encode(p.mp, out) != protocol::EncodeStatus::kOk) return;
    mp_counter_ = protocol::next_counter(mp_counter_);
    ++counters_.model_frames;
  } else {
    p.sf.counter = sf_counter_;
    if (protocol::encode(p.sf, out) != protocol::EncodeStatus::kOk) return;
    sf_counter_ = protocol::next_counter(sf_counter_);
    ++counters_.sf_frames;
  }
  if (send_) send_(out);
}

void Monitor::telemetry_tick(std::int64_t now_ns) {
  if (!ticked_) {
    ticked_ = true;
    first_tick_ns_ = now_ns;
    next_heartbeat_ns_ = now_ns;
    next_report_ns_ = now_ns + report_period_ns_;
  }
  if (now_ns >= next_heartbeat_ns_) {
    send_heartbeat(now_ns);
    // On schedule: exactly 1 Hz on average. A whole period late (a stalled loop): restart the schedule.
    next_heartbeat_ns_ += kHeartbeatPeriodNs;
    if (now_ns >= next_heartbeat_ns_) next_heartbeat_ns_ = now_ns + kHeartbeatPeriodNs;
  }
  if (report_period_ns_ <= 0 || report_.empty()) return;
  // First what is due of the running report, so that a report ending at its period's end (its last frames
  // are due in the last tick) lets the next one start in the same tick, on time.
  if (report_active_) {
    const std::size_t first = pacer_.sent();
    const std::size_t n = pacer_.take(now_ns);
    for (std::size_t k = 0; k < n; ++k) send_report_frame(first + k);
    if (pacer_.done()) report_active_ = false;
  }
  if (!report_active_ && now_ns >= next_report_ns_) {
    snapshot_report();
    pacer_.start(now_ns, report_.size());
    report_active_ = true;
    ++counters_.reports;
    // Late when the previous report (or a stalled loop) kept this one from starting within two ticks of its time.
    if (static_cast<double>(now_ns - next_report_ns_) > 2.0 * config_.tick_period_s * 1e9) ++counters_.late_reports;
    next_report_ns_ += report_period_ns_;
    if (next_report_ns_ <= now_ns) next_report_ns_ = now_ns + report_period_ns_;
    const std::size_t n = pacer_.take(now_ns);
    for (std::size_t k = 0; k < n; ++k) send_report_frame(k);
    if (pacer_.done()) report_active_ = false;
  }
}

bool Monitor::healthy() const {
  for (const auto& a : axes_)
    if (a->monitor.flags().overall() != health::Level::kNominal) return false;
  return true;
}

health::AxisFlags Monitor::flags(unsigned axis) const { return axes_.at(axis)->monitor.flags(); }
unsigned Monitor::held_frames() const {
  unsigned n = 0;
  for (const auto& a : axes_) n += a->held ? 1U : 0U;
  return n;
}
std::uint64_t Monitor::axis_samples(unsigned axis) const { return axes_.at(axis)->samples; }
std::int64_t Monitor::axis_next_index(unsigned axis) const { return axes_.at(axis)->next_index; }
const health::Reference& Monitor::reference(unsigned axis) const { return axes_.at(axis)->monitor.reference(); }
const health::ModelObservation& Monitor::last_observation(unsigned axis) const { return axes_.at(axis)->last_obs; }
const health::AttributedReference& Monitor::attributed(unsigned axis) const { return axes_.at(axis)->monitor.attributed(); }

std::vector<AxisState> Monitor::export_state() const {
  std::vector<AxisState> out;
  for (const auto& a : axes_) {
    AxisState s;
    s.axis = a->index;
    s.next_index = a->next_index;
    s.samples = a->samples;
    s.estimator.resize(a->est().used_bytes());
    const std::size_t n = a->est().export_state(s.estimator.data(), s.estimator.size());
    s.estimator.resize(n);
    out.push_back(std::move(s));
  }
  return out;
}

std::string Monitor::import_state(const std::vector<AxisState>& state) {
  if (state.size() != axes_.size())
    return "state has " + std::to_string(state.size()) + " axes, the configuration " + std::to_string(axes_.size());
  for (std::size_t i = 0; i < state.size(); ++i)
    if (state[i].axis != i) return "state section " + std::to_string(i) + " is for axis " + std::to_string(state[i].axis);
  // Take all or nothing: keep every axis's current bytes, put them back if any axis refuses its state.
  std::vector<std::vector<unsigned char>> backup(axes_.size());
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    backup[i].resize(axes_[i]->est().used_bytes());
    backup[i].resize(axes_[i]->est().export_state(backup[i].data(), backup[i].size()));
  }
  for (std::size_t i = 0; i < state.size(); ++i) {
    // Checked field by field (sf::Estimator::check_state) before anything is taken.
    const sf::StateStatus st = axes_[i]->est().check_state(state[i].estimator.data(), state[i].estimator.size());
    if (st != sf::StateStatus::kOk || !axes_[i]->est().import_state(state[i].estimator.data(), state[i].estimator.size())) {
      for (std::size_t k = 0; k < i; ++k) (void)axes_[k]->est().import_state(backup[k].data(), backup[k].size());
      return "estimator state of axis " + std::to_string(i) + ": " + sf::to_string(st);
    }
  }
  for (std::size_t i = 0; i < state.size(); ++i) {
    axes_[i]->next_index = state[i].next_index;
    axes_[i]->samples = state[i].samples;
    axes_[i]->shift_prev_valid = false;  // the imported cumulative sums are no block's
  }
  return "";
}

std::string Monitor::status_text() const {
  std::string s;
  char line[768];
  std::snprintf(line, sizeof(line),
                "frames=%llu samples=%llu gaps=%llu missing=%llu duplicates=%llu late=%llu outliers=%llu resyncs=%llu implausible=%llu integrity=%llu rejected=%llu invalid=%llu "
                "saturated=%llu socket_drops=%llu health_frames=%llu evaluations=%llu heartbeats=%llu sf_frames=%llu "
                "model_frames=%llu reports=%llu late_reports=%llu bus=%s\n",
                static_cast<unsigned long long>(counters_.frames), static_cast<unsigned long long>(counters_.samples),
                static_cast<unsigned long long>(counters_.gaps), static_cast<unsigned long long>(counters_.missing),
                static_cast<unsigned long long>(counters_.duplicates), static_cast<unsigned long long>(counters_.late),
                static_cast<unsigned long long>(counters_.outliers), static_cast<unsigned long long>(counters_.resyncs),
                static_cast<unsigned long long>(counters_.implausible), static_cast<unsigned long long>(counters_.integrity),
                static_cast<unsigned long long>(counters_.rejected), static_cast<unsigned long long>(counters_.invalid),
                static_cast<unsigned long long>(counters_.saturated), static_cast<unsigned long long>(counters_.socket_drops),
                static_cast<unsigned long long>(counters_.health_frames), static_cast<unsigned long long>(counters_.evaluations),
                static_cast<unsigned long long>(counters_.heartbeats), static_cast<unsigned long long>(counters_.sf_frames),
                static_cast<unsigned long long>(counters_.model_frames), static_cast<unsigned long long>(counters_.reports),
                static_cast<unsigned long long>(counters_.late_reports), health::name(bus_.verdict()));
  s += line;
  for (const auto& a : axes_) {
    std::snprintf(line, sizeof(line), "axis=%u samples=%llu next_index=%lld estimator_samples=%llu", a->index,
                  static_cast<unsigned long long>(a->samples), static_cast<long long>(a->next_index),
                  static_cast<unsigned long long>(a->est().counters().samples));
    s += line;
    const health::AxisFlags f = a->monitor.flags();
    for (std::size_t i = 0; i < health::kFlagCount; ++i) {
      s += ' ';
      s += health::kFlagNames[i];
      s += '=';
      s += health::name(f.level[i]);
    }
    const health::ModelObservation& o = a->last_obs;
    const health::Reference& r = a->monitor.reference();
    std::snprintf(line, sizeof(line),
                  " arw_sf=%.4g[%.4g,%.4g]/ref %.4g rad^2 bi_sf=%.4g/ref %.4g rad^2 rrw_sf=%.4g/ref %.4g rad^2 ramp=%.4g[%.4g,%.4g] rad/s^2 "
                  "bias=%.4g[%.4g,%.4g]/ref %.4g rad/s\n",
                  o.arw_sf.value, o.arw_sf.lo, o.arw_sf.hi, r.arw_sf, o.bias_instability_sf.value, r.bias_instability_sf,
                  o.rrw_sf.value, r.rrw_sf, o.ramp_rad_s2.value, o.ramp_rad_s2.lo, o.ramp_rad_s2.hi, o.bias_rad_s.value,
                  o.bias_rad_s.lo, o.bias_rad_s.hi, r.bias_rad_s);
    s += line;
  }
  return s;
}

}  // namespace driftwatch::firmware
