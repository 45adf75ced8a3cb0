// driftsim replay: send a recorded (or generated) rate recording as sensor frames over SocketCAN.
//   driftsim replay FILE --iface vcan0 [--column NAME|INDEX]... [--rate HZ | --tau0 S] [--unit rad/s|mrad/s|deg/s|deg/h]
//                  [--lsb RAD_S] [--format native|ari] [--speed X | --realtime] [--faults SPEC]
// FILE is read by host-sim/io (CSV or whitespace columns, '#' comments, .gz, "-" for stdin): one column per
// axis (1..3). Each value is converted to rad/s and quantised to --lsb (round to nearest); a value beyond the
// frame's int24 range is clipped and flagged saturated; for an empty cell (missing sample) that axis's frame
// is not sent, so the daemon sees (and counts) a one-sample gap. Native format only for missing cells. The frames carry the sample index, so the pace (--speed) changes nothing in
// what the daemon computes.
#include <cmath>
#include <cstdio>
#include <cstring>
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
#include "io/input_error.hpp"
#include "io/recording.hpp"
#include "io/units.hpp"
#include "io/usage_error.hpp"
#include "protocol/native.hpp"

namespace {

using namespace driftwatch;

const char* const kUsage =
    "usage: driftsim replay FILE [--iface IF] [--column NAME|INDEX]... [--rate HZ] [--unit U] [--lsb RAD_S]\n"
    "                       [--format native|ari] [--speed X | --realtime] [--faults SPEC] [--quiet]\n"
    "  FILE             rate recording (CSV or whitespace columns, '#' comments, .gz; - for standard input)\n"
    "  --column C       column name or 0-based index, one per axis (repeat for 2 or 3 axes)\n"
    "  --iface IF       CAN interface (default vcan0)\n"
    "  --rate HZ        sample rate of the recording (default 1000); or --tau0 S, the sample period\n"
    "  --unit U         unit of the values: rad/s, mrad/s, deg/s, deg/h; default: the column name's suffix\n"
    "                   (_dps, _rad_s, ...; io/units.hpp), else rad/s (the unit of driftsim generate's CSV)\n"
    "  --lsb RAD_S      rate LSB of the frames, rad/s per count (default 1e-6)\n"
    "  --format F       native (default) or ari; --speed X times real time (0 = as fast as possible)\n"
    "  --faults SPEC    frame faults (as driftsim feed); --quiet: no summary on stderr\n"
    "  (driftlab's --kind, --binary, --orders, --taus and --overlap do not apply: replay sends text rate columns)\n";

int replay_main(int argc, char** argv) {
  std::string file, iface = "vcan0", unit, format = "native", faults;
  std::vector<std::string> columns;
  double rate_hz = 1000.0, lsb = 1e-6, speed = 1.0;
  bool realtime = false, quiet = false, have_file = false, have_speed = false, have_rate = false, have_period = false;
  // The shared input options of driftlab (io/input_options.hpp) that a rate-frame sender has no use for.
  auto not_here = [](const char* name) {
    return cli::value_option(name, [name](const std::string&) {
      throw io::UsageError(std::string(name) + " does not apply to driftsim replay (it sends text rate columns as rate frames; "
                           "--lsb is the frames' LSB)");
    });
  };
  auto option = [](const char* name, cli::ValueHandler h) { return cli::value_option(name, std::move(h)); };
  cli::Option column = option("--column", [&](const std::string& v) { columns.push_back(v); });
  column.repeatable = true;
  cli::parse(argc, argv,
             {
                 option("--iface", [&](const std::string& v) { iface = v; }),
                 column,
                 option("--rate", [&](const std::string& v) { rate_hz = cli::parse_positive("--rate", v); have_rate = true; }),
                 option("--tau0", [&](const std::string& v) { rate_hz = 1.0 / cli::parse_positive("--tau0", v); have_period = true; }),
                 not_here("--kind"), not_here("--binary"), not_here("--orders"), not_here("--taus"), not_here("--overlap"),
                 option("--unit", [&](const std::string& v) { unit = v; }),
                 option("--lsb", [&](const std::string& v) { lsb = cli::parse_positive("--lsb", v); }),
                 option("--format", [&](const std::string& v) { format = cli::parse_choice("--format", v, {"native", "ari"}); }),
                 option("--speed", [&](const std::string& v) { speed = cli::parse_non_negative("--speed", v); have_speed = true; }),
                 cli::flag_option("--realtime", [&] { realtime = true; }),
                 option("--faults", [&](const std::string& v) { faults = v; }),
                 cli::flag_option("--quiet", [&] { quiet = true; }),
             },
             [&](const std::string& a) {
               if (have_file) throw io::UsageError("more than one FILE ('" + io::printable(file) + "' and '" + io::printable(a) + "')");
               file = a;
               have_file = true;
             });
  if (!have_file) throw io::UsageError("missing FILE (a recording, or - for standard input)");
  if (realtime && have_speed) throw io::UsageError("give either --speed X or --realtime, not both");
  if (have_rate && have_period) throw io::UsageError("give either --rate HZ or --tau0 S, not both");
  if (columns.size() > 3) throw io::UsageError("--column: at most 3 columns (axes)");
  std::string unit_from;
  if (!unit.empty()) (void)io::resolve_unit(unit, "", io::Quantity::kRate, unit_from);  // refused before reading
  if (realtime) speed = 1.0;
  {
    io::TextOptions opt;
    opt.columns = columns;
    const io::Recording rec = io::read_text(file, opt);
    if (rec.columns.empty() || rec.rows == 0) throw std::invalid_argument(file + ": no samples");
    // Each column's unit: --unit, else its name's suffix (io/units.hpp), else rad/s (driftsim generate's CSV).
    double to_rad_s[3] = {1.0, 1.0, 1.0};
    for (std::size_t a = 0; a < rec.columns.size(); ++a) {
      const std::string& name = rec.columns[a].name;
      if (!unit.empty() || io::unit_from_column(name) != nullptr)
        to_rad_s[a] = io::resolve_unit(unit, name, io::Quantity::kRate, unit_from).to_si;
    }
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
        double counts = std::nearbyint(c.value(i) * to_rad_s[a] / lsb);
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

DRIFTWATCH_COMMAND(replay, "send a rate recording as sensor frames over SocketCAN", kUsage, replay_main);
