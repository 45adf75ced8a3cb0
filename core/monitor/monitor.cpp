#include "monitor/monitor.hpp"

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <new>

#include "math_constants.hpp"
#include "model/structure_function.hpp"
#include "monitor/period.hpp"
#include "protocol/ari.hpp"
#include "protocol/bits.hpp"
#include "protocol/counter.hpp"
#include "protocol/health.hpp"
#include "protocol/j1939_id.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "protocol/telemetry.hpp"
#include "sf/readout.hpp"
#include "stats/edf.hpp"
#include "stats/interval.hpp"
#include "stats/noise_alpha.hpp"

// The per-frame path (on_frame -> on_native -> take_native -> push_sample) is one function for the compiler:
// as calls, their register saves and restores cost more than the common frame's own work. What the common frame
// only sometimes needs is kept out of it (DRIFTWATCH_OFF_FRAME_PATH), reached by tail calls, so that the common
// frame saves no registers.
#if defined(__GNUC__)
#define DRIFTWATCH_FRAME_PATH __attribute__((always_inline)) inline
#define DRIFTWATCH_OFF_FRAME_PATH __attribute__((noinline))
#else
#define DRIFTWATCH_FRAME_PATH inline
#define DRIFTWATCH_OFF_FRAME_PATH
#endif

