// driftwatch: the drift-health daemon. Reads sensor frames from SocketCAN, keeps per-axis structure-function
// estimates, compares them with a reference model and publishes health frames; drives the health GPIO line;
// persists its state. Usage: driftwatch --config FILE [--check-config | --replay LOG]
// (--replay: a candump -L log through the same monitor, no CAN; firmware/replay.hpp).
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdarg>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "can_socket.hpp"
#include "cli/argv.hpp"
#include "driftwatch_version.hpp"
#include "config.hpp"
#include "event_loop.hpp"
#include "health_line.hpp"
#include "monitor.hpp"
#include "period.hpp"
#include "protocol/pgn.hpp"
#include "regular_file.hpp"
#include "reference_model.hpp"
#include "replay.hpp"
#include "state_file.hpp"

namespace {

using namespace driftwatch;

void log(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void log(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  std::fprintf(stderr, "driftwatch: [%lld.%03ld] %s\n", static_cast<long long>(ts.tv_sec), ts.tv_nsec / 1000000L, buf);
  std::fflush(stderr);
}

// systemd's notify protocol (sd_notify without libsystemd): one datagram to $NOTIFY_SOCKET.
void sd_notify(const char* msg) {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || *path == '\0') return;
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::size_t n = std::strlen(path);
  if (n < sizeof(addr.sun_path)) {
    std::memcpy(addr.sun_path, path, n);
    if (addr.sun_path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
    (void)::sendto(fd, msg, std::strlen(msg), MSG_NOSIGNAL, reinterpret_cast<sockaddr*>(&addr),
                   static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n));
  }
  ::close(fd);
}

enum Tag : int { kTagCan = 1, kTagTimer = 2, kTagSignal = 3 };

hal::CanSocketConfig socket_config(const firmware::DaemonConfig& c) {
  hal::CanSocketConfig sc;
  (void)hal::set_ifname(sc, c.iface.c_str());
  // J1939 PGN filters regardless of priority and source address; the replay applies the same one.
  const firmware::InputFilter in = firmware::input_filter(c);
  sc.filters[0] = hal::CanFilter{in.id, in.mask, true};
  sc.filter_count = 1;
  sc.error_mask = hal::kDefaultErrorMask;
  sc.rcvbuf_bytes = c.rcvbuf_bytes;
  return sc;
}

int run(const firmware::DaemonConfig& config, bool check_only) {
  model::Params reference;
  firmware::ReferenceQuality quality;
  const std::string merr = firmware::load_reference_model(config.model_file, reference, &quality);
  if (!merr.empty()) {
    log("%s", merr.c_str());
    return 1;
  }
  hal::CanSocket can;
  firmware::Monitor monitor;
  const std::string ierr = monitor.init(config, reference, [&can](const protocol::CanFrame& f) {
    (void)can.send(f.id, f.extended, f.data, f.dlc);
  }, &quality);
  if (!ierr.empty()) {
    log("config: %s", ierr.c_str());
    return 1;
  }
  if (config.telemetry.period_s > 0.0)
    log("telemetry: heartbeat 1 Hz; a report of %zu frames (SF and model) every %g s = %.2f frames/s (cap %g)",
        monitor.report_frames(), config.telemetry.period_s, static_cast<double>(monitor.report_frames()) / config.telemetry.period_s,
        config.telemetry.max_frames_per_s);
  else
    log("telemetry: heartbeat 1 Hz; SF reports off ([telemetry] period_s = 0)");
  // Before anything could block or be overwritten: the state path must be absent, empty or a state file.
  if (!config.state_file.empty()) {
    const std::string se = firmware::check_state_target(config.state_file);
    if (!se.empty()) {
      log("[state] file: %s", se.c_str());
      return 1;
    }
  }
  // The status file is replaced at every write: it must be absent or a regular file (never a FIFO or a device).
  if (!config.status_file.empty()) {
    const std::string se = firmware::check_replaceable(config.status_file);
    if (!se.empty()) {
      log("[log] status_file: %s", se.c_str());
      return 1;
    }
  }
  if (check_only) {
    log("configuration and model OK (%u axes at %g Hz on %s)", config.axes, config.rate_hz, config.iface.c_str());
    return 0;
  }

  // Resume from the persisted state; a bad file is reported and ignored, never trusted.
  if (!config.state_file.empty()) {
    std::vector<firmware::AxisState> st;
    bool missing = false;
    const std::string why = firmware::read_state_file(config.state_file, st, missing);
    if (missing) {
      log("state %s: none yet, starting fresh", config.state_file.c_str());
    } else if (!why.empty()) {
      log("state rejected, starting fresh: %s", why.c_str());
    } else {
      const std::string iw = monitor.import_state(st);
      if (!iw.empty()) {
        log("state rejected, starting fresh: %s: %s", config.state_file.c_str(), iw.c_str());
      } else if (config.reset_cumulative) {
        monitor.reset_estimates();
        log("state %s: sample indices resumed, estimates reset ([state] reset_cumulative)", config.state_file.c_str());
      } else {
        log("state %s: resumed %llu samples on axis 0", config.state_file.c_str(), static_cast<unsigned long long>(monitor.axis_samples(0)));
      }
    }
  }

  // The health line: optional; a missing chip or line is reported and the daemon runs on without it.
  std::unique_ptr<hal::HealthLine> line;
  if (!config.gpio_chip.empty()) {
    char why[256] = {};
    hal::GpioLineConfig gc;
    gc.chip = config.gpio_chip.c_str();
    gc.line = config.gpio_line.c_str();
    gc.active_low = config.gpio_active_low;
    line.reset(hal::open_gpio_health_line(gc, why, sizeof(why)));
    if (!line) {
      log("health line unavailable, running without it: %s", why);
      line = std::make_unique<hal::NullHealthLine>("unavailable");
    } else {
      log("health line: %s", line->describe());
    }
  } else {
    line = std::make_unique<hal::NullHealthLine>();
    log("health line: none configured");
  }
  hal::HealthLineDriver driver(*line, config.gpio_mode);
  driver.tick(false);

  hal::EventLoop loop;
  hal::PeriodicTimer timer;
  hal::SignalFd signals;
  if (!loop.open() || !signals.open() || !timer.open(firmware::period_ns(config.tick_period_s))) {
    log("cannot set up the event loop: %s", std::strerror(errno));
    return 1;
  }
  loop.add(timer.fd(), kTagTimer);
  loop.add(signals.fd(), kTagSignal);

  hal::Backoff backoff;
  const hal::CanSocketConfig sc = socket_config(config);
  hal::CanStatus st = can.open(sc);
  if (st == hal::CanStatus::kOk) {
    loop.add(can.fd(), kTagCan);
    log("listening on %s (%u axes, %s frames, %g Hz)", config.iface.c_str(), config.axes,
        config.input == firmware::InputFormat::kAri ? "J1939 ARI" : "native", config.rate_hz);
  } else {
    log("%s: cannot open CAN socket: %s; retrying", config.iface.c_str(), std::strerror(can.errno_value()));
    monitor.set_link(false);
    backoff.arm(hal::monotonic_ns());
  }
  sd_notify("READY=1");

  const std::int64_t start_ns = hal::monotonic_ns();
  std::int64_t next_state_ns = hal::monotonic_ns() + firmware::period_ns(config.state_period_s);
  std::int64_t next_status_ns = hal::monotonic_ns();
  std::int64_t next_watchdog_ns = 0;
  std::uint64_t seen_drops = 0;
  bool link_down = st != hal::CanStatus::kOk;
  bool was_healthy = false;
  auto save_state = [&](const char* why) {
    if (config.state_file.empty()) return;
    const std::string e = firmware::write_state_file(config.state_file, monitor.export_state());
    if (!e.empty())
      log("state not saved (%s): %s", why, e.c_str());
    else if (config.verbose)
      log("state saved (%s)", why);
  };
  // A failed status write is logged when its reason changes (not every period), and once when it recovers.
  std::string status_error;
  auto write_status = [&]() {
    if (config.status_file.empty()) return;
    std::string e = firmware::check_replaceable(config.status_file);
    if (e.empty()) {
      const std::string text = monitor.status_text();
      e = firmware::write_file_atomically(config.status_file, text.data(), text.size());
    }
    if (e != status_error) {
      if (!e.empty())
        log("status not written: %s", e.c_str());
      else
        log("status written again to %s", config.status_file.c_str());
      status_error = e;
    }
  };

  hal::ReadyFd ready[8];
  for (;;) {
    const int n = loop.wait(ready, 8, 1000);
    if (n < 0) {
      log("epoll_wait: %s", std::strerror(errno));
      return 1;
    }
    for (int i = 0; i < n; ++i) {
      const hal::ReadyFd& r = ready[static_cast<std::size_t>(i)];
      if (r.tag == kTagSignal) {
        const int sig = signals.read();
        if (sig == SIGUSR1) {
          // An operator's reset of the estimates (e.g. after a forged or faulty stretch reached the cumulative
          // window, which the state file would otherwise carry on for good).
          monitor.reset_estimates();
          log("SIGUSR1: estimates reset (live and cumulative windows); saving the state");
          save_state("SIGUSR1");
          continue;
        }
        if (sig == SIGHUP) {
          save_state("SIGHUP");
          write_status();
          continue;
        }
        if (sig != 0) {
          log("signal %d: saving state and exiting", sig);
          rusage ru{};
          getrusage(RUSAGE_SELF, &ru);
          const double user_s = static_cast<double>(ru.ru_utime.tv_sec) + static_cast<double>(ru.ru_utime.tv_usec) * 1e-6;
          const double sys_s = static_cast<double>(ru.ru_stime.tv_sec) + static_cast<double>(ru.ru_stime.tv_usec) * 1e-6;
          const double wall_s = static_cast<double>(hal::monotonic_ns() - start_ns) * 1e-9;
          log("cpu: user %.3f s + system %.3f s in %.3f s wall = %.1f %% of one core; %llu samples (%.2f us each)", user_s, sys_s,
              wall_s, 100.0 * (user_s + sys_s) / wall_s, static_cast<unsigned long long>(monitor.counters().samples),
              monitor.counters().samples > 0 ? 1e6 * (user_s + sys_s) / static_cast<double>(monitor.counters().samples) : 0.0);
          save_state("exit");
          write_status();
          driver.shutdown();
          return 0;
        }
      } else if (r.tag == kTagCan) {
        const std::int64_t now = hal::monotonic_ns();
        std::size_t drained = 0;
        for (int k = 0; k < 16; ++k) {
          hal::CanRx rx[hal::CanSocket::kMaxBatch];
          std::size_t got = 0;
          const hal::CanStatus rs = can.receive_batch(rx, hal::CanSocket::kMaxBatch, got);
          drained += got;
          if (got > 0 && link_down) {
            log("%s: receiving again", config.iface.c_str());
            link_down = false;
            monitor.set_link(true);
          }
          for (std::size_t j = 0; j < got; ++j) {
            if (rx[j].error_frame) {
              monitor.on_error_frame(rx[j].id, rx[j].data[1]);
              continue;
            }
            protocol::CanFrame f;
            f.id = rx[j].id;
            f.extended = rx[j].extended;
            f.dlc = rx[j].dlc;
            std::memcpy(f.data, rx[j].data, 8);
            monitor.on_frame(f, now);
          }
          if (rs == hal::CanStatus::kOk && got == hal::CanSocket::kMaxBatch) continue;
          if (rs == hal::CanStatus::kOk || rs == hal::CanStatus::kWouldBlock) break;
          if (rs == hal::CanStatus::kDown) {
            if (!link_down) log("%s: interface down; keeping the socket", config.iface.c_str());
            link_down = true;
            monitor.set_link(false);
            break;
          }
          if (rs == hal::CanStatus::kGone) {
            log("%s: interface gone; re-creating the socket with backoff", config.iface.c_str());
            link_down = true;
            monitor.set_link(false);
            backoff.reset();
            backoff.arm(now);
            break;
          }
          log("%s: receive: %s", config.iface.c_str(), std::strerror(can.errno_value()));
          break;
        }
        // Receive coalescing: after a short drain, let frames accumulate for rx_coalesce_s so that each
        // wake-up takes a batch (one recvmmsg instead of an epoll_wait + recvmsg per frame).
        if (drained < hal::CanSocket::kMaxBatch / 2 && config.rx_coalesce_s > 0.0) {
          timespec ts{};
          ts.tv_nsec = static_cast<long>(firmware::period_ns(config.rx_coalesce_s));
          nanosleep(&ts, nullptr);
        }
        const std::uint64_t drops = can.counters().rx_dropped;
        if (drops != seen_drops) {
          monitor.on_socket_drops(drops - seen_drops);
          seen_drops = drops;
        }
      } else if (r.tag == kTagTimer) {
        (void)timer.read();
        const std::int64_t now = hal::monotonic_ns();
        if (!can.is_open() && backoff.due(now)) {
          if (can.reopen() == hal::CanStatus::kOk) {
            loop.add(can.fd(), kTagCan);
            backoff.reset();
            seen_drops = can.counters().rx_dropped;
            log("%s: socket re-created", config.iface.c_str());
          } else {
            backoff.arm(now);
          }
        }
        monitor.tick(now);
        for (const std::string& event : monitor.take_log()) log("%s", event.c_str());
        const bool healthy = monitor.healthy();
        driver.tick(healthy);
        if (healthy != was_healthy && config.verbose) log("overall: %s", healthy ? "healthy" : "not healthy");
        was_healthy = healthy;
        if (now >= next_status_ns) {
          write_status();
          next_status_ns = now + firmware::period_ns(config.status_period_s);
        }
        if (now >= next_state_ns) {
          save_state("periodic");
          next_state_ns = now + firmware::period_ns(config.state_period_s);
        }
        if (now >= next_watchdog_ns) {
          sd_notify("WATCHDOG=1");
          next_watchdog_ns = now + 500'000'000;
        }
      }
    }
  }
}

// The offline replay (firmware/replay.hpp): the log from a file or standard input, frames out on stdout.
int run_replay(const firmware::DaemonConfig& config, const std::string& path) {
  model::Params reference;
  firmware::ReferenceQuality quality;
  const std::string merr = firmware::load_reference_model(config.model_file, reference, &quality);
  if (!merr.empty()) {
    std::fprintf(stderr, "driftwatch: %s\n", merr.c_str());
    return 1;
  }
  if (path == "-") return firmware::replay_candump(config, reference, &quality, std::cin, "<stdin>", std::cout, std::cerr);
  std::ifstream log(path);
  if (!log) {
    std::fprintf(stderr, "driftwatch: --replay %s: cannot open: %s\n", path.c_str(), std::strerror(errno));
    return 1;
  }
  return firmware::replay_candump(config, reference, &quality, log, path, std::cout, std::cerr);
}

const char* const kUsage =
    "usage: driftwatch --config FILE [--check-config | --replay LOG]   (--version)\n"
    "  -c, --config FILE  configuration file (INI or flat TOML; firmware/driftwatch.ini)\n"
    "  --check-config     validate the configuration and the model, then exit\n"
    "  --replay LOG       replay a candump -L log (- = stdin) through the monitor without CAN: the frames it\n"
    "                     would send on stdout (candump -L), the final status on stderr\n";

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  bool check_only = false;
  std::string replay_path;
  // The command line through common/cli, with the host tools' messages and codes (docs/exit-codes.md).
  try {
    cli::Option config = cli::value_option("--config", [&](const std::string& v) { config_path = v; });
    config.alias = "-c";
    cli::parse(argc, argv,
               {config, cli::flag_option("--check-config", [&] { check_only = true; }),
                cli::value_option("--replay", [&](const std::string& v) { replay_path = v; })});
    if (config_path.empty()) throw cli::UsageError("missing --config FILE");
  } catch (const cli::VersionRequest&) {
    std::printf("driftwatch %s\n", DRIFTWATCH_VERSION);
    return std::fflush(stdout) == 0 ? 0 : 1;
  } catch (const cli::UsageError& e) {
    if (e.what()[0] == '\0') {
      std::fputs(kUsage, stdout);
      return std::fflush(stdout) == 0 ? 0 : 1;
    }
    std::fprintf(stderr, "driftwatch: %s\n(driftwatch --help for usage)\n", e.what());
    return 2;
  }
  firmware::DaemonConfig config;
  const std::string err = firmware::load_config(config_path, config);
  if (!err.empty()) {
    log("%s", err.c_str());
    return 1;
  }
  try {
    if (!replay_path.empty() && !check_only) return run_replay(config, replay_path);
    return run(config, check_only);
  } catch (const std::exception& e) {
    log("fatal: %s", e.what());
    return 1;
  }
}
