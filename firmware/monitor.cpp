#include "monitor.hpp"

#include <cstdio>
#include <new>
#include <stdexcept>

namespace driftwatch::firmware {

Monitor::Monitor() : core_(std::make_unique<monitor::Monitor>()) {}
Monitor::~Monitor() = default;

void Monitor::FreeAligned::operator()(unsigned char* p) const {
  ::operator delete[](p, std::align_val_t{monitor::Monitor::kStorageAlign});
}

void Monitor::send_frame(void* self, const protocol::CanFrame& frame) {
  const auto* m = static_cast<const Monitor*>(self);
  if (m->send_) m->send_(frame);
}

unsigned Monitor::checked(unsigned axis) const {
  if (axis >= core_->axes()) throw std::out_of_range("monitor axis " + std::to_string(axis) + " of " + std::to_string(core_->axes()));
  return axis;
}

std::string init_error_text(const monitor::InitResult& r, const DaemonConfig& config) {
  using monitor::InitStatus;
  switch (r.status) {
    case InitStatus::kOk: return "";
    case InitStatus::kAxes: return "[sensor] axes: " + std::to_string(config.axes) + " is outside 1..3";
    case InitStatus::kPublishPeriod: return "[health] publish_period_s: " + std::to_string(r.value) + " s is outside 0..1 week";
    case InitStatus::kTelemetryPeriod: return "[telemetry] period_s: " + std::to_string(r.value) + " s is outside 0..1 week";
    case InitStatus::kTickPeriod: return "[health] tick_period_s: " + std::to_string(r.value) + " s is outside (0, 1 week]";
    case InitStatus::kEstimatorConfig: return std::string("estimator configuration: ") + sf::to_string(r.estimator);
    case InitStatus::kEstimatorInit: return std::string("estimator init: ") + sf::to_string(r.estimator);
    case InitStatus::kReferenceSf:
      return std::string("reference model: D^2 at the ") + r.check + " tau (" + std::to_string(r.tau_s) + " s): " + model::to_string(r.model_status);
    case InitStatus::kNoNoise: {
      static const char* const kNames[3] = {"arw", "bias_instability", "rrw"};
      std::string list;
      for (unsigned i = 0; i < 3; ++i) {
        if ((r.no_noise_mask & (1U << i)) == 0U) continue;
        if (!list.empty()) list += ", ";
        list += kNames[i];
      }
      return "reference model: no noise at the tau of the " + list +
             " check(s) (D^2 of white_angle, arw, gm_angle, gm_rate, bias_instability and rrw is 0 there), so they could never "
             "raise; the model needs at least arw.N (driftlab fit --json of a calibration recording gives it)";
    }
    case InitStatus::kModelParamRange:
      return std::string("reference model: ") + model::kComponents[r.component].name + "." + model::kComponents[r.component].params[r.param].name +
             " = " + std::to_string(r.value) + " does not fit the binary32 model-parameter frame";
    case InitStatus::kTelemetryRate: {
      char msg[256];
      std::snprintf(msg, sizeof(msg),
                    "[telemetry] max_frames_per_s: a report of %zu frames every %g s needs %.2f frames/s, above the cap of %g "
                    "(fewer orders, windows or axes, a smaller max_m, a longer period_s, or a higher cap)",
                    r.report_frames, config.telemetry.period_s, r.value, config.telemetry.max_frames_per_s);
      return msg;
    }
    case InitStatus::kStorage: return "monitor storage: " + std::to_string(r.report_frames) + " bytes needed";
    case InitStatus::kAlreadyInitialised: return "monitor: initialised twice";
  }
  return "monitor init: unknown status";
}

std::string Monitor::init(const DaemonConfig& config, const model::Params& reference, SendFn send, const ReferenceQuality* quality) {
  // A fresh core object: init() of the core is once per object.
  core_ = std::make_unique<monitor::Monitor>();
  send_ = std::move(send);
  const std::size_t bytes = monitor::Monitor::storage_bytes(config, reference);
  storage_.reset(bytes > 0U ? static_cast<unsigned char*>(::operator new[](bytes, std::align_val_t{monitor::Monitor::kStorageAlign})) : nullptr);
  const monitor::InitResult r = core_->init(config, reference, quality, storage_.get(), bytes, &Monitor::send_frame, this);
  return init_error_text(r, config);
}

std::vector<std::string> Monitor::take_log() {
  std::vector<std::string> out;
  char line[200];
  for (std::size_t i = 0; i < core_->event_count(); ++i) {
    const monitor::Event& e = core_->event(i);
    switch (e.kind) {
      case monitor::EventKind::kConflict:
        std::snprintf(line, sizeof(line), "axis %u: conflicting frame dropped: sequence %u with value %d (status %u), unlike %s", e.axis,
                      e.sequence, static_cast<int>(e.value_counts), e.status_bits, e.why);
        break;
      case monitor::EventKind::kImplausible:
        std::snprintf(line, sizeof(line), "axis %u: implausible frame dropped: sequence %u, value %d counts (%s)", e.axis, e.sequence,
                      static_cast<int>(e.value_counts), e.why);
        break;
      case monitor::EventKind::kResync:
        std::snprintf(line, sizeof(line), "axis %u: sequence resync: %u -> %u (%s %u, confirmed by %u); a break of %u samples", e.axis,
                      e.newest, e.sequence, e.back ? "back" : "ahead", e.distance, e.next, e.break_samples);
        break;
      case monitor::EventKind::kOutlier:
        std::snprintf(line, sizeof(line), "axis %u: outlier frame dropped: sequence %u, newest %u, next %u", e.axis, e.sequence, e.newest,
                      e.next);
        break;
    }
    out.emplace_back(line);
  }
  if (core_->events_dropped() > 0U)
    out.push_back("... and " + std::to_string(core_->events_dropped()) + " more input events (see the counters)");
  core_->clear_events();
  return out;
}

std::vector<AxisState> Monitor::export_state() const {
  std::vector<AxisState> out;
  for (unsigned i = 0; i < core_->axes(); ++i) {
    AxisState s;
    s.axis = i;
    s.next_index = core_->axis_next_index(i);
    s.samples = core_->axis_samples(i);
    s.estimator.resize(core_->estimator_state_bytes(i));
    s.estimator.resize(core_->export_estimator(i, s.estimator.data(), s.estimator.size()));
    out.push_back(std::move(s));
  }
  return out;
}

std::string Monitor::import_state(const std::vector<AxisState>& state) {
  const unsigned axes = core_->axes();
  if (state.size() != axes) return "state has " + std::to_string(state.size()) + " axes, the configuration " + std::to_string(axes);
  for (std::size_t i = 0; i < state.size(); ++i)
    if (state[i].axis != i) return "state section " + std::to_string(i) + " is for axis " + std::to_string(state[i].axis);
  // Take all or nothing: keep every axis's current bytes, put them back if any axis refuses its state.
  std::vector<std::vector<unsigned char>> backup(axes);
  for (unsigned i = 0; i < axes; ++i) {
    backup[i].resize(core_->estimator_state_bytes(i));
    backup[i].resize(core_->export_estimator(i, backup[i].data(), backup[i].size()));
  }
  for (unsigned i = 0; i < axes; ++i) {
    // Checked field by field (sf::Estimator::check_state) before anything is taken.
    const sf::StateStatus st = core_->check_estimator(i, state[i].estimator.data(), state[i].estimator.size());
    if (st != sf::StateStatus::kOk || !core_->import_estimator(i, state[i].estimator.data(), state[i].estimator.size())) {
      for (unsigned k = 0; k < i; ++k) (void)core_->import_estimator(k, backup[k].data(), backup[k].size());
      return "estimator state of axis " + std::to_string(i) + ": " + sf::to_string(st);
    }
  }
  for (unsigned i = 0; i < axes; ++i) core_->resume_axis(i, state[i].next_index, state[i].samples);
  return "";
}

namespace {
// An interval's bounds as the status text shows them: 0 while it is not valid (not enough data yet).
double shown(double bound, const stats::Interval& ci) { return stats::interval_valid(ci) ? bound : 0.0; }
}  // namespace

std::string Monitor::status_text() const {
  const MonitorCounters& c = core_->counters();
  std::string s;
  char line[768];
  std::snprintf(line, sizeof(line),
                "frames=%llu samples=%llu gaps=%llu missing=%llu duplicates=%llu late=%llu outliers=%llu resyncs=%llu implausible=%llu integrity=%llu rejected=%llu invalid=%llu "
                "saturated=%llu socket_drops=%llu health_frames=%llu evaluations=%llu heartbeats=%llu sf_frames=%llu "
                "model_frames=%llu reports=%llu late_reports=%llu bus=%s\n",
                static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.samples),
                static_cast<unsigned long long>(c.gaps), static_cast<unsigned long long>(c.missing),
                static_cast<unsigned long long>(c.duplicates), static_cast<unsigned long long>(c.late),
                static_cast<unsigned long long>(c.outliers), static_cast<unsigned long long>(c.resyncs),
                static_cast<unsigned long long>(c.implausible), static_cast<unsigned long long>(c.integrity),
                static_cast<unsigned long long>(c.rejected), static_cast<unsigned long long>(c.invalid),
                static_cast<unsigned long long>(c.saturated), static_cast<unsigned long long>(c.socket_drops),
                static_cast<unsigned long long>(c.health_frames), static_cast<unsigned long long>(c.evaluations),
                static_cast<unsigned long long>(c.heartbeats), static_cast<unsigned long long>(c.sf_frames),
                static_cast<unsigned long long>(c.model_frames), static_cast<unsigned long long>(c.reports),
                static_cast<unsigned long long>(c.late_reports), health::name(core_->bus_verdict()));
  s += line;
  for (unsigned i = 0; i < core_->axes(); ++i) {
    std::snprintf(line, sizeof(line), "axis=%u samples=%llu next_index=%lld estimator_samples=%llu", i,
                  static_cast<unsigned long long>(core_->axis_samples(i)), static_cast<long long>(core_->axis_next_index(i)),
                  static_cast<unsigned long long>(core_->estimator_samples(i)));
    s += line;
    const health::AxisFlags f = core_->flags(i);
    for (std::size_t k = 0; k < health::kFlagCount; ++k) {
      s += ' ';
      s += health::kFlagNames[k];
      s += '=';
      s += health::name(f.level[k]);
    }
    const health::ModelObservation& o = core_->last_observation(i);
    const health::Reference& r = core_->reference(i);
    std::snprintf(line, sizeof(line),
                  " arw_sf=%.4g[%.4g,%.4g]/ref %.4g rad^2 bi_sf=%.4g/ref %.4g rad^2 rrw_sf=%.4g/ref %.4g rad^2 ramp=%.4g[%.4g,%.4g] rad/s^2 "
                  "bias=%.4g[%.4g,%.4g]/ref %.4g rad/s\n",
                  o.arw_sf.value, shown(o.arw_sf.low, o.arw_sf), shown(o.arw_sf.high, o.arw_sf), r.arw_sf, o.bias_instability_sf.value,
                  r.bias_instability_sf, o.rrw_sf.value, r.rrw_sf, o.ramp_rad_s2.value, shown(o.ramp_rad_s2.low, o.ramp_rad_s2),
                  shown(o.ramp_rad_s2.high, o.ramp_rad_s2), o.bias_rad_s.value, shown(o.bias_rad_s.low, o.bias_rad_s),
                  shown(o.bias_rad_s.high, o.bias_rad_s), r.bias_rad_s);
    s += line;
  }
  return s;
}

}  // namespace driftwatch::firmware