namespace driftwatch::monitor {
namespace {

double effective_count(std::uint64_t count, unsigned order, std::uint32_t m) {
  return static_cast<double>(count) / (static_cast<double>(order) * static_cast<double>(m));
}

std::uint8_t log2_u32(std::uint32_t m) {
  std::uint8_t k = 0;
  while ((m >> k) > 1U) ++k;
  return k;
}

// The highest order the estimator keeps: the health checks need D^1 and D^2; the telemetry may ask for higher
// orders (a different estimator configuration: a persisted state of the other one is refused at import, never
// misread).
unsigned max_order_of(const Config& config) {
  unsigned max_order = 2;
  if (config.telemetry.period_s > 0.0)
    for (unsigned n = 1; n <= protocol::kMaxSfOrder; ++n)
      if ((config.telemetry.order_mask & (1U << (n - 1U))) != 0U) max_order = n > max_order ? n : max_order;
  return max_order;
}

// The octave ladder 1, 2, 4, .. max_m into `m` (capacity 32); returns the level count.
std::size_t ladder(std::uint32_t max_m, std::uint32_t* m) {
  std::size_t n = 0;
  for (std::uint64_t v = 1; v <= max_m && n < 32U; v *= 2U) m[n++] = static_cast<std::uint32_t>(v);
  return n;
}

sf::Config estimator_config(const Config& config, const std::uint32_t* m, std::size_t levels) {
  sf::Config ec;
  ec.kind = sf::InputKind::kRateCounts;
  ec.max_order = max_order_of(config);
  ec.m_list = m;
  ec.m_count = levels;
  ec.overlap_p = config.overlap_p;
  ec.live_window_points = config.live_window_points;
  return ec;
}

constexpr std::size_t round_up(std::size_t n, std::size_t a) { return (n + a - 1U) / a * a; }

}  // namespace

std::size_t Monitor::report_frame_count(const Config& config, const model::Params& reference) {
  const TelemetryConfig& tc = config.telemetry;
  if (!(tc.period_s > 0.0) || config.axes == 0U || config.axes > kMaxAxes) return 0;
  std::size_t params = 0;
  if (tc.model_params)
    for (std::size_t c = 0; c < model::kComponentCount; ++c)
      if (reference.present[c]) params += model::kComponents[c].param_count;
  std::uint32_t m[32];
  const std::size_t levels = ladder(config.max_m, m);
  std::size_t orders = 0;
  for (unsigned n = 1; n <= protocol::kMaxSfOrder; ++n)
    if ((tc.order_mask & (1U << (n - 1U))) != 0U) ++orders;
  const std::size_t windows = (tc.live ? 1U : 0U) + (tc.cumulative ? 1U : 0U);
  return config.axes * (params + windows * orders * levels);
}

std::size_t Monitor::storage_bytes(const Config& config, const model::Params& reference) {
  if (config.axes == 0U || config.axes > kMaxAxes) return 0;
  std::uint32_t m[32];
  const sf::Config ec = estimator_config(config, m, ladder(config.max_m, m));
  if (sf::Estimator::validate(ec) != sf::ConfigStatus::kOk) return 0;
  return config.axes * round_up(sf::Estimator::state_bytes(ec), kStorageAlign) +
         report_frame_count(config, reference) * sizeof(ReportFrame);
}

InitResult Monitor::init(const Config& config, const model::Params& reference, const ReferenceQuality* quality, void* storage,
                         std::size_t storage_size, FrameSink sink, void* sink_context) {
  InitResult res;
  auto fail = [&res](InitStatus s) {
    res.status = s;
    return res;
  };
  if (init_called_) return fail(InitStatus::kAlreadyInitialised);
  init_called_ = true;
  config_ = config;
  sink_ = sink;
  sink_context_ = sink_context;
  axis_count_ = 0;
  report_size_ = 0;
  if (config.axes == 0U || config.axes > kMaxAxes) {
    res.value = config.axes;
    return fail(InitStatus::kAxes);
  }
  publish_period_ns_ = period_ns(config.publish_period_s);
  if (publish_period_ns_ < 0) {
    res.value = config.publish_period_s;
    return fail(InitStatus::kPublishPeriod);
  }
  if (period_ns(config.telemetry.period_s) < 0) {
    res.value = config.telemetry.period_s;
    return fail(InitStatus::kTelemetryPeriod);
  }
  if (period_ns(config.tick_period_s) <= 0) {
    res.value = config.tick_period_s;
    return fail(InitStatus::kTickPeriod);
  }
  publish_grid_.configure(publish_period_ns_, period_ns(config.tick_period_s));
  m_count_ = ladder(config.max_m, m_list_);
  const TelemetryConfig& tc = config.telemetry;
  const bool reports = tc.period_s > 0.0;
  const sf::Config ec = estimator_config(config, m_list_, m_count_);
  const unsigned max_order = ec.max_order;
  res.estimator = sf::Estimator::validate(ec);
  if (res.estimator != sf::ConfigStatus::kOk) return fail(InitStatus::kEstimatorConfig);
  // The longest increment spans max_order * max_m samples: that many missing samples end every increment.
  break_samples_ = max_order * config.max_m;
  // In counts of the native frame (a bound beyond the int24 field is no bound).
  auto counts_of = [&](double rad_s) {
    const double c = rad_s / config.rate_lsb_rad_s;
    return rad_s > 0.0 && c < static_cast<double>(protocol::kSequenceModulus) ? static_cast<std::int64_t>(std::floor(c)) : 0;
  };
  full_scale_counts_ = counts_of(config.full_scale_rad_s);
  max_step_counts_ = counts_of(config.max_step_rad_s);
  full_scale_span_ = full_scale_counts_ > 0 ? 2U * static_cast<std::uint64_t>(full_scale_counts_) : ~std::uint64_t{0};
  max_step_span_ = max_step_counts_ > 0 ? 2U * static_cast<std::uint64_t>(max_step_counts_) : ~std::uint64_t{0};
  // The common frame's identifier (on_frame()): bits 10..25 of PGN 0xFF10..0xFF13 (bits 8, 9 the axis), nothing
  // above bit 28, and the sensor's source address when one is configured; priority free. Native input only.
  // Otherwise the pattern is all ones, whose axis field (3) is never one of ours.
  const bool own_address = config.sensor_address >= 0;
  fast_id_ = config.input == InputFormat::kNativeRate
                 ? (protocol::kPgnNativeRate << 8) | (own_address ? static_cast<std::uint32_t>(config.sensor_address) & 0xFFU : 0U)
                 : 0xFFFFFFFFU;
  fast_id_mask_ = config.input == InputFormat::kNativeRate ? 0xE3FFFC00U | (own_address ? 0xFFU : 0U) : 0xFFFFFFFFU;
  event_count_ = 0;
  events_dropped_ = 0;

  const double tau0 = 1.0 / config.rate_hz;
  health::Reference ref;
  struct Check {
    const char* name;
    std::uint32_t m;
    double* out;
  } checks[] = {{"arw", config.arw_m, &ref.arw_sf},
                {"bias_instability", config.bias_instability_m, &ref.bias_instability_sf},
                {"rrw", config.rrw_m, &ref.rrw_sf}};
  unsigned no_noise = 0;  // checks whose reference has no noise component at their tau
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
    if (!v.ok()) {
      res.check = c.name;
      res.tau_s = static_cast<double>(c.m) * tau0;
      res.model_status = v.status;
      return fail(InitStatus::kReferenceSf);
    }
    *c.out = v.value;
    // A check against a reference without noise at its tau would never raise (an empty model {} passed).
    double noise = 0.0;
    for (const model::Component comp : {model::Component::kWhiteAngle, model::Component::kArw, model::Component::kGmAngle,
                                        model::Component::kGmRate, model::Component::kBiasInstability, model::Component::kRrw}) {
      if (!reference.has(comp)) continue;
      const model::SfValue cv = model::component_sf(comp, reference.value[static_cast<std::size_t>(comp)], 2, tau);
      if (cv.ok()) noise += cv.value;
    }
    if (!(noise > 0.0)) no_noise |= 1U << ci;
  }
  if (no_noise != 0U) {
    res.no_noise_mask = no_noise;
    return fail(InitStatus::kNoNoise);
  }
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

