// One epoll loop for the daemon: file descriptors tagged with a small integer, periodic timers on
// timerfd (CLOCK_MONOTONIC), and a signalfd for SIGTERM/SIGINT/SIGHUP/SIGUSR1. No heap, no threads.
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::hal {

struct ReadyFd {
  int tag = 0;
  bool readable = false;
  bool error = false;  // EPOLLERR / EPOLLHUP
};

class EventLoop {
 public:
  static constexpr std::size_t kMaxReady = 16;

  EventLoop() = default;
  ~EventLoop();
  EventLoop(const EventLoop&) = delete;
  EventLoop& operator=(const EventLoop&) = delete;

  bool open();  // false: errno says why
  bool add(int fd, int tag);
  bool remove(int fd);
  // Waits up to timeout_ms (-1: forever); returns how many entries of `out` were filled (0 on timeout or
  // EINTR, -1 on error).
  int wait(ReadyFd* out, std::size_t capacity, int timeout_ms);

 private:
  int epfd_ = -1;
};

// A periodic monotonic timer. read() returns the number of expirations since the last read (0 if none).
class PeriodicTimer {
 public:
  PeriodicTimer() = default;
  ~PeriodicTimer();
  PeriodicTimer(const PeriodicTimer&) = delete;
  PeriodicTimer& operator=(const PeriodicTimer&) = delete;

  bool open(std::int64_t period_ns);
  int fd() const { return fd_; }
  std::uint64_t read();

 private:
  int fd_ = -1;
};

// SIGTERM, SIGINT, SIGHUP and SIGUSR1 delivered through a signalfd (the signals are blocked for the process).
class SignalFd {
 public:
  SignalFd() = default;
  ~SignalFd();
  SignalFd(const SignalFd&) = delete;
  SignalFd& operator=(const SignalFd&) = delete;

  bool open();
  int fd() const { return fd_; }
  // The next pending signal number, 0 if none.
  int read();

 private:
  int fd_ = -1;
};

}  // namespace driftwatch::hal
