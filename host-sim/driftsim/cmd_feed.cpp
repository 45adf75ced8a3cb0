// driftsim feed: synthesise gyro samples from a model and send them as sensor frames over SocketCAN.
//   driftsim feed --iface vcan0 --model MODEL.json [--rate HZ] [--axes N] (--duration S | --samples N)
//                 [--seed K] [--lsb RAD_S] [--format native|ari] [--speed X | --realtime] [--faults SPEC]
//                 [--faults-window START+LENGTH] [--anomaly MODEL2.json@START+LENGTH]... [--fault-log FILE]
// --anomaly (repeatable) adds the output of a second synthesiser (MODEL2, its own seed stream, started at
// START so a ramp starts from zero) to every axis for samples with START <= t < START + LENGTH (s): the way
// to inject gyro faults (an ARW increase, a ramp, a bias step) that recover afterwards.
// --faults-window limits the frame faults of --faults (drop, dup, reorder, corrupt, burst) to that window; the
// spec's silence and stuck windows apply as given. Without it the faults apply to the whole run.
// The fault log lists every injected fault that was sent, one per line: kind sample_index axis count.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_socket.hpp"
#include "cli/argv.hpp"
#include "cli/value.hpp"
#include "command.hpp"
#include "feed/fault_spec.hpp"
#include "feed/feeder.hpp"
#include "frame_sender.hpp"
#include "io/output_file.hpp"
#include "io/usage_error.hpp"
#include "modelio/model_file.hpp"
#include "sim/synth.hpp"