  // Report frames whose values cannot be sent are refused before any storage is taken.
  if (reports && tc.model_params) {
    for (std::size_t c = 0; c < model::kComponentCount; ++c) {
      if (!reference.present[c]) continue;
      for (std::size_t k = 0; k < model::kComponents[c].param_count; ++k) {
        const double v = reference.value[c][k];
        if (!(std::fabs(v) <= static_cast<double>(FLT_MAX))) {
          res.component = c;
          res.param = k;
          res.value = v;
          return fail(InitStatus::kModelParamRange);
        }
      }
    }
  }
  const std::size_t frames = report_frame_count(config, reference);
  if (reports) {
    const double need = static_cast<double>(frames) / tc.period_s;
    if (need > tc.max_frames_per_s) {
      res.report_frames = frames;
      res.value = need;
      return fail(InitStatus::kTelemetryRate);
    }
  }

  // The caller's storage: the estimators' states, then the report frames.
  const std::size_t per_axis = round_up(sf::Estimator::state_bytes(ec), kStorageAlign);
  const std::size_t need = storage_bytes(config, reference);
  if (storage == nullptr || storage_size < need || reinterpret_cast<std::uintptr_t>(storage) % kStorageAlign != 0U) {
    res.report_frames = need;
    return fail(InitStatus::kStorage);
  }
  auto* bytes = static_cast<unsigned char*>(storage);
  for (unsigned i = 0; i < config.axes; ++i) {
    Axis& a = axes_[i];
    a.index = i;
    res.estimator = a.est().init(ec, bytes + i * per_axis, per_axis);
    if (res.estimator != sf::ConfigStatus::kOk) return fail(InitStatus::kEstimatorInit);
    a.monitor.configure(config.monitor, ref);
    a.until_block = a.monitor.samples_to_block_end();
    a.batch = push_batch_;
  }
  axis_count_ = config.axes;
  counters_ = Counters{};
  for (stats::ChiQuantiles& q : check_quantiles_) q.fast = true;

  // The report's frames in send order: model parameters (per axis), then per axis, window (live, cumulative),
  // order and tau the SF estimates. The values are filled at each snapshot.
  // One placement new per frame: the array form may ask for an unspecified overhead beyond
  // frames * sizeof(ReportFrame), which storage_bytes() does not count.
  static_assert(kStorageAlign % alignof(ReportFrame) == 0U, "the frames follow the estimators' aligned states");
  auto* const report_at = reinterpret_cast<ReportFrame*>(bytes + config.axes * per_axis);
  for (std::size_t k = 0; k < frames; ++k) new (report_at + k) ReportFrame{};
  report_ = frames > 0U ? report_at : nullptr;
  report_period_ns_ = reports ? period_ns(tc.period_s) : 0;
  ticked_ = false;
  report_active_ = false;
  if (reports) {
    std::size_t n = 0;
    for (unsigned ax = 0; ax < config.axes && tc.model_params; ++ax) {
      for (std::size_t c = 0; c < model::kComponentCount; ++c) {
        if (!reference.present[c]) continue;
        for (std::size_t k = 0; k < model::kComponents[c].param_count; ++k) {
          ReportFrame& p = report_[n++];
          p.model = true;
          p.mp.axis = static_cast<std::uint8_t>(ax);
          p.mp.component = static_cast<std::uint8_t>(c);
          p.mp.param_index = static_cast<std::uint8_t>(k);
          // The monitor does not fit: its model is the reference it compares against (a driftlab fit or given
          // by hand), "fitted" unless the file says the parameter is poorly constrained.
          p.mp.state = quality != nullptr && quality->poorly_constrained[c][k] ? protocol::Level::kDegraded : protocol::Level::kNominal;
          p.mp.value = static_cast<float>(reference.value[c][k]);
          p.mp.source_address = config.monitor_address;
        }
      }
    }
    for (unsigned ax = 0; ax < config.axes; ++ax) {
      for (int w = 0; w < 2; ++w) {
        const bool live = w == 0;
        if (live ? !tc.live : !tc.cumulative) continue;
        for (unsigned order = 1; order <= protocol::kMaxSfOrder; ++order) {
          if ((tc.order_mask & (1U << (order - 1U))) == 0U) continue;
          for (std::size_t level = 0; level < m_count_; ++level) {
            ReportFrame& p = report_[n++];
            p.sf.axis = static_cast<std::uint8_t>(ax);
            p.sf.order = static_cast<std::uint8_t>(order);
            p.sf.window = live ? protocol::SfWindow::kLive : protocol::SfWindow::kCumulative;
            p.sf.tau_index = static_cast<std::uint8_t>(level);
            p.sf.state = protocol::Level::kNotAvailable;
            p.sf.source_address = config.monitor_address;
          }
        }
      }
    }
    report_size_ = n;
    pacer_.configure(report_period_ns_, tc.max_frames_per_s, tc.max_frames_per_s * config.tick_period_s > 1.0 ? tc.max_frames_per_s * config.tick_period_s : 1.0);
  }
  return res;
}

