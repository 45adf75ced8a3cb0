// Offline replay: a `candump -L` log of the sensor's frames through exactly the deployed monitor, no CAN.
//
//   driftwatch --config FILE --replay LOG     (LOG "-" = standard input)
//
// Time is the log's: every frame is handed to Monitor::on_frame() at its timestamp, and the wall-clock tick
// runs on the grid first frame + k * tick_period_s, each tick before the first frame stamped at or after it
// (one more after the last frame, so the last block's verdicts are published). Frames pass the same filter
// as the daemon's socket (input_filter(): the native-rate or ARI PGNs; RTR frames never match) and count
// like received frames. Every frame the daemon would send (health, heartbeat, telemetry) is written to `out`
// as a candump -L line stamped with its tick's time on the configured interface; the rare-event log lines
// and, at the end, the status text (Monitor::status_text(), the same key=value lines as the status file) go
// to `err`. Not used: the state file, the status file, the GPIO line.
//
// Bad input: a line that is not a classic CAN frame (candump's error frames, CAN FD, DROPCOUNT lines, garbage)
// or a timestamp earlier than the previous line's stops the replay with "LOG:LINE: reason" and exit code 1;
// the frames before it have been replayed and their output written. Empty lines are skipped.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "config.hpp"
#include "model/components.hpp"
#include "reference_model.hpp"

namespace driftwatch::firmware {

// The daemon's receive filter: the frames of this configuration's input format (J1939 PGN, any priority
// and source address), extended data frames only.
struct InputFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // bits of the 29-bit id that must equal `id`'s
};
InputFilter input_filter(const DaemonConfig& config);
bool passes(const InputFilter& f, std::uint32_t id, bool extended, bool rtr);

// Returns the process exit code: 0, or 1 after a message on `err` (bad log line, monitor init error).
int replay_candump(const DaemonConfig& config, const model::Params& reference, const ReferenceQuality* quality,
                   std::istream& log, const std::string& log_name, std::ostream& out, std::ostream& err);

}  // namespace driftwatch::firmware
