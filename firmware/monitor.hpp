// The daemon's logic without the OS: sensor frames in, per-axis estimators and health monitors, health frames
// out through a callback. main.cpp wires it to the SocketCAN socket, the epoll loop, the GPIO line and the
// state file; tests drive it directly with frames and injected time.
//
// Per axis, in sample order (the frame's sequence, never arrival time):
//   next          -> one sample into the estimator and the health monitor
//   gap of k      -> k missing samples into the estimator, k lost samples into the monitor (frames_lost);
//                    k < kConfirmSpan at once, a larger jump only once confirmed (below)
//   duplicate     -> dropped (counted)
//   late, stale   -> dropped (the gap was already counted)
//   bad CRC / DLC -> dropped, counted as one lost sample of the axis the PGN names
// Plausibility and integrity of the values (docs/driftwatch.md, "Implausible and conflicting frames"), native
// input only, checked before the sequence is taken, so that a dropped frame leaves its sequence free for the
// real one:
//   |rate| beyond [sensor] full_scale_rad_s           -> implausible: dropped, counted, logged
//   a step from the last sample beyond max_step_rad_s -> held like a far sequence (below); the next frame
//       confirms it when it continues the sequence and lies within max_step_rad_s per sample of the held one
//       (a real step of the rate), otherwise the held frame is implausible: dropped, counted, logged
//   the sequence of a recent frame (within SequenceTracker::kWindow) with another value or status
//                                                     -> integrity fault: dropped, counted in `integrity`, logged,
//       and the axis's integrity flag raised (a second sender on the sensor's IDs); the same bytes again are a
//       plain duplicate. A held frame followed by another frame for its sequence is dropped the same way (one
//       count: the held frame), and the other frame is judged on its own.
// A dropped implausible frame is not a lost sample by itself: if no other frame brings its sequence, the next
// frame's gap counts it.
// Sequence jumps (docs/driftwatch.md, "Sequence jumps"). A garbage frame on a sensor ID passes the CRC-8 with
// probability 1/256, and its sequence would otherwise be taken as a gap of up to 2^23 samples. So a frame
// ahead of the newest by more than kConfirmSpan (a gap of kConfirmSpan or more missing samples), or behind it
// by SequenceTracker::kWindow or more (stale), is held, not used, until the axis's next frame:
//   next frame ahead of the held one by 1 .. kConfirmSpan -> confirmed: the held frame is taken, then the next
//       one. A confirmed jump of at most kMaxGapSamples missing samples is a gap (counted exactly); a larger
//       jump, or one backwards (a sensor restart: its sequence starts again at 0), is a resync: counted in
//       `resyncs`, logged (take_log()), one lost sample for the monitor, and a break of
//       max_order * max_m missing samples into the estimator (no increment spans it) instead of the jump.
//   anything else -> the held frame is an outlier: dropped, counted in `outliers` and as one lost sample
//       (frames_lost), like a frame with a bad CRC; the next frame is then judged on its own.
// The first frame after a resume from a state file is judged the same way against the state's last sample.
// A held frame is therefore used one frame late; a forged frame whose sequence lands at most kConfirmSpan
// ahead (probability 64 / 2^24 per forged frame) is still taken, and costs at most 63 missing samples.
// Every `block_samples` samples of an axis the live estimates are compared with the reference model
// (health::AxisMonitor::evaluate_block); every tick the wall-clock flags are updated and health frames are
// published on the fixed grid first tick + k * publish_period_s (PublishGrid: exactly 1 / period per axis on
// average, whatever the tick jitter) and whenever a flag changed.
//
// Also published from tick(), after the health frames (docs/driftwatch.md, "Telemetry"):
//   heartbeat (PGN 0xFF3F)  every 1 s from the first tick: uptime since the first tick, mode(), worst overall
//                           level over the axes, protocol version, its own 4-bit counter
//   report                  every [telemetry] period_s from the first tick + period_s: a snapshot of the
//                           reference model's parameters (PGN 0xFF31, per axis) and of D^N(tau) for every axis,
//                           window (live, cumulative), configured order N and tau of the ladder (PGN 0xFF30),
//                           in that order, taken at the report's start and sent paced by ReportPacer
//                           (report_pacer.hpp). SF and model frames each have their own counter stream.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "config.hpp"
#include "health/axis_monitor.hpp"
#include "health/bus_monitor.hpp"
#include "model/components.hpp"
#include "protocol/can_frame.hpp"
#include "protocol/native.hpp"
#include "protocol/sequence.hpp"
#include "protocol/telemetry.hpp"
#include "reference_model.hpp"
#include "publish_grid.hpp"
#include "report_pacer.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "state_file.hpp"