DRIFTWATCH_FRAME_PATH void Monitor::push_sample(Axis& a, std::int64_t counts, sf::SampleStatus status, bool saturated, std::int64_t now_ns) {
  if (status == sf::SampleStatus::kValid)
    a.take_valid(counts);
  else
    a.est().push(counts, status);
  ++a.samples;
  ++counters_.samples;
  if (saturated) ++counters_.saturated;
  flush_health(a);
  const bool block_done = a.monitor.on_sample(counts, saturated, now_ns);
  a.until_block = a.monitor.samples_to_block_end();
  if (block_done) evaluate(a);
}

// The common frame first, read by a lean decode (the identifier against one pattern, the CRC, the three fields
// from one 64-bit load), taken by take_next() when takes_next() says the policy would; every other frame (also
// one that is ours but not common) is classified and decoded from the start by on_frame_judged().
void Monitor::on_frame(const protocol::CanFrame& frame, std::int64_t now_ns) {
  ++counters_.frames;
  const std::uint32_t id = frame.id;
  const std::uint32_t axis = (id >> 8) & 3U;  // PGN 0xFF10 + axis when the pattern holds
  if (frame.extended && frame.dlc == 8U && ((id ^ fast_id_) & fast_id_mask_) == 0U && axis < axis_count_ &&
      protocol::native_crc_ok(frame, axis)) {
    const std::uint64_t w = protocol::bits::load_le64(frame.data);
    Axis& a = axes_[axis];
    const std::uint32_t sequence = protocol::native_sequence(w);
    const std::int32_t counts = protocol::native_rate_counts(w);
    if ((w & protocol::kNativeStatusBits) == 0U && takes_next(a, sequence, counts)) {
      take_next(a, sequence, counts, now_ns);
      return;
    }
  }
  on_frame_judged(frame, now_ns);
}

