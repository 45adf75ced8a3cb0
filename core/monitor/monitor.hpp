// The whole monitor of one gyro (1..3 axes): sensor frames in, per-axis pipeline (sequence policy, estimator,
// confidence intervals, attribution inputs, health rules), health / heartbeat / telemetry frames out through a
// callback. The daemon (firmware/) wires it to SocketCAN, epoll, the GPIO line and the state file; the
// bare-metal image (firmware/baremetal) to a recorded frame stream; tests drive it with frames and injected
// time. No heap, no exceptions, no I/O, no clock reads: time arrives as an argument (ns of any monotonic
// clock), frames leave through FrameSink, rare events are kept as values (events()) for the caller to log.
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
//   |rate| beyond [sensor] full_scale_rad_s           -> implausible: dropped, counted, reported as an event
//   a step from the last sample beyond max_step_rad_s -> held like a far sequence (below); the next frame
//       confirms it when it continues the sequence and lies within max_step_rad_s per sample of the held one
//       (a real step of the rate), otherwise the held frame is implausible: dropped, counted, reported as an event
//   the sequence of a recent frame (within SequenceTracker::kWindow) with another value or status
//                                                     -> integrity fault: dropped, counted in `integrity`, reported as an event,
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
//       `resyncs`, reported as an event (events()), one lost sample for the monitor, and a break of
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
//
// Storage (caller-owned, kStorageAlign-aligned, never moved while the monitor lives):
//   storage_bytes(config, reference) = axes * round16(sf::Estimator::state_bytes(ec))
//                                      + report_frames * sizeof(ReportFrame)
//   ec: rate counts, N = 1..max(2, highest telemetry order), octave ladder 1..max_m, overlap_p,
//   live_window_points; report_frames: model parameters of the reference (per axis, when model_params) plus
//   axes * windows * orders * levels SF frames (0 without telemetry). Plus sizeof(Monitor) for the object
//   itself (three Axis slots whatever `axes` is). Figures for the daemon's defaults (3 axes, max_m 4096,
//   N = 1..2, full overlap, W = 8192, telemetry of D^1, D^2 both windows, a reference with arw and rrw):
//   storage_bytes() = 212 352 B, sizeof(Monitor) = 42 624 B on x86-64 (three 1 024-sample push buffers; 23 968 B
//   on the M4 with 256-sample ones; 17 520 B of storage for the M4 image's configuration, docs/benchmarks.md).
//
// Cost per frame: a sample's share of one push_block() (sf/estimator.hpp) plus O(1) for decoding, the
// sequence policy and the health monitor's counters; every block_samples samples of an axis one evaluation
// (five estimate readouts, their EDF and chi-square quantiles, level-shift runs: O(n k), level_shift.hpp);
// per tick O(axes) plus the due telemetry frames. The common frame (the next sequence after the newest, nothing
// held, a plain sample within full scale and max_step of the last, no recent frame for its sequence) is read by a
// lean decode (identifier pattern, CRC-8, three fields from one load) and taken by take_next(): what on_native()
// would do with it, without the checks that cannot fire. Measured (callgrind, g++ 12 -O3, x86-64): on_frame()
// 181 instructions per frame inclusive, evaluations included: the lean decode about 35, the frame's own path
// (sequence policy, health monitor's step, block buffer) about 58, push_block() 73, the evaluations 14
// (scripts/bench-replay.sh: the difference of 60 s and 120 s of driftwatch --replay at the daemon's defaults,
// 3 axes x 1 kHz); Cortex-M4 (arm-none-eabi-gcc 12 -Os, qemu -icount): 2 592 per frame for the whole pipeline on
// the recorded golden stream (firmware/baremetal monitor_cm4, docs/benchmarks.md).
//
// Limits: every counter is 64-bit (585 000 years of frames at 1 MHz); the estimator's own horizon is stated in
// sf/estimator.hpp; a socket read's batch is any length (on_frames() takes its frames in order, one time).
#pragma once

#include <cstddef>
#include <cstdint>

#include "health/axis_monitor.hpp"
#include "health/bus_monitor.hpp"
#include "model/components.hpp"
#include "model/structure_function.hpp"
#include "monitor/config.hpp"
#include "monitor/publish_grid.hpp"
#include "monitor/report_pacer.hpp"
#include "protocol/can_frame.hpp"
#include "protocol/native.hpp"
#include "protocol/sequence.hpp"
#include "protocol/telemetry.hpp"
#include "sf/estimator.hpp"
#include "sf/readout.hpp"
#include "stats/interval.hpp"

