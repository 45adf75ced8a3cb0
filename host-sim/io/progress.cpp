#include "io/progress.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <unistd.h>

namespace driftwatch::io {

bool Progress::decide(bool quiet, const char* env, bool is_terminal) {
  if (quiet) return false;
  if (env != nullptr && std::strcmp(env, "always") == 0) return true;
  if (env != nullptr && std::strcmp(env, "never") == 0) return false;
  return is_terminal;
}

Progress::Progress(std::string prefix, bool quiet, std::FILE* out) : prefix_(std::move(prefix)), out_(out) {
  enabled_ = decide(quiet, std::getenv("DRIFTWATCH_PROGRESS"), out_ != nullptr && isatty(fileno(out_)) != 0);
}

Progress::~Progress() { finish(); }

void Progress::update(const std::string& stage, double fraction) {
  if (!enabled_) return;
  const double f = std::clamp(fraction, 0.0, 1.0);
  const int percent = static_cast<int>(f * 100.0);
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  const bool new_stage = stage != stage_;
  if (!new_stage && (percent == percent_ || now - last_ < std::chrono::milliseconds(100))) return;
  stage_ = stage;
  percent_ = percent;
  last_ = now;
  std::fprintf(out_, "\r%s: %s %3d%%\033[K", prefix_.c_str(), stage.c_str(), percent);
  std::fflush(out_);
  drawn_ = true;
}

void Progress::finish() {
  if (!enabled_) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (drawn_) {
    std::fputs("\r\033[K", out_);
    std::fflush(out_);
  }
  drawn_ = false;
  stage_.clear();
  percent_ = -1;
}

}  // namespace driftwatch::io