DRIFTWATCH_OFF_FRAME_PATH void Monitor::on_frame_judged(const protocol::CanFrame& frame, std::int64_t now_ns) {
  if (!frame.extended) {
    ++counters_.foreign;
    return;
  }
  const protocol::J1939Id id = protocol::parse_j1939_id(frame.id);
  if (config_.sensor_address >= 0 && id.source_address != static_cast<std::uint8_t>(config_.sensor_address)) {
    ++counters_.foreign;
    return;
  }
  if (config_.input == InputFormat::kNativeRate) {
    // The common frame first: decode() checks the PGN range itself (rate and angle PGNs), so a rate frame that
    // decodes needs no identify(); anything else takes the classification below (a rate PGN with a bad CRC or
    // DLC decodes again there, to be counted).
    protocol::NativeSample s;
    if (protocol::decode(frame, s) == protocol::DecodeStatus::kOk && s.kind == protocol::NativeKind::kRate) {
      if (s.axis >= axis_count_) {
        ++counters_.foreign;
        return;
      }
      on_native(axes_[s.axis], s, now_ns);
      return;
    }
  }
  const protocol::MessageKind kind = protocol::identify(frame);
  if (config_.input == InputFormat::kNativeRate && kind == protocol::MessageKind::kNativeRate) {
    protocol::NativeSample s;
    const protocol::DecodeStatus ds = protocol::decode(frame, s);
    const std::uint8_t axis = ds == protocol::DecodeStatus::kOk ? s.axis : protocol::axis_of(frame);
    if (axis >= axis_count_) {
      ++counters_.foreign;
      return;
    }
    Axis& a = axes_[axis];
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
      for (unsigned i = 0; i < axis_count_; ++i) axes_[i].monitor.on_lost(1);
      return;
    }
    for (unsigned i = 0; i < axis_count_; ++i) {
      Axis* a = &axes_[i];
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
  // Integers throughout (|counts| < 2^23, bounds < 2^24): no double arithmetic per frame (soft-float on an M4).
  const std::int64_t v = s.rate_counts;
  return full_scale_counts_ > 0 && value_usable(s) && (v < 0 ? -v : v) > full_scale_counts_;
}

// A step of more than max_step_rad_s per sample between two usable values `samples` apart.
bool Monitor::steps_too_far(const protocol::NativeSample& from, const protocol::NativeSample& to, std::uint32_t samples) const {
  if (max_step_counts_ <= 0 || !value_usable(from) || !value_usable(to)) return false;
  const std::int64_t d = static_cast<std::int64_t>(to.rate_counts) - static_cast<std::int64_t>(from.rate_counts);
  // |d| < 2^25, max_step_counts_ < 2^24, samples < 2^24: the product fits int64 exactly.
  return (d < 0 ? -d : d) > max_step_counts_ * static_cast<std::int64_t>(samples);
}

bool Monitor::conflicts(const Axis& a, const protocol::NativeSample& s) {
  const Axis::Recent& r = a.recent[s.sequence % protocol::SequenceTracker::kWindow];
  return r.sequence == s.sequence && r.payload != payload_of(s);
}

void Monitor::integrity_fault(Axis& a, const protocol::NativeSample& s, const char* against) {
  ++counters_.integrity;
  a.monitor.on_integrity_fault();
  Event e;
  e.kind = EventKind::kConflict;
  e.axis = a.index;
  e.sequence = s.sequence;
  e.value_counts = s.rate_counts;
  e.status_bits = payload_of(s) >> 24;
  e.why = against;
  note(e);
}

void Monitor::implausible(Axis& a, const protocol::NativeSample& s, const char* why) {
  ++counters_.implausible;
  Event e;
  e.kind = EventKind::kImplausible;
  e.axis = a.index;
  e.sequence = s.sequence;
  e.value_counts = s.rate_counts;
  e.why = why;
  note(e);
}

// The newest sample's sequence: the stream's, or (resumed from a state file, no frame taken yet) the state's
// last one.
std::uint32_t Monitor::newest_sequence(const Axis& a) {
  return a.sequence.started() ? static_cast<std::uint32_t>(a.sequence.newest()) & protocol::kSequenceMask
                              : static_cast<std::uint32_t>(next_index_of(a) - 1) & protocol::kSequenceMask;
}

void Monitor::note(const Event& e) {
  if (event_count_ < kMaxEvents)
    events_[event_count_++] = e;
  else
    ++events_dropped_;
}

// The common frame: the next sequence after the newest, which is also the last value taken, nothing held, a
// plain sample (not saturated, invalid or initialising) within full scale and within max_step of the last one,
// and no frame recently taken for its sequence. on_native() would take it through every check above without
// holding or dropping it; take_next() does what it would do, in the same order.
DRIFTWATCH_FRAME_PATH bool Monitor::takes_next(const Axis& a, std::uint32_t sequence, std::int32_t counts) const {
  const std::int64_t v = counts;
  return sequence == a.fast_next && static_cast<std::uint64_t>(v + full_scale_counts_) <= full_scale_span_ &&
         static_cast<std::uint64_t>(v - static_cast<std::int64_t>(a.last.rate_counts) + max_step_counts_) <= max_step_span_ &&
         a.recent[sequence % protocol::SequenceTracker::kWindow].sequence != sequence;
}

DRIFTWATCH_FRAME_PATH void Monitor::take_next(Axis& a, std::uint32_t sequence, std::int32_t counts, std::int64_t now_ns) {
  Axis::Recent& recent = a.recent[sequence % protocol::SequenceTracker::kWindow];
  recent.sequence = sequence;
  recent.payload = static_cast<std::uint32_t>(counts) & 0xFFFFFFU;  // payload_of() of a plain sample
  // The step check's base: of a.last only the value, the sequence and the (clear) invalid bits are read; its
  // sequence (fast_next - 1) is set when the tracker is told (sync_sequence()), before anything reads it.
  a.last.rate_counts = counts;
  a.fast_next = (sequence + 1U) & protocol::kSequenceMask;
  a.pending[a.pending_n++] = counts;  // batch >= 1: fast_next says so
  const bool full = a.pending_n >= a.batch;
  ++counters_.samples;
  a.health_raw[a.health_n++] = counts;
  a.health_ns = now_ns;
  const bool block_end = --a.until_block == 0U;
  // The rare steps out of line, last: the common frame's path then holds nothing across a call.
  if (full || block_end || a.health_n == Axis::kHealthBatch) take_next_due(a, full, block_end);
}

// What a common frame made due, in the order the per-frame policy does it: the tracker told, the block
// buffer into the estimator, the health monitor's batch (and at the block's end the evaluation).
DRIFTWATCH_OFF_FRAME_PATH void Monitor::take_next_due(Axis& a, bool full, bool block_end) {
  if (a.unsynced + static_cast<std::uint32_t>(a.health_n) >= kSyncSpan) sync_sequence(a);
  if (full) a.flush();
  if (block_end) {
    (void)a.monitor.on_samples(a.health_raw, a.health_n, a.health_ns);  // the block's end
    a.unsynced += static_cast<std::uint32_t>(a.health_n);
    a.samples += a.health_n;
    a.next_index += static_cast<std::int64_t>(a.health_n);
    a.health_n = 0;
    evaluate(a);
  } else if (a.health_n == Axis::kHealthBatch) {
    flush_health(a);
  }
}

void Monitor::refresh_fast_path(Axis& a) {
  const std::uint32_t newest = newest_sequence(a);
  a.fast_next = a.batch != 0U && a.sequence.started() && !a.held && a.have_last && a.last.sequence == newest
                    ? (newest + 1U) & protocol::kSequenceMask
                    : kNoFastPath;
}

// The tracker takes the n frames take_next() took (each the newest + 1, the last one fast_next - 1): one push
// ahead by n (newest += n, bit 0), then the n - 1 before it as late ones (bits 1 .. n - 1, at most the window):
// the state n pushes in order leave.
void Monitor::sync_sequence(Axis& a) {
  const std::uint32_t n = a.unsynced + static_cast<std::uint32_t>(a.health_n);
  if (n == 0U) return;
  a.unsynced = 0U - static_cast<std::uint32_t>(a.health_n);
  const std::uint32_t newest = (a.fast_next - 1U) & protocol::kSequenceMask;
  a.last.sequence = newest;  // the step check's base is the newest frame take_next() took
  (void)a.sequence.push(newest);
  const std::uint32_t k = n < protocol::SequenceTracker::kWindow ? n : protocol::SequenceTracker::kWindow;
  for (std::uint32_t j = 1; j < k; ++j) (void)a.sequence.push((newest - j) & protocol::kSequenceMask);
}

void Monitor::on_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns) {
  sync_sequence(a);
  judge_native(a, s, now_ns);
  refresh_fast_path(a);
}