namespace driftwatch::firmware {

struct MonitorCounters {
  std::uint64_t frames = 0;          // frames handed to on_frame()
  std::uint64_t foreign = 0;         // not ours (other PGN, other source address): ignored
  std::uint64_t samples = 0;         // samples pushed (all axes)
  std::uint64_t gaps = 0;            // sequence gaps
  std::uint64_t missing = 0;         // samples missing in gaps
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;
  std::uint64_t outliers = 0;        // frames with a far sequence that the next frame did not confirm: dropped
  std::uint64_t resyncs = 0;         // confirmed sequence jumps beyond kMaxGapSamples or backwards
  std::uint64_t implausible = 0;     // values beyond full scale, or unconfirmed steps beyond max_step: dropped
  std::uint64_t integrity = 0;       // frames repeating a recent sequence with another value or status: dropped
  std::uint64_t rejected = 0;        // bad CRC, wrong DLC, out-of-range fields of our PGNs
  std::uint64_t invalid = 0;         // samples flagged invalid/initialising by the sensor
  std::uint64_t saturated = 0;
  std::uint64_t socket_drops = 0;    // SO_RXQ_OVFL
  std::uint64_t health_frames = 0;   // sent
  std::uint64_t evaluations = 0;
  std::uint64_t heartbeats = 0;      // heartbeat frames sent
  std::uint64_t sf_frames = 0;       // SF telemetry frames sent
  std::uint64_t model_frames = 0;    // model-parameter frames sent
  std::uint64_t reports = 0;         // reports started
  std::uint64_t late_reports = 0;    // reports that started after their due time (the previous one was still going)
};

// A D^N(tau) estimate is "degraded" (few terms) in the telemetry when it holds fewer than this many
// non-overlapping increments: count * d / (N * m) < kMinIndependentTerms (d: the level's decimation). With
// 10 such terms the chi-square interval of a white-noise D^N spans roughly 0.5x..2.4x at 95 %.
inline constexpr double kMinIndependentTerms = 10.0;
inline constexpr std::int64_t kHeartbeatPeriodNs = 1'000'000'000;

class Monitor {
 public:
  using SendFn = std::function<void(const protocol::CanFrame&)>;
  // A frame ahead of the newest by this many or more, or behind it beyond SequenceTracker::kWindow, needs
  // confirmation; the confirming frame must be ahead of it by 1 .. kConfirmSpan.
  static constexpr std::uint32_t kConfirmSpan = protocol::SequenceTracker::kWindow;
  // The longest confirmed jump taken as a gap (65.5 s at 1 kHz); beyond it a resync.
  static constexpr std::uint32_t kMaxGapSamples = 1U << 16;
  // Resuming from a persisted state: the longest gap pushed into the estimator (the rest only counted).
  static constexpr std::uint32_t kMaxGapPush = 1U << 20;

  // Valid samples buffered per axis before one push_block() into its estimator (a full buffer, or any read of
  // the estimator: evaluation, tick, telemetry, state export, status, gaps, resyncs, other sample states).
  static constexpr std::size_t kPushBatchMax = 256;

  Monitor();
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  // "" on success, else the reason (an invalid model value for a check, an estimator configuration error,
  // a telemetry report that needs more than [telemetry] max_frames_per_s). `quality` (optional) marks poorly
  // constrained parameters in the model-parameter frames.
  std::string init(const DaemonConfig& config, const model::Params& reference, SendFn send,
                   const ReferenceQuality* quality = nullptr);

  void on_frame(const protocol::CanFrame& frame, std::int64_t now_ns);
  // Samples per push_block(), 1 .. kPushBatchMax (the default); 0 sends each sample through push() at once,
  // the reference the buffered path is tested against (every output and the state bytes are the same).
  void set_push_batch(std::size_t samples);
  void on_error_frame(std::uint32_t error_class, std::uint8_t crtl_detail) { bus_.on_error_frame(error_class, crtl_detail); }
  void on_socket_drops(std::uint64_t n);
  // Forgets every axis's estimates (live and cumulative windows; SIGUSR1 in the daemon, [state]
  // reset_cumulative at start-up); sequence tracking, sample indices, counters and flags are kept.
  void reset_estimates();
  void set_link(bool up) { bus_.set_link(up); }
  // Wall-clock tick (CLOCK_MONOTONIC ns): silence, bus, publishing.
  void tick(std::int64_t now_ns);

  // Healthy overall (every axis nominal): drives the GPIO line.
  bool healthy() const;
  health::AxisFlags flags(unsigned axis) const;
  unsigned axes() const { return static_cast<unsigned>(axes_.size()); }
  const MonitorCounters& counters() const { return counters_; }
  // Frames held for confirmation of a sequence jump (at most one per axis; see above).
  unsigned held_frames() const;
  std::uint64_t axis_samples(unsigned axis) const;
  std::int64_t axis_next_index(unsigned axis) const;
  // The reference values and the last observation (for logs and tests).
  const health::Reference& reference(unsigned axis) const;
  const health::ModelObservation& last_observation(unsigned axis) const;
  // The last evaluation's long-tau expectations, level shifts included (for logs and tests).
  const health::AttributedReference& attributed(unsigned axis) const;