// Valid samples buffered per axis (Monitor::kPushBatchMax): one evaluation block (block_samples = 1000 by
// default) goes into the estimator as one push_block() on a host; the bare-metal build sets 256 (2 KiB per axis).
#ifndef DRIFTWATCH_MONITOR_PUSH_BATCH
#define DRIFTWATCH_MONITOR_PUSH_BATCH 1024
#endif

namespace driftwatch::monitor {

struct Counters {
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

// Why init() refused a configuration; the fields after `status` say what and where (the daemon turns them
// into one message naming the key).
enum class InitStatus : std::uint8_t {
  kOk = 0,
  kAxes,              // axes outside 1..kMaxAxes
  kPublishPeriod,     // publish_period_s outside 0..kMaxPeriodS (value)
  kTelemetryPeriod,   // telemetry.period_s outside 0..kMaxPeriodS (value)
  kTickPeriod,        // tick_period_s outside (0, kMaxPeriodS] (value)
  kEstimatorConfig,   // sf::Estimator::validate refused (estimator)
  kReferenceSf,       // the reference's D^2 at a check's tau failed (check, tau_s, model_status)
  kNoNoise,           // checks whose reference has no noise at their tau (no_noise_mask: bit 0 arw, 1 bi, 2 rrw)
  kModelParamRange,   // a reference parameter beyond binary32 (component, param, value)
  kTelemetryRate,     // a report needs more than max_frames_per_s (report_frames, value = frames/s needed)
  kStorage,           // storage too small or misaligned (report_frames = bytes needed)
  kEstimatorInit,     // sf::Estimator::init refused (estimator)
  kAlreadyInitialised,  // init() is once per object (a new configuration takes a new Monitor)
};

struct InitResult {
  InitStatus status = InitStatus::kOk;
  sf::ConfigStatus estimator = sf::ConfigStatus::kOk;
  model::SfStatus model_status = model::SfStatus::kOk;
  const char* check = "";         // "arw", "bias_instability" or "rrw"
  double tau_s = 0.0;
  double value = 0.0;
  unsigned no_noise_mask = 0;
  std::size_t component = 0;
  std::size_t param = 0;
  std::size_t report_frames = 0;
  [[nodiscard]] bool ok() const { return status == InitStatus::kOk; }
};

// A rare input event, kept for the caller's log (the daemon prints one line per event).
enum class EventKind : std::uint8_t {
  kConflict,     // a frame repeating a sequence with another value or status: `sequence`, `value_counts`,
                 // `status_bits` (saturated 1, invalid 2, initialising 4), `why` = what it conflicts with
  kImplausible,  // `sequence`, `value_counts`, `why`
  kResync,       // `newest` -> `sequence`, `back` or ahead by `distance`, confirmed by `next`, a break of
                 // `break_samples`
  kOutlier,      // `sequence` dropped, `newest`, `next`
};

struct Event {
  EventKind kind = EventKind::kOutlier;
  unsigned axis = 0;
  std::uint32_t sequence = 0;
  std::int32_t value_counts = 0;
  unsigned status_bits = 0;
  const char* why = "";  // a string literal
  std::uint32_t newest = 0;
  std::uint32_t next = 0;
  bool back = false;
  std::uint32_t distance = 0;
  std::uint32_t break_samples = 0;
};

// Frames out: called for every frame the monitor sends, in send order, from tick() only.
using FrameSink = void (*)(void* context, const protocol::CanFrame& frame);

// One frame of a telemetry report: a model parameter or an SF estimate (its counter is set when sent).
struct ReportFrame {
  bool model = false;
  protocol::ModelParam mp{};
  protocol::SfTelemetry sf{};
};

class Monitor {
 public:
  // A frame ahead of the newest by this many or more, or behind it beyond SequenceTracker::kWindow, needs
  // confirmation; the confirming frame must be ahead of it by 1 .. kConfirmSpan.
  static constexpr std::uint32_t kConfirmSpan = protocol::SequenceTracker::kWindow;
  // The longest confirmed jump taken as a gap (65.5 s at 1 kHz); beyond it a resync.
  static constexpr std::uint32_t kMaxGapSamples = 1U << 16;
  // Resuming from a persisted state: the longest gap pushed into the estimator (the rest only counted).
  static constexpr std::uint32_t kMaxGapPush = 1U << 20;
  // Valid samples buffered per axis before one push_block() into its estimator (a full buffer, or any read of
  // the estimator: evaluation, tick, telemetry, state export, status, gaps, resyncs, other sample states).
  static constexpr std::size_t kPushBatchMax = DRIFTWATCH_MONITOR_PUSH_BATCH;
  // Rare events kept until take_events(); more are only counted (events_dropped()).
  static constexpr std::size_t kMaxEvents = 8;
  static constexpr std::size_t kStorageAlign = sf::Estimator::kStorageAlign;