namespace {

using namespace driftwatch;

const char* const kUsage =
    "usage: driftsim feed --model MODEL.json (--duration S | --samples N) [--iface IF] [--rate HZ] [--axes N]\n"
    "                     [--seed K] [--lsb RAD_S] [--full-scale RAD_S] [--format native|ari]\n"
    "                     [--speed X | --realtime] [--faults SPEC] [--faults-window START+LENGTH]\n"
    "                     [--anomaly MODEL2.json@START+LENGTH]... [--fault-log FILE] [--quiet] [--persist]\n"
    "  --model F        model JSON (plain shape or driftlab fit --json), SI units\n"
    "  --duration S     seconds of data; or --samples N, samples per axis (exactly one of the two)\n"
    "  --iface IF       CAN interface (default vcan0)\n"
    "  --rate HZ        sample rate (default 1000); --axes N 1..3 (default 3); --seed K (default 1)\n"
    "  --lsb RAD_S      rate LSB, rad/s per count (default 1e-6); --full-scale RAD_S saturation (0, the\n"
    "                   default: the frame's int24 range)\n"
    "  --format F       native (default) or ari (J1939 ARI)\n"
    "  --speed X        times real time (default 1; 0 = as fast as possible); --realtime = --speed 1\n"
    "  --faults SPEC    frame faults, e.g. drop=0.001,corrupt=0.0005,silence=12+0.5,seed=7\n"
    "  --faults-window START+LENGTH  the frame faults only in this window (s)\n"
    "  --anomaly M@START+LENGTH      add model M's output in that window (repeatable)\n"
    "  --fault-log FILE the injected faults, one per line; --quiet: no summary on stderr\n"
    "  --persist        survive the interface going down or away (wait, re-create the socket, resend)\n";

model::Params read_model_file(const std::string& path) { return modelio::read_model_file(path).params; }

struct Anomaly {
  bool active = false;
  model::Params params;
  double start_s = 0.0;
  double length_s = 0.0;
  std::unique_ptr<sim::MultiSynth> synth;  // created at the window start
};

bool in_window(double t, double start_s, double length_s) { return t >= start_s && t < start_s + length_s; }

void parse_window(const std::string& opt, const std::string& spec, double& start_s, double& length_s) {
  const std::size_t plus = spec.find('+');
  if (plus == std::string::npos) throw std::invalid_argument(opt + " '" + spec + "': expected START+LENGTH (seconds)");
  try {
    start_s = std::stod(spec.substr(0, plus));
    length_s = std::stod(spec.substr(plus + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument(opt + " '" + spec + "': START and LENGTH must be numbers of seconds");
  }
  if (!(start_s >= 0.0) || !(length_s > 0.0) || !std::isfinite(start_s + length_s))
    throw std::invalid_argument(opt + " '" + spec + "': START must be >= 0 and LENGTH > 0 s");
}

Anomaly parse_anomaly(const std::string& spec) {
  Anomaly a;
  const std::size_t at = spec.rfind('@');
  if (at == std::string::npos) throw std::invalid_argument("--anomaly '" + spec + "': expected MODEL.json@START+LENGTH (seconds)");
  a.params = read_model_file(spec.substr(0, at));
  parse_window("--anomaly", spec.substr(at + 1), a.start_s, a.length_s);
  a.active = true;
  return a;
}

int feed_main(int argc, char** argv) {
  std::string iface = "vcan0", model_path, format = "native", faults, fault_log, faults_window;
  std::vector<std::string> anomaly_specs;
  double rate_hz = 1000.0, duration_s = 0.0, lsb = 1e-6, speed = 1.0, full_scale = 0.0;
  std::uint64_t samples = 0, seed = 1;
  unsigned axes = 3;
  bool realtime = false, quiet = false, persist = false, have_speed = false;
  auto opt = [](const char* name, cli::ValueHandler h) { return cli::value_option(name, std::move(h)); };
  cli::Option anomaly = opt("--anomaly", [&](const std::string& v) { anomaly_specs.push_back(v); });
  anomaly.repeatable = true;
  cli::parse(argc, argv, {
      opt("--iface", [&](const std::string& v) { iface = v; }),
      opt("--model", [&](const std::string& v) { model_path = v; }),
      opt("--rate", [&](const std::string& v) { rate_hz = cli::parse_positive("--rate", v); }),
      opt("--axes", [&](const std::string& v) { axes = static_cast<unsigned>(cli::parse_count("--axes", v, 3U)); }),
      opt("--duration", [&](const std::string& v) { duration_s = cli::parse_positive("--duration", v); }),
      opt("--samples", [&](const std::string& v) { samples = cli::parse_count("--samples", v, UINT64_MAX); }),
      opt("--seed", [&](const std::string& v) { seed = cli::parse_unsigned("--seed", v); }),
      opt("--lsb", [&](const std::string& v) { lsb = cli::parse_positive("--lsb", v); }),
      opt("--full-scale", [&](const std::string& v) { full_scale = cli::parse_non_negative("--full-scale", v); }),
      opt("--format", [&](const std::string& v) { format = cli::parse_choice("--format", v, {"native", "ari"}); }),
      opt("--speed", [&](const std::string& v) { speed = cli::parse_non_negative("--speed", v); have_speed = true; }),
      cli::flag_option("--realtime", [&] { realtime = true; }),
      opt("--faults", [&](const std::string& v) { faults = v; }),
      opt("--faults-window", [&](const std::string& v) { faults_window = v; }),
      anomaly,
      opt("--fault-log", [&](const std::string& v) { fault_log = v; }),
      cli::flag_option("--quiet", [&] { quiet = true; }),
      cli::flag_option("--persist", [&] { persist = true; }),
  });
  if (model_path.empty()) throw io::UsageError("missing --model MODEL.json");
  if ((duration_s > 0.0) == (samples > 0)) throw io::UsageError("give exactly one of --duration S and --samples N");
  if (realtime && have_speed) throw io::UsageError("give either --speed X or --realtime, not both");
  if (realtime) speed = 1.0;
  if (samples == 0) samples = static_cast<std::uint64_t>(std::llround(duration_s * rate_hz));

  {
    const model::Params params = read_model_file(model_path);
    std::vector<Anomaly> anomalies;
    for (const std::string& a : anomaly_specs) anomalies.push_back(parse_anomaly(a));
    sim::SensorEffects fx;
    fx.lsb_rad_s = lsb;
    fx.full_scale_rad_s = full_scale > 0.0 ? full_scale : lsb * 8388607.0;
    const std::string v = sim::validate(params, rate_hz, fx);
    if (!v.empty()) throw std::invalid_argument("--model " + model_path + ": " + v);
    for (const Anomaly& a : anomalies) {
      const std::string va = sim::validate(a.params, rate_hz);
      if (!va.empty()) throw std::invalid_argument("--anomaly: " + va);
    }
    sim::MultiSynth synth(params, axes, rate_hz, seed, fx);
    double fw_start = 0.0, fw_length = 0.0;
    if (!faults_window.empty()) parse_window("--faults-window", faults_window, fw_start, fw_length);

    feed::FeedConfig fc;
    fc.format = format == "ari" ? feed::FrameFormat::kAri : feed::FrameFormat::kNativeRate;
    fc.axes = axes;
    fc.rate_hz = rate_hz;
    fc.rate_lsb_rad_s = lsb;
    feed::Feeder clean(fc);
    feed::FaultSpec spec;
    if (!faults.empty()) spec = feed::parse_fault_spec(faults);
    // With --faults-window: one feeder for the frame faults (used inside the window), one for the silence and
    // stuck windows (used inside those), the clean one elsewhere. Without it: one feeder with the whole spec.
    feed::FeedConfig frame_fc = fc, window_fc = fc;
    frame_fc.faults = spec;
    if (!faults_window.empty()) {
      frame_fc.faults.silence.clear();
      frame_fc.faults.stuck.clear();
      window_fc.faults = feed::FaultSpec{};
      window_fc.faults.silence = spec.silence;
      window_fc.faults.stuck = spec.stuck;
      window_fc.faults.seed = spec.seed;
    }
    feed::Feeder frame_feeder(frame_fc);
    feed::Feeder window_feeder(window_fc);
    enum Source { kClean = 0, kFrameFaults = 1, kWindowFaults = 2 };
    auto source_at = [&](double t) {
      if (faults_window.empty()) return kFrameFaults;
      for (const feed::TimeWindow& w : spec.silence)
        if (in_window(t, w.start_s, w.length_s)) return kWindowFaults;
      for (const feed::TimeWindow& w : spec.stuck)
        if (in_window(t, w.start_s, w.length_s)) return kWindowFaults;
      return in_window(t, fw_start, fw_length) ? kFrameFaults : kClean;
    };
    feed::Feeder* feeders[3] = {&clean, &frame_feeder, &window_feeder};

    hal::CanSocketConfig sc;
    if (!hal::set_ifname(sc, iface.c_str())) throw std::invalid_argument("--iface '" + iface + "': 1..15 characters");
    sc.error_mask = 0;
    sc.filters[0] = hal::CanFilter{0, 0x7FF, false};  // receive nothing useful: we only send
    sc.filters[0].id = 0x7FF;
    sc.filter_count = 1;
    hal::CanSocket sock;
    if (sock.open(sc) != hal::CanStatus::kOk)
      throw std::runtime_error("--iface " + iface + ": cannot open CAN socket: " + std::strerror(sock.errno_value()));
    hal::FrameSender sender(sock, speed);

    std::vector<feed::TimedFrame> frames, discard;
    sim::Sample s[3];
    sim::Sample e[3];
    const double full_scale_counts = std::floor(fx.full_scale_rad_s / lsb);
    std::uint64_t outage_frames = 0;
    auto send_all = [&](const std::vector<feed::TimedFrame>& fs_out, std::uint64_t at) {
      for (const feed::TimedFrame& f : fs_out) {
        hal::CanStatus st = sender.send_at(f.time_ns, f.frame.id, f.frame.extended, f.frame.data, f.frame.dlc);
        if (st == hal::CanStatus::kOk) continue;
        if (persist && (st == hal::CanStatus::kDown || st == hal::CanStatus::kGone || st == hal::CanStatus::kNotOpen)) {
          // Wait for the interface (a down one keeps the socket, a deleted one needs a new socket) and retry
          // the same frame: the frames are delayed, not lost. Gives up after 60 s.
          ++outage_frames;
          const std::int64_t wait_start = hal::monotonic_ns();
          for (int tries = 0; tries < 3000 && st != hal::CanStatus::kOk; ++tries) {
            ::usleep(20'000);
            if (!sock.is_open() && sock.reopen() != hal::CanStatus::kOk) continue;
            st = sender.send_at(f.time_ns, f.frame.id, f.frame.extended, f.frame.data, f.frame.dlc);
          }
          if (!quiet)
            std::fprintf(stderr, "driftsim feed: %s %s at sample %llu; waited %.3f s\n", iface.c_str(),
                         st == hal::CanStatus::kOk ? "back" : "still unavailable", static_cast<unsigned long long>(at),
                         static_cast<double>(hal::monotonic_ns() - wait_start) * 1e-9);
          if (st == hal::CanStatus::kOk) continue;
        }
        throw std::runtime_error("--iface " + iface + ": send failed at sample " + std::to_string(at) + ": " + hal::to_string(st) +
                                 " (" + std::strerror(sock.errno_value()) + ")");
      }
    };
    for (std::uint64_t i = 0; i < samples; ++i) {
      synth.next(s);
      feed::Sample fs;
      fs.index = i;
      const double t = static_cast<double>(i) / rate_hz;
      double extra_rad_s[3] = {0.0, 0.0, 0.0};
      bool any_extra = false;
      for (std::size_t k = 0; k < anomalies.size(); ++k) {
        Anomaly& a = anomalies[k];
        if (!in_window(t, a.start_s, a.length_s)) {
          a.synth.reset();
          continue;
        }
        if (!a.synth) a.synth = std::make_unique<sim::MultiSynth>(a.params, axes, rate_hz, seed * 7919U + 1000003U * (k + 1U));
        a.synth->next(e);
        for (unsigned ax = 0; ax < axes; ++ax) extra_rad_s[ax] += e[ax].rate_rad_s;
        any_extra = true;
      }
      for (unsigned ax = 0; ax < axes; ++ax) {
        double counts = static_cast<double>(s[ax].counts);
        bool sat = s[ax].saturated;
        if (any_extra) {
          // The anomaly is added to the sensor's output and re-quantised (and saturated) like it.
          counts = std::nearbyint((s[ax].rate_rad_s + extra_rad_s[ax]) / lsb);
          if (std::fabs(counts) > full_scale_counts) {
            counts = std::copysign(full_scale_counts, counts);
            sat = true;
          }
        }
        fs.rate_counts[ax] = static_cast<std::int32_t>(counts);
        fs.saturated[ax] = sat;
      }
      // Every feeder sees every sample (so each stays in step); only the chosen one's frames are sent.
      const int src = source_at(t);
      frames.clear();
      for (int k = 0; k < 3; ++k) {
        discard.clear();
        feeders[k]->push(fs, k == src ? frames : discard);
      }
      send_all(frames, i);
    }
    frames.clear();
    feeders[source_at(static_cast<double>(samples) / rate_hz)]->finish(frames);
    send_all(frames, samples);
    const hal::CanStatus fst = sender.flush();
    if (fst != hal::CanStatus::kOk) throw std::runtime_error("--iface " + iface + ": send failed at the end: " + hal::to_string(fst));
    std::vector<feed::FaultEvent> log;
    for (int k = 1; k < 3; ++k)
      for (const feed::FaultEvent& ev : feeders[k]->log())
        if (source_at(static_cast<double>(ev.sample_index) / rate_hz) == k) log.push_back(ev);

    if (!fault_log.empty()) {
      std::ostringstream lf;
      lf << "# kind sample_index axis count\n";
      for (const feed::FaultEvent& ev : log)
        lf << feed::to_string(ev.kind) << ' ' << ev.sample_index << ' ' << (ev.axis == feed::kAllAxes ? -1 : static_cast<int>(ev.axis)) << ' '
           << ev.count << '\n';
      io::write_file(fault_log, lf.str());  // complete or not at all; a failed write is an error
    }
    if (outage_frames > 0) std::fprintf(stderr, "driftsim feed: %llu send(s) waited while %s was down or gone\n", static_cast<unsigned long long>(outage_frames), iface.c_str());
    if (!quiet)
      std::fprintf(stderr, "driftsim feed: %llu samples x %u axes, %llu frames sent on %s in %llu batches (%llu ENOBUFS retries), %zu faults injected\n",
                   static_cast<unsigned long long>(samples), axes, static_cast<unsigned long long>(sender.counters().sent), iface.c_str(),
                   static_cast<unsigned long long>(sender.counters().batches), static_cast<unsigned long long>(sender.counters().retries), log.size());
  }
  return 0;
}

}  // namespace

DRIFTWATCH_COMMAND(feed, "send synthetic gyro frames over SocketCAN (vcan tests)", kUsage, feed_main);