DRIFTWATCH_FRAME_PATH void Monitor::judge_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns) {
  // Beyond full scale: never a sample, whatever else holds; a held frame waits for the next plausible one.
  if (beyond_full_scale(s)) {
    implausible(a, s, "beyond [sensor] full_scale_rad_s");
    return;
  }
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
          Event e;
          e.kind = EventKind::kResync;
          e.axis = a.index;
          e.newest = newest;
          e.sequence = a.held_sample.sequence;
          e.back = jump >= (1U << 23);
          e.distance = e.back ? protocol::kSequenceModulus - jump : jump;
          e.next = s.sequence;
          e.break_samples = break_samples_;
          note(e);
          a.sequence.reset();
          for (Axis::Recent& r : a.recent) r.sequence = kNoFastPath;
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
      Event e;
      e.kind = EventKind::kOutlier;
      e.axis = a.index;
      e.sequence = a.held_sample.sequence;
      e.newest = newest_sequence(a);
      e.next = s.sequence;
      note(e);
    }
  }
  // The newest sample so far: the stream's, or (resumed from a state file, no frame yet) the state's last one,
  // so that the first frame after a resume is judged like any other (taken at once, a forged first frame
  // would count its distance from the state as a gap of up to kMaxGapPush samples).
  const bool resumed = !a.sequence.started() && next_index_of(a) > 0;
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