  Monitor() = default;
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  // Bytes of caller storage init() needs for this configuration (formula above); 0 when the estimator
  // configuration is invalid (init() then says why).
  static std::size_t storage_bytes(const Config& config, const model::Params& reference);
  // Frames per report (model + SF) for this configuration; 0 when telemetry is off.
  static std::size_t report_frame_count(const Config& config, const model::Params& reference);

  // Checks the configuration against the reference model and takes `storage` (storage_bytes(), aligned to
  // kStorageAlign). `quality` (optional) marks poorly constrained parameters in the model-parameter frames;
  // `sink` (optional) receives every frame sent. Nothing is sent from init(). Once per object: a refused
  // configuration leaves the monitor without axes (every call below is then a no-op or reports nothing).
  [[nodiscard]] InitResult init(const Config& config, const model::Params& reference, const ReferenceQuality* quality,
                                void* storage, std::size_t storage_size, FrameSink sink, void* sink_context);

  // Frames in: one received frame, or a batch received together (one socket read) at one time.
  void on_frame(const protocol::CanFrame& frame, std::int64_t now_ns);
  void on_frames(const protocol::CanFrame* frames, std::size_t n, std::int64_t now_ns) {
    for (std::size_t i = 0; i < n; ++i) on_frame(frames[i], now_ns);
  }
  // Samples per push_block(), 1 .. kPushBatchMax (the default); 0 sends each sample through push() at once,
  // the reference the buffered path is tested against (every output and the state bytes are the same).
  void set_push_batch(std::size_t samples);
  void on_error_frame(std::uint32_t error_class, std::uint8_t crtl_detail) { bus_.on_error_frame(error_class, crtl_detail); }
  void on_socket_drops(std::uint64_t n);
  // Forgets every axis's estimates (live and cumulative windows); sequence tracking, sample indices,
  // counters and flags are kept.
  void reset_estimates();
  void set_link(bool up) { bus_.set_link(up); }
  // Wall-clock tick: silence, bus, publishing (health frames, then heartbeat and telemetry).
  void tick(std::int64_t now_ns);

  // The per-axis accessors below take axis < axes().
  // Healthy overall (every axis nominal): drives the GPIO line.
  bool healthy() const;
  health::AxisFlags flags(unsigned axis) const { return axes_[axis].monitor.flags(); }
  health::Level bus_verdict() const { return bus_.verdict(); }
  unsigned axes() const { return axis_count_; }
  const Counters& counters() const { return counters_; }
  // Frames held for confirmation of a sequence jump (at most one per axis; see above).
  unsigned held_frames() const;
  std::uint64_t axis_samples(unsigned axis) const { return axes_[axis].samples + axes_[axis].health_n; }
  std::int64_t axis_next_index(unsigned axis) const { return next_index_of(axes_[axis]); }
  // Samples the axis's estimator has taken (pending ones flushed first).
  std::uint64_t estimator_samples(unsigned axis) const;
  // The reference values and the last observation (for logs and tests).
  const health::Reference& reference(unsigned axis) const { return axes_[axis].monitor.reference(); }
  const health::ModelObservation& last_observation(unsigned axis) const { return axes_[axis].last_obs; }
  // The last evaluation's long-tau expectations, level shifts included (for logs and tests).
  const health::AttributedReference& attributed(unsigned axis) const { return axes_[axis].monitor.attributed(); }

  // State persistence, per axis: the estimator bytes (sf::Estimator::export_state) and the sample counters.
  std::size_t estimator_state_bytes(unsigned axis) const;
  std::size_t export_estimator(unsigned axis, unsigned char* out, std::size_t capacity) const;
  // Checks field by field (sf::Estimator::check_state) without taking anything.
  sf::StateStatus check_estimator(unsigned axis, const unsigned char* data, std::size_t n) const;
  // Takes the bytes (checked first); false leaves the axis as it was.
  bool import_estimator(unsigned axis, const unsigned char* data, std::size_t n);
  // After an import: the persisted sample index and count (the level-shift baseline restarts).
  void resume_axis(unsigned axis, std::int64_t next_index, std::uint64_t samples);

  // Rare events since the last take_events(), oldest first, at most kMaxEvents.
  std::size_t event_count() const { return event_count_; }
  const Event& event(std::size_t i) const { return events_[i]; }
  std::uint64_t events_dropped() const { return events_dropped_; }
  void clear_events() {
    event_count_ = 0;
    events_dropped_ = 0;
  }