  std::vector<AxisState> export_state() const;
  // "" on success; otherwise nothing was taken and the reason is returned (wrong axis count, configuration
  // fingerprint mismatch in the estimator bytes).
  std::string import_state(const std::vector<AxisState>& state);

  // One line per axis: flags and counters (for the status file and the log).
  std::string status_text() const;
  // Log lines of rare events (sequence resyncs, outlier, implausible and conflicting frames) since the last call, at most kMaxLogLines
  // (the rest only counted in the counters and in a final "... more" line).
  static constexpr std::size_t kMaxLogLines = 8;
  std::vector<std::string> take_log();

  // The heartbeat's mode, by precedence: starting (no sample since init), fault (a data flag of some axis at
  // fault: frames_lost, silent, stuck, saturation, bus_errors), degraded input (such a flag degraded), warming
  // up (an axis's estimator holds fewer than live_window_points angle points), monitoring.
  protocol::MonitorMode mode() const;
  // Frames per report (model + SF), fixed by the configuration; 0 when telemetry is off.
  std::size_t report_frames() const { return report_.size(); }
  const ReportPacer& pacer() const { return pacer_; }

 private:
  struct Axis;
  void push_sample(Axis& a, std::int64_t counts, sf::SampleStatus status, bool saturated, std::int64_t now_ns);
  void on_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns);
  void take_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns, bool resync);
  bool beyond_full_scale(const protocol::NativeSample& s) const;
  bool steps_too_far(const protocol::NativeSample& from, const protocol::NativeSample& to, std::uint32_t samples) const;
  bool conflicts(const Axis& a, const protocol::NativeSample& s) const;
  void integrity_fault(Axis& a, const protocol::NativeSample& s, const char* against);
  void implausible(Axis& a, const protocol::NativeSample& s, const char* why);
  static std::uint32_t newest_sequence(const Axis& a);
  void note(const std::string& line);
  void evaluate(Axis& a);
  void publish(Axis& a);
  sf::Scale scale() const;
  void send_heartbeat(std::int64_t now_ns);
  void snapshot_report();
  void send_report_frame(std::size_t i);
  void telemetry_tick(std::int64_t now_ns);

  // One frame of a report: either a model parameter or an SF estimate (counter set when sent).
  struct Pending {
    bool model = false;
    protocol::ModelParam mp{};
    protocol::SfTelemetry sf{};
  };

  DaemonConfig config_;
  SendFn send_;
  std::vector<std::unique_ptr<Axis>> axes_;
  health::BusMonitor bus_;
  MonitorCounters counters_;
  std::vector<std::uint32_t> m_list_;
  std::int64_t publish_period_ns_ = 100'000'000;
  PublishGrid publish_grid_;  // the periodic health frames' instants (publish_grid.hpp)
  int check_alpha_[3] = {0, -1, -2};  // noise type assumed by the EDF of the arw, bias_instability, rrw checks
  // Telemetry: report_ holds one report's frames in send order (sized at init, refilled at each snapshot).
  std::vector<Pending> report_;
  ReportPacer pacer_;
  std::int64_t report_period_ns_ = 0;  // 0: no reports
  std::int64_t first_tick_ns_ = 0;
  std::int64_t next_report_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  bool ticked_ = false;
  bool report_active_ = false;
  std::uint8_t hb_counter_ = 0;
  std::uint8_t sf_counter_ = 0;
  std::uint8_t mp_counter_ = 0;
  std::uint32_t break_samples_ = 0;  // a resync's break: max_order * max_m missing samples
  std::int64_t full_scale_counts_ = 0;  // [sensor] full_scale_rad_s in counts; 0: no check
  std::int64_t max_step_counts_ = 0;    // [sensor] max_step_rad_s in counts; 0: no check
  std::vector<std::string> log_;
  std::uint64_t log_dropped_ = 0;
  std::size_t push_batch_ = kPushBatchMax;
};

// Live estimate -> confidence interval of the true value (used by Monitor; exposed for tests).
// sf: chi-square interval (NIST SP 1065 Eq. 45) with the Greenhall-Riley EDF for noise type `alpha`
// (core/stats); mean: normal interval with count / (order * m) effective terms (disjoint spans, conservative).
health::Interval sf_interval(double sf, std::uint64_t count, unsigned order, std::uint32_t m, std::uint32_t decimation,
                             int alpha, double confidence);
health::Interval mean_interval(double mean, double var, std::uint64_t count, unsigned order, std::uint32_t m, double confidence);

}  // namespace driftwatch::firmware
