#include "event_loop.hpp"

#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace driftwatch::hal {

EventLoop::~EventLoop() {
  if (epfd_ >= 0) ::close(epfd_);
}

bool EventLoop::open() {
  epfd_ = ::epoll_create1(EPOLL_CLOEXEC);
  return epfd_ >= 0;
}

bool EventLoop::add(int fd, int tag) {
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(tag)) << 32U) | static_cast<std::uint32_t>(fd);
  return ::epoll_ctl(epfd_, EPOLL_CTL_ADD, fd, &ev) == 0;
}

bool EventLoop::remove(int fd) { return ::epoll_ctl(epfd_, EPOLL_CTL_DEL, fd, nullptr) == 0; }

int EventLoop::wait(ReadyFd* out, std::size_t capacity, int timeout_ms) {
  epoll_event evs[kMaxReady];
  const int max = static_cast<int>(capacity < kMaxReady ? capacity : kMaxReady);
  const int n = ::epoll_wait(epfd_, evs, max, timeout_ms);
  if (n < 0) return errno == EINTR ? 0 : -1;
  for (int i = 0; i < n; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    out[idx].tag = static_cast<int>(static_cast<std::uint32_t>(evs[idx].data.u64 >> 32U));
    out[idx].readable = (evs[idx].events & EPOLLIN) != 0U;
    out[idx].error = (evs[idx].events & (EPOLLERR | EPOLLHUP)) != 0U;
  }
  return n;
}

PeriodicTimer::~PeriodicTimer() {
  if (fd_ >= 0) ::close(fd_);
}

bool PeriodicTimer::open(std::int64_t period_ns) {
  fd_ = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd_ < 0) return false;
  itimerspec its{};
  its.it_interval.tv_sec = static_cast<time_t>(period_ns / 1'000'000'000);
  its.it_interval.tv_nsec = static_cast<long>(period_ns % 1'000'000'000);
  its.it_value = its.it_interval;
  return ::timerfd_settime(fd_, 0, &its, nullptr) == 0;
}

std::uint64_t PeriodicTimer::read() {
  std::uint64_t expirations = 0;
  if (::read(fd_, &expirations, sizeof(expirations)) != static_cast<ssize_t>(sizeof(expirations))) return 0;
  return expirations;
}

SignalFd::~SignalFd() {
  if (fd_ >= 0) ::close(fd_);
}

bool SignalFd::open() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  sigaddset(&set, SIGUSR1);
  if (::sigprocmask(SIG_BLOCK, &set, nullptr) != 0) return false;
  fd_ = ::signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
  return fd_ >= 0;
}

int SignalFd::read() {
  signalfd_siginfo info{};
  if (::read(fd_, &info, sizeof(info)) != static_cast<ssize_t>(sizeof(info))) return 0;
  return static_cast<int>(info.ssi_signo);
}

}  // namespace driftwatch::hal
