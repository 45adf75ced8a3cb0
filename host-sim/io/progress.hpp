// Progress of a long host command on stderr: "driftlab explain: baseline band  40%", redrawn in place.
// For any run that may take more than ~2 s. Never written to stdout, so a command's output stays clean.
//
// Shown only when stderr is a terminal and the command was not given --quiet. The environment variable
// DRIFTWATCH_PROGRESS overrides the terminal test: "always" shows it on any stderr (tests check the format
// that way), "never" hides it. Format, one redraw: '\r' <prefix> ": " <stage> " " <percent, 3 wide> "%" ESC[K;
// finish() (also the destructor) clears the line. Redraws at most every 100 ms unless the stage changes.
// update() is thread-safe (Monte Carlo workers report from their own threads).
#pragma once

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace driftwatch::io {

class Progress {
 public:
  Progress(std::string prefix, bool quiet, std::FILE* out = stderr);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  bool enabled() const { return enabled_; }
  // `fraction` of `stage` done, in [0, 1] (clamped).
  void update(const std::string& stage, double fraction);
  void finish();

  // The decision alone (exported for tests): quiet, the DRIFTWATCH_PROGRESS value (nullptr: unset) and
  // whether the stream is a terminal.
  static bool decide(bool quiet, const char* env, bool is_terminal);

 private:
  std::string prefix_;
  std::FILE* out_;
  bool enabled_ = false;
  bool drawn_ = false;
  std::string stage_;
  int percent_ = -1;
  std::chrono::steady_clock::time_point last_{};
  std::mutex mutex_;
};

}  // namespace driftwatch::io
