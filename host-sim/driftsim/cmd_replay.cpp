// driftsim replay: send a recorded (or generated) rate recording as sensor frames over SocketCAN.
//   driftsim replay FILE --iface vcan0 [--column NAME|INDEX]... [--rate HZ] [--unit rad/s|deg/s|deg/h]
//                  [--lsb RAD_S] [--format native|ari] [--speed X | --realtime] [--faults SPEC]
// FILE is read by host-sim/io (CSV or whitespace columns, '#' comments, .gz, "-" for stdin): one column per
// axis (1..3). Each value is converted to rad/s and quantised to --lsb (round to nearest); a value beyond the
// frame's int24 range is clipped and flagged saturated; for an empty cell (missing sample) that axis's frame
// is not sent, so the daemon sees (and counts) a one-sample gap. Native format only for missing cells. The frames carry the sample index, so the pace (--speed) changes nothing in
// what the daemon computes.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_socket.hpp"
#include "command.hpp"
#include "feed/fault_spec.hpp"
#include "feed/feeder.hpp"
#include "frame_sender.hpp"
#include "io/recording.hpp"
#include "io/usage_error.hpp"
#include "protocol/native.hpp"

namespace {

using namespace driftwatch;

int replay_main(int argc, char** argv) {
  CLI::App app{"driftsim replay: a rate recording as sensor frames on a CAN interface", "driftsim replay"};
  std::string file, iface = "vcan0", unit = "rad/s", format = "native", faults;
  std::vector<std::string> columns;
  double rate_hz = 1000.0, lsb = 1e-6, speed = 1.0;
  bool realtime = false, quiet = false;
  app.add_option("FILE", file, "recording (CSV / columns; .gz; - for stdin)")->required();
  app.add_option("--iface", iface, "CAN interface")->capture_default_str();
  app.add_option("--column", columns, "column name or 0-based index, one per axis (1..3)");
  app.add_option("--rate", rate_hz, "sample rate of the recording, Hz")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--unit", unit, "unit of the values")->capture_default_str()->check(CLI::IsMember({"rad/s", "deg/s", "deg/h"}));
  app.add_option("--lsb", lsb, "rate LSB of the frames, rad/s per count")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--format", format, "native | ari")->capture_default_str()->check(CLI::IsMember({"native", "ari"}));
  auto* spd = app.add_option("--speed", speed, "times real time; 0 = as fast as possible")->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_flag("--realtime", realtime, "pace at real time (= --speed 1)")->excludes(spd);
  app.add_option("--faults", faults, "frame faults (as driftsim feed)");
  app.add_flag("--quiet", quiet, "no summary on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    throw io::UsageError(e.what());
  }
  if (realtime) speed = 1.0;
  {
    if (columns.size() > 3) throw std::invalid_argument("--column: at most 3 columns (axes)");
    io::TextOptions opt;
    opt.columns = columns;
    const io::Recording rec = io::read_text(file, opt);
    if (rec.columns.empty() || rec.rows == 0) throw std::invalid_argument(file + ": no samples");
    const double to_rad_s = unit == "rad/s" ? 1.0 : (unit == "deg/s" ? M_PI / 180.0 : M_PI / 180.0 / 3600.0);
    const auto axes = static_cast<unsigned>(rec.columns.size());

    feed::FeedConfig fc;
    fc.format = format == "ari" ? feed::FrameFormat::kAri : feed::FrameFormat::kNativeRate;
    fc.axes = axes;
    fc.rate_hz = rate_hz;
    fc.rate_lsb_rad_s = lsb;
    if (!faults.empty()) fc.faults = feed::parse_fault_spec(faults);
    feed::Feeder feeder(fc);

    hal::CanSocketConfig sc;
    if (!hal::set_ifname(sc, iface.c_str())) throw std::invalid_argument("--iface '" + iface + "': 1..15 characters");
    sc.error_mask = 0;
    sc.filters[0] = hal::CanFilter{0x7FF, 0x7FF, false};
    sc.filter_count = 1;
    hal::CanSocket sock;
    if (sock.open(sc) != hal::CanStatus::kOk)
      throw std::runtime_error("--iface " + iface + ": cannot open CAN socket: " + std::strerror(sock.errno_value()));
    hal::FrameSender sender(sock, speed);

    std::uint64_t clipped = 0, missing = 0;
    std::vector<feed::TimedFrame> frames;
    auto send_all = [&](std::uint64_t at) {
      for (const feed::TimedFrame& f : frames) {
        const hal::CanStatus st = sender.send_at(f.time_ns, f.frame.id, f.frame.extended, f.frame.data, f.frame.dlc);
        if (st != hal::CanStatus::kOk)
          throw std::runtime_error("--iface " + iface + ": send failed at sample " + std::to_string(at) + ": " + hal::to_string(st));
      }
    };
    for (std::size_t i = 0; i < rec.rows; ++i) {
      feed::Sample fs;
      fs.index = i;
      bool skip[3] = {false, false, false};
      for (unsigned a = 0; a < axes; ++a) {
        const io::Column& c = rec.columns[a];
        if (c.status[i] != sf::SampleStatus::kValid) {
          ++missing;
          skip[a] = true;
          continue;
        }
        double counts = std::nearbyint(c.value(i) * to_rad_s / lsb);
        if (counts > protocol::kNativeRateMax || counts < protocol::kNativeRateMin) {
          ++clipped;
          counts = counts > 0 ? protocol::kNativeRateMax : protocol::kNativeRateMin;
          fs.saturated[a] = true;
        }
        fs.rate_counts[a] = static_cast<std::int32_t>(counts);
      }
      frames.clear();
      feeder.push(fs, frames);
      if (skip[0] || skip[1] || skip[2]) {
        std::vector<feed::TimedFrame> kept;
        for (const feed::TimedFrame& f : frames)
          if (!(f.axis < 3 && f.sample_index == i && skip[f.axis])) kept.push_back(f);
        frames.swap(kept);
      }
      send_all(i);
    }
    frames.clear();
    feeder.finish(frames);
    send_all(rec.rows);
    if (sender.flush() != hal::CanStatus::kOk) throw std::runtime_error("--iface " + iface + ": send failed at the end");
    if (!quiet) {
      std::fprintf(stderr, "driftsim replay: %zu samples x %u axes from %s, %llu frames sent on %s\n", rec.rows, axes, rec.source.c_str(),
                   static_cast<unsigned long long>(sender.counters().sent), iface.c_str());
      if (clipped > 0) std::fprintf(stderr, "driftsim replay: %llu values beyond the int24 range at LSB %g rad/s were clipped (sent saturated)\n", static_cast<unsigned long long>(clipped), lsb);
      if (missing > 0) std::fprintf(stderr, "driftsim replay: %llu missing cells: their frames were not sent (the receiver sees gaps)\n", static_cast<unsigned long long>(missing));
    }
  }
  return 0;
}

}  // namespace

DRIFTWATCH_COMMAND(replay, "send a rate recording as sensor frames over SocketCAN", nullptr, replay_main);