  // The heartbeat's mode, by precedence: starting (no sample since init), fault (a data flag of some axis at
  // fault: frames_lost, silent, stuck, saturation, bus_errors), degraded input (such a flag degraded), warming
  // up (an axis's estimator holds fewer than live_window_points angle points), monitoring.
  protocol::MonitorMode mode() const;
  std::size_t report_frames() const { return report_size_; }
  const ReportPacer& pacer() const { return pacer_; }

 private:
  static constexpr std::uint32_t kNoFastPath = 0xFFFFFFFFU;  // never a 24-bit sequence
  struct Axis {
    unsigned index = 0;
    // Valid samples wait in `pending` and go into the estimator by push_block() (byte-identical to push() per
    // sample, a fraction of the cost) when it is full and before anything else touches the estimator: every
    // access goes through est(), so nothing ever sees the estimator without the samples already taken.
    mutable sf::Estimator estimator;
    mutable std::int64_t pending[kPushBatchMax];
    mutable std::size_t pending_n = 0;
    std::size_t batch = kPushBatchMax;  // 0: every sample through push() at once
    void flush() const {
      if (pending_n == 0U) return;
      estimator.push_block(pending, pending_n);
      pending_n = 0;
    }
    sf::Estimator& est() const {
      flush();
      return estimator;
    }
    void take_valid(std::int64_t counts) {
      if (batch == 0U) {
        estimator.push(counts, sf::SampleStatus::kValid);
        return;
      }
      take_buffered(counts);
    }
    void take_buffered(std::int64_t counts) {  // batch >= 1
      pending[pending_n++] = counts;
      if (pending_n >= batch) flush();
    }
    protocol::SequenceTracker sequence;
    // The sequence a frame must carry to take the common path (take_next()): the newest + 1 while nothing is
    // held and the newest frame is also the step check's base; kNoFastPath otherwise, and always with batch 0
    // (every frame through on_native(): the per-sample reference the common path is tested against).
    // Refreshed after every frame on_native() judges, at resume_axis() and set_push_batch().
    std::uint32_t fast_next = kNoFastPath;
    // Frames take_next() took that `sequence` has not been told of: unsynced + health_n (modulo 2^32; the
    // samples still in health_raw are counted when the batch is taken). Each one the newest + 1, so the tracker
    // takes them at once (sync_sequence()) before on_native() reads it, and once at least kSyncSpan are due
    // (checked when a health batch is taken: at most kSyncSpan + kHealthBatch - 1 wait).
    std::uint32_t unsynced = 0;
    bool held = false;           // a frame with a far sequence or a far step waits for the next frame's confirmation
    bool held_for_step = false;  // held because of its value, not its sequence
    protocol::NativeSample held_sample;
    std::int64_t held_ns = 0;
    // The frames taken most recently, by sequence modulo kWindow: a repeated sequence within the tracker's
    // window is compared with what was taken for it (sequences further back are stale and dropped anyway).
    struct Recent {
      std::uint32_t sequence = kNoFastPath;  // kNoFastPath: no frame taken for this slot
      std::uint32_t payload = 0;             // payload_of()
    };
    Recent recent[protocol::SequenceTracker::kWindow];
    bool have_last = false;  // a valid sample taken since the start or the last resync: the step check's base
    protocol::NativeSample last;
    health::AxisMonitor monitor;
    // Samples of the common path (take_next()) wait here for the health monitor's run bookkeeping, taken in one
    // on_samples() when full, at the block's end (until_block: samples to it, these included) and before
    // anything else reaches the monitor's sample state (another sample, a tick, an evaluation).
    static constexpr std::size_t kHealthBatch = 64;
    std::int64_t health_raw[kHealthBatch];
    std::size_t health_n = 0;
    std::int64_t health_ns = 0;  // the newest one's time
    std::uint32_t until_block = 1;
    health::ModelObservation last_obs;
    // The cumulative sums at the bias_instability and rrw checks at the last evaluation (level shifts: each
    // block's increments are the difference); none after init or a resume.
    sf::RawEstimate shift_prev[2];
    bool shift_prev_valid = false;
    std::int64_t next_index = -1;  // less the samples still in health_raw (next_index_of() adds health_n)
    std::uint64_t samples = 0;  // samples taken, less those still in health_raw (axis_samples() adds health_n)
    bool dirty = true;
    std::uint8_t counter = 0;
  };

