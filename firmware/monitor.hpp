// The daemon's side of the monitor: core/monitor/monitor.hpp (the whole pipeline, frames in and out, no OS)
// with its storage on the heap, std::function for the frames out, and its results as the daemon's text:
// configuration errors naming the key, log lines of rare events, the status text, the state file's sections.
// main.cpp wires it to the SocketCAN socket, the epoll loop, the GPIO line and the state file; replay.cpp to a
// candump log; tests drive it with frames and injected time. What the pipeline does, in order, and its cost:
// core/monitor/monitor.hpp.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "config.hpp"
#include "monitor/monitor.hpp"
#include "protocol/can_frame.hpp"
#include "reference_model.hpp"
#include "state_file.hpp"

namespace driftwatch::firmware {

using MonitorCounters = monitor::Counters;
using monitor::kHeartbeatPeriodNs;
using monitor::kMinIndependentTerms;

class Monitor {
 public:
  using SendFn = std::function<void(const protocol::CanFrame&)>;
  static constexpr std::uint32_t kConfirmSpan = monitor::Monitor::kConfirmSpan;
  static constexpr std::uint32_t kMaxGapSamples = monitor::Monitor::kMaxGapSamples;
  static constexpr std::uint32_t kMaxGapPush = monitor::Monitor::kMaxGapPush;
  static constexpr std::size_t kPushBatchMax = monitor::Monitor::kPushBatchMax;
  static constexpr std::size_t kMaxLogLines = monitor::Monitor::kMaxEvents;

  Monitor();
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  // "" on success, else the reason naming the configuration key or the model value (an invalid model value
  // for a check, an estimator configuration error, a telemetry report that needs more than [telemetry]
  // max_frames_per_s). `quality` (optional) marks poorly constrained parameters in the model-parameter frames.
  std::string init(const DaemonConfig& config, const model::Params& reference, SendFn send,
                   const ReferenceQuality* quality = nullptr);

  void on_frame(const protocol::CanFrame& frame, std::int64_t now_ns) { core_->on_frame(frame, now_ns); }
  // The frames of one socket read, received at now_ns.
  void on_frames(const protocol::CanFrame* frames, std::size_t n, std::int64_t now_ns) { core_->on_frames(frames, n, now_ns); }
  void set_push_batch(std::size_t samples) { core_->set_push_batch(samples); }
  void on_error_frame(std::uint32_t error_class, std::uint8_t crtl_detail) { core_->on_error_frame(error_class, crtl_detail); }
  void on_socket_drops(std::uint64_t n) { core_->on_socket_drops(n); }
  // SIGUSR1 in the daemon, [state] reset_cumulative at start-up.
  void reset_estimates() { core_->reset_estimates(); }
  void set_link(bool up) { core_->set_link(up); }
  // Wall-clock tick (CLOCK_MONOTONIC ns): silence, bus, publishing.
  void tick(std::int64_t now_ns) { core_->tick(now_ns); }

  bool healthy() const { return core_->healthy(); }
  health::AxisFlags flags(unsigned axis) const { return core_->flags(checked(axis)); }
  unsigned axes() const { return core_->axes(); }
  const MonitorCounters& counters() const { return core_->counters(); }
  unsigned held_frames() const { return core_->held_frames(); }
  std::uint64_t axis_samples(unsigned axis) const { return core_->axis_samples(checked(axis)); }
  std::int64_t axis_next_index(unsigned axis) const { return core_->axis_next_index(checked(axis)); }
  const health::Reference& reference(unsigned axis) const { return core_->reference(checked(axis)); }
  const health::ModelObservation& last_observation(unsigned axis) const { return core_->last_observation(checked(axis)); }
  const health::AttributedReference& attributed(unsigned axis) const { return core_->attributed(checked(axis)); }

  std::vector<AxisState> export_state() const;
  // "" on success; otherwise nothing was taken and the reason is returned (wrong axis count, configuration
  // fingerprint mismatch in the estimator bytes).
  std::string import_state(const std::vector<AxisState>& state);

  // One line of counters, then one line per axis: flags and counters (for the status file and the log).
  std::string status_text() const;
  // Log lines of rare events (sequence resyncs, outlier, implausible and conflicting frames) since the last
  // call, at most kMaxLogLines (the rest only counted in the counters and in a final "... more" line).
  std::vector<std::string> take_log();

  protocol::MonitorMode mode() const { return core_->mode(); }
  // Frames per report (model + SF), fixed by the configuration; 0 when telemetry is off.
  std::size_t report_frames() const { return core_->report_frames(); }
  const monitor::ReportPacer& pacer() const { return core_->pacer(); }
  const monitor::Monitor& core() const { return *core_; }

 private:
  unsigned checked(unsigned axis) const;
  static void send_frame(void* self, const protocol::CanFrame& frame);
  struct FreeAligned {
    void operator()(unsigned char* p) const;
  };
  std::unique_ptr<monitor::Monitor> core_;
  std::unique_ptr<unsigned char[], FreeAligned> storage_;
  SendFn send_;
};

// The message init() returns for a refused configuration: the key or model value, and the problem.
std::string init_error_text(const monitor::InitResult& r, const DaemonConfig& config);

}  // namespace driftwatch::firmware