DRIFTWATCH_FRAME_PATH void Monitor::take_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns, bool resync) {
  const protocol::SequenceResult r = a.sequence.push(s.sequence);
  switch (r.event) {
    case protocol::SequenceEvent::kFirst:
      if (next_index_of(a) >= 0 && !resync) {
        // Resumed from a persisted state: the sample index continues modulo 2^24.
        const std::int64_t d = protocol::wrap_delta24(static_cast<std::uint32_t>(r.index), static_cast<std::uint32_t>(next_index_of(a) & 0xFFFFFF));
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
  a.next_index = r.index + 1 - static_cast<std::int64_t>(a.health_n);  // next_index_of() adds the health batch's
  Axis::Recent& recent = a.recent[s.sequence % protocol::SequenceTracker::kWindow];
  recent.sequence = s.sequence;
  recent.payload = payload_of(s);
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
  for (unsigned i = 0; i < axis_count_; ++i) {
    axes_[i].flush();
    axes_[i].batch = push_batch_;
    sync_sequence(axes_[i]);
    refresh_fast_path(axes_[i]);
  }
}

void Monitor::reset_estimates() {
  for (unsigned i = 0; i < axis_count_; ++i) axes_[i].est().reset();
}

void Monitor::on_socket_drops(std::uint64_t n) {
  counters_.socket_drops += n;
  // Native frames show drops as sequence gaps already; ARI has no sequence, so the socket count is all we have.
  if (config_.input == InputFormat::kAri)
    for (unsigned i = 0; i < axis_count_; ++i) axes_[i].monitor.on_lost(n);
}

sf::Scale Monitor::scale() const {
  const double tau0 = 1.0 / config_.rate_hz;
  const double lsb = config_.input == InputFormat::kAri ? protocol::kAriRateLsbDegS * kPi / 180.0 : config_.rate_lsb_rad_s;
  return sf::Scale{tau0, lsb * tau0};
}

void Monitor::evaluate(Axis& a) {
  flush_health(a);
  const sf::Scale scale = this->scale();
  auto level_of = [](std::uint32_t m) { return static_cast<std::size_t>(log2_u32(m)); };
  auto sf_check = [&](std::uint32_t m, int alpha, CheckEdf& edf, stats::ChiQuantiles& quantiles) {
    const sf::RawEstimate raw = a.est().live(level_of(m), 2);
    const sf::Readout r = sf::read(raw, scale);
    if (!r.valid) return stats::Interval{};
    // Greenhall & Riley 2003 EDF (core/stats) for the noise that dominates this tau in the reference model;
    // NIST SP 1065 Eq. 45.
    // The EDF depends on (alpha, m) (fixed per check), the count and the decimation: the axes evaluate in step,
    // so the second and third axis find the first one's.
    if (!(edf.count == r.count && edf.decimation == raw.decimation && edf.valid)) {
      edf.value = stats::edf_sf(alpha, 2, m, r.count, raw.decimation);
      edf.count = r.count;
      edf.decimation = raw.decimation;
      edf.valid = true;
    }
    return stats::sf_interval(r.sf, edf.value, config_.confidence, quantiles);
  };
  health::ModelObservation obs;
  obs.arw_sf = sf_check(config_.arw_m, check_alpha_[0], check_edf_[0], check_quantiles_[0]);
  obs.bias_instability_sf = sf_check(config_.bias_instability_m, check_alpha_[1], check_edf_[1], check_quantiles_[1]);
  obs.rrw_sf = sf_check(config_.rrw_m, check_alpha_[2], check_edf_[2], check_quantiles_[2]);
  {
    // Eq. 8 deterministic term: a rate ramp a2 makes E[d^2 Phi] = a2 tau^2.
    const sf::Readout r = sf::read(a.est().live(level_of(config_.ramp_m), 2), scale);
    if (r.valid) {
      const double tau2 = r.tau_s * r.tau_s;
      stats::Interval ci = stats::mean_interval(r.mean, r.var, effective_count(r.count, 2, config_.ramp_m), config_.confidence);
      ci.value /= tau2;
      ci.low /= tau2;
      ci.high /= tau2;
      obs.ramp_rad_s2 = ci;
    }
  }
  {
    // E[d^1 Phi] = a1 tau (plus the ramp's a2 t tau, which the ramp check sees).
    const sf::Readout r = sf::read(a.est().live(level_of(config_.bias_m), 1), scale);
    if (r.valid) {
      stats::Interval ci = stats::mean_interval(r.mean, r.var, effective_count(r.count, 1, config_.bias_m), config_.confidence);
      ci.value /= r.tau_s;
      ci.low /= r.tau_s;
      ci.high /= r.tau_s;
      obs.bias_rad_s = ci;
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
  a.until_block = a.monitor.samples_to_block_end();
}

void Monitor::publish(Axis& a) {
  protocol::HealthFlags h;
  h.axis = static_cast<std::uint8_t>(a.index);
  const health::AxisFlags f = a.monitor.flags();
  for (std::size_t i = 0; i < health::kFlagCount && i < protocol::kHealthCheckCount; ++i)
    h.check[i] = static_cast<protocol::Level>(f.level[i]);
  h.overall = static_cast<protocol::Level>(f.overall());
  h.sample_index = static_cast<std::uint32_t>(std::max<std::int64_t>(next_index_of(a) - 1, 0) & 0xFFFFFF);
  h.counter = a.counter;
  h.source_address = config_.monitor_address;
  protocol::CanFrame out;
  if (protocol::encode(h, out) != protocol::EncodeStatus::kOk) return;
  a.counter = protocol::next_counter(a.counter);
  ++counters_.health_frames;
  send(out);
}

void Monitor::tick(std::int64_t now_ns) {
  if (axis_count_ == 0U) return;  // not initialised (or refused): nothing to publish
  const health::Level bus = bus_.verdict();
  const bool periodic = publish_grid_.due(now_ns);
  for (unsigned i = 0; i < axis_count_; ++i) {
    Axis& a = axes_[i];
    flush_health(a);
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
  for (unsigned ax = 0; ax < axis_count_; ++ax) {
    const Axis* a = &axes_[ax];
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
  for (unsigned i = 0; i < axis_count_; ++i) worst = health::worse(worst, axes_[i].monitor.flags().overall());
  hb.overall = static_cast<protocol::Level>(worst);
  hb.counter = hb_counter_;
  hb.source_address = config_.monitor_address;
  protocol::CanFrame out;
  if (protocol::encode(hb, out) != protocol::EncodeStatus::kOk) return;
  hb_counter_ = protocol::next_counter(hb_counter_);
  ++counters_.heartbeats;
  send(out);
}

void Monitor::snapshot_report() {
  const sf::Scale sc = scale();
  for (std::size_t i = 0; i < report_size_; ++i) {
    ReportFrame& p = report_[i];
    if (p.model) continue;
    Axis& a = axes_[p.sf.axis];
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
  ReportFrame& p = report_[i];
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
  send(out);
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
  if (report_period_ns_ <= 0 || report_size_ == 0U) return;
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
    pacer_.start(now_ns, report_size_);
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
  for (unsigned i = 0; i < axis_count_; ++i)
    if (axes_[i].monitor.flags().overall() != health::Level::kNominal) return false;
  return true;
}

unsigned Monitor::held_frames() const {
  unsigned n = 0;
  for (unsigned i = 0; i < axis_count_; ++i) n += axes_[i].held ? 1U : 0U;
  return n;
}
std::uint64_t Monitor::estimator_samples(unsigned axis) const { return axes_[axis].est().counters().samples; }

std::size_t Monitor::estimator_state_bytes(unsigned axis) const { return axes_[axis].est().used_bytes(); }

std::size_t Monitor::export_estimator(unsigned axis, unsigned char* out, std::size_t capacity) const {
  return axes_[axis].est().export_state(out, capacity);
}

sf::StateStatus Monitor::check_estimator(unsigned axis, const unsigned char* data, std::size_t n) const {
  return axes_[axis].est().check_state(data, n);
}

bool Monitor::import_estimator(unsigned axis, const unsigned char* data, std::size_t n) {
  Axis& a = axes_[axis];
  return a.est().check_state(data, n) == sf::StateStatus::kOk && a.est().import_state(data, n);
}

void Monitor::resume_axis(unsigned axis, std::int64_t next_index, std::uint64_t samples) {
  Axis& a = axes_[axis];
  sync_sequence(a);
  a.next_index = next_index - static_cast<std::int64_t>(a.health_n);
  a.samples = samples - a.health_n;  // axis_samples() adds the health batch's
  refresh_fast_path(a);
  a.shift_prev_valid = false;  // the imported cumulative sums are no block's
}

}  // namespace driftwatch::monitor