  void push_sample(Axis& a, std::int64_t counts, sf::SampleStatus status, bool saturated, std::int64_t now_ns);
  void on_frame_judged(const protocol::CanFrame& frame, std::int64_t now_ns);
  bool takes_next(const Axis& a, std::uint32_t sequence, std::int32_t counts) const;
  void take_next(Axis& a, std::uint32_t sequence, std::int32_t counts, std::int64_t now_ns);
  void take_next_due(Axis& a, bool full, bool block_end);
  static void refresh_fast_path(Axis& a);
  static constexpr std::uint32_t kSyncSpan = 4096;
  static void sync_sequence(Axis& a);
  static void flush_health(Axis& a) {
    (void)a.monitor.on_samples(a.health_raw, a.health_n, a.health_ns);  // never the block's end: until_block >= 1
    a.unsynced += static_cast<std::uint32_t>(a.health_n);
    a.samples += a.health_n;
    a.next_index += static_cast<std::int64_t>(a.health_n);
    a.health_n = 0;
  }
  // The sample index after the newest taken: next_index less the samples still in health_raw, plus those.
  static std::int64_t next_index_of(const Axis& a) { return a.next_index + static_cast<std::int64_t>(a.health_n); }
  void on_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns);
  void judge_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns);
  void take_native(Axis& a, const protocol::NativeSample& s, std::int64_t now_ns, bool resync);
  bool beyond_full_scale(const protocol::NativeSample& s) const;
  bool steps_too_far(const protocol::NativeSample& from, const protocol::NativeSample& to, std::uint32_t samples) const;
  static bool conflicts(const Axis& a, const protocol::NativeSample& s);
  void integrity_fault(Axis& a, const protocol::NativeSample& s, const char* against);
  void implausible(Axis& a, const protocol::NativeSample& s, const char* why);
  static std::uint32_t newest_sequence(const Axis& a);
  void note(const Event& e);
  void evaluate(Axis& a);
  void publish(Axis& a);
  sf::Scale scale() const;
  void send(const protocol::CanFrame& f) {
    if (sink_ != nullptr) sink_(sink_context_, f);
  }
  void send_heartbeat(std::int64_t now_ns);
  void snapshot_report();
  void send_report_frame(std::size_t i);
  void telemetry_tick(std::int64_t now_ns);

  Config config_{};
  FrameSink sink_ = nullptr;
  void* sink_context_ = nullptr;
  Axis axes_[kMaxAxes];
  unsigned axis_count_ = 0;
  health::BusMonitor bus_;
  Counters counters_;
  std::uint32_t m_list_[32] = {};
  std::size_t m_count_ = 0;
  std::int64_t publish_period_ns_ = 100'000'000;
  PublishGrid publish_grid_;  // the periodic health frames' instants (publish_grid.hpp)
  int check_alpha_[3] = {0, -1, -2};  // noise type assumed by the EDF of the arw, bias_instability, rrw checks
  // The last chi-square quantiles of each of those checks (stats::sf_interval): the axes evaluate in step, so
  // the second and third axis find the first one's (same count, same EDF). From chi2_quantile_fast() (set at
  // init): the EDF changes at nearly every block, and an exact quantile costs ~10 CDF evaluations.
  stats::ChiQuantiles check_quantiles_[3];
  struct CheckEdf {
    std::uint64_t count = 0;
    std::uint32_t decimation = 0;
    bool valid = false;
    double value = 0.0;
  };
  CheckEdf check_edf_[3];  // the last EDF of each check, by (count, decimation)
  // Telemetry: report_ holds one report's frames in send order (in the caller's storage, refilled at each
  // snapshot).
  ReportFrame* report_ = nullptr;
  std::size_t report_size_ = 0;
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
  std::uint32_t break_samples_ = 0;     // a resync's break: max_order * max_m missing samples
  std::int64_t full_scale_counts_ = 0;  // full_scale_rad_s in counts; 0: no check
  std::int64_t max_step_counts_ = 0;    // max_step_rad_s in counts; 0: no check
  // The common path's bounds as one unsigned compare each: |v| <= full scale iff v + fs <= 2 fs (unsigned),
  // |step| <= max step iff step + ms <= 2 ms; all ones when the check is off.
  std::uint64_t full_scale_span_ = ~std::uint64_t{0};
  std::uint64_t max_step_span_ = ~std::uint64_t{0};
  // The common frame's identifier: ((id ^ fast_id_) & fast_id_mask_) == 0 for a native rate frame of ours.
  std::uint32_t fast_id_ = 0xFFFFFFFFU;
  std::uint32_t fast_id_mask_ = 0xFFFFFFFFU;
  Event events_[kMaxEvents];
  std::size_t event_count_ = 0;
  std::uint64_t events_dropped_ = 0;
  std::size_t push_batch_ = kPushBatchMax;
  bool init_called_ = false;
};

}  // namespace driftwatch::monitor
