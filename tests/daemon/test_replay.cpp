// `driftwatch --replay`: a driftsim-made candump log (3 axes, 20 s at 1 kHz) with a bias step written into axis z
// and 10 frames of axis y removed, replayed through the daemon binary; its stdout parsed as candump lines and
// decoded with core/protocol, its stderr's status text read. Bad lines stop it with the line number. The golden
// monitor stream's log (tests/cross) replays to the recorded output frames.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "candump.hpp"
#include "golden_monitor_digest.hpp"
#include "health/flags.hpp"
#include "monitor_stream_log.hpp"
#include "protocol/health.hpp"
#include "protocol/message.hpp"
#include "protocol/native.hpp"
#include "tool_command.hpp"

using namespace driftwatch;
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kStepFrom = 8000, kStepTo = 14000;  // axis 2: +0.01 rad/s on these sequences
constexpr std::uint32_t kGapFrom = 12000, kGapLen = 10;      // axis 1: these frames removed

struct Files {
  fs::path dir;
  Files() {
    dir = fs::temp_directory_path() / ("dw-replay-" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  ~Files() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string operator()(const std::string& name) const { return (dir / name).string(); }
};

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_config(const std::string& path) {
  std::ofstream f(path);
  f << "[can]\niface = vcan0\n[sensor]\naxes = 3\nrate_hz = 1000\nrate_lsb_rad_s = 1e-6\n[model]\nfile = " << DRIFTWATCH_SOURCE_DIR
    << "/tests/vcan/model_nominal.json\n[estimator]\nmax_m = 1024\nlive_window_points = 4096\n[health]\nblock_samples = 500\n"
       "raise_after = 3\ndata_raise_after = 1\nclear_after = 4\narw_m = 4\nbias_instability_m = 64\nrrw_m = 512\nramp_m = 512\n"
       "bias_m = 1\nbias_degraded_rad_s = 2e-3\nbias_fault_rad_s = 5e-3\nramp_degraded_rad_s2 = 2e-4\nramp_fault_rad_s2 = 8e-4\n";
}

// The driftsim log with the step and the gap written in (frames re-encoded, so their CRCs are right).
void make_log(const Files& files) {
  REQUIRE(sh(testing::tool_command(DRIFTSIM_EXE) + " generate --model '" + DRIFTWATCH_SOURCE_DIR +
             "/tests/vcan/model_nominal.json' --rate 1000 --duration 20 --axes 3 --seed 5 --format candump --out '" +
             files("raw.log") + "'") == 0);
  std::ifstream in(files("raw.log"));
  std::ofstream out(files("sensor.log"));
  std::string line;
  while (std::getline(in, line)) {
    hal::CandumpRecord r;
    std::string why;
    REQUIRE(hal::parse_candump_line(line, r, why));
    if (protocol::identify(r.frame) == protocol::MessageKind::kNativeRate) {
      protocol::NativeSample s;
      REQUIRE(protocol::decode(r.frame, s) == protocol::DecodeStatus::kOk);
      if (s.axis == 1 && s.sequence >= kGapFrom && s.sequence < kGapFrom + kGapLen) continue;
      if (s.axis == 2 && s.sequence >= kStepFrom && s.sequence < kStepTo) {
        s.rate_counts += 10000;
        REQUIRE(protocol::encode(s, r.frame) == protocol::EncodeStatus::kOk);
        line = hal::format_candump(r);
      }
    }
    out << line << '\n';
  }
}

std::map<std::string, std::string> status_fields(const std::string& text) {
  std::map<std::string, std::string> kv;
  std::istringstream first(text.substr(0, text.find('\n')));
  std::string tok;
  while (first >> tok) {
    const auto eq = tok.find('=');
    if (eq != std::string::npos) kv[tok.substr(0, eq)] = tok.substr(eq + 1);
  }
  return kv;
}

}  // namespace

TEST_CASE("replay of a driftsim log: the frames the daemon sends, the flags where the faults are, exact counters",
          "[replay]") {
  Files files;
  make_log(files);
  write_config(files("dw.ini"));
  const int rc = sh(testing::tool_command(DRIFTWATCH_EXE) + " --config '" + files("dw.ini") + "' --replay '" + files("sensor.log") +
                    "' > '" + files("out.log") + "' 2> '" + files("err.txt") + "'");
  const std::string err = slurp(files("err.txt"));
  INFO(err);
  REQUIRE(rc == 0);
  // Every stdout line is a candump frame of ours that decodes (CRC-8 and counter checked by the codec).
  std::ifstream out(files("out.log"));
  std::string line;
  std::vector<std::vector<protocol::HealthFlags>> health(3);
  std::vector<std::vector<double>> health_t(3);
  std::size_t heartbeats = 0;
  while (std::getline(out, line)) {
    hal::CandumpRecord r;
    std::string why;
    INFO(line);
    REQUIRE(hal::parse_candump_line(line, r, why));
    CHECK(r.iface == "vcan0");
    const auto kind = protocol::identify(r.frame);
    if (kind == protocol::MessageKind::kHealth) {
      protocol::HealthFlags h;
      REQUIRE(protocol::decode(r.frame, h) == protocol::DecodeStatus::kOk);
      REQUIRE(h.axis < 3U);
      health[h.axis].push_back(h);
      health_t[h.axis].push_back(static_cast<double>(r.sec) + r.usec * 1e-6);
    } else if (kind == protocol::MessageKind::kHeartbeat) {
      ++heartbeats;
    }
  }
  CHECK(heartbeats == 21U);  // 0 .. 20 s
  auto level = [](const protocol::HealthFlags& h, health::Flag f) { return h.check[static_cast<std::size_t>(f)]; };
  for (unsigned a = 0; a < 3; ++a) {
    CAPTURE(a);
    // 10 Hz on the grid from 0 to 20 s: 201 periodic frames, plus one per change.
    CHECK(health[a].size() >= 201U);
    CHECK(health[a].size() <= 211U);
    for (std::size_t i = 0; i < health[a].size(); ++i) {
      const protocol::HealthFlags& h = health[a][i];
      CAPTURE(i, h.sample_index);
      // A level shift, never a long-tau noise flag.
      CHECK(level(h, health::Flag::kRrw) == protocol::Level::kNominal);
      CHECK(level(h, health::Flag::kBiasInstability) == protocol::Level::kNominal);
      CHECK(level(h, health::Flag::kArw) == protocol::Level::kNominal);
      const bool in_step = h.sample_index >= kStepFrom && h.sample_index < kStepTo + 2U * 4096U + 6U * 500U;
      const bool in_gap = h.sample_index >= kGapFrom && h.sample_index < kGapFrom + 6U * 500U;
      if (!(a == 2 && in_step)) CHECK(level(h, health::Flag::kBiasRange) == protocol::Level::kNominal);
      if (!(a == 1 && in_gap)) CHECK(level(h, health::Flag::kFramesLost) == protocol::Level::kNominal);
    }
  }
  // Raised within the documented bounds: bias_range within 2W + (R + 1) B = 10 192 samples, frames_lost
  // within (RD + 1) B = 1 000 (plus one tick's 50 samples of publishing).
  auto first_at = [&](unsigned a, health::Flag f, protocol::Level at_least) -> std::int64_t {
    for (const auto& h : health[a])
      if (static_cast<unsigned>(level(h, f)) >= static_cast<unsigned>(at_least)) return h.sample_index;
    return -1;
  };
  const std::int64_t bias = first_at(2, health::Flag::kBiasRange, protocol::Level::kFault);
  REQUIRE(bias >= 0);
  CHECK(bias - kStepFrom <= 10192 + 50);
  const std::int64_t lost = first_at(1, health::Flag::kFramesLost, protocol::Level::kDegraded);
  REQUIRE(lost >= 0);
  CHECK(lost - kGapFrom <= 1000 + 50);
  // The counters: every native frame of the log except the removed ones; the one gap, exactly.
  const auto kv = status_fields(err);
  CHECK(kv.at("frames") == std::to_string(60000 - kGapLen));
  CHECK(kv.at("samples") == std::to_string(60000 - kGapLen));
  CHECK(kv.at("gaps") == "1");
  CHECK(kv.at("missing") == std::to_string(kGapLen));
  CHECK(kv.at("health_frames") == std::to_string(health[0].size() + health[1].size() + health[2].size()));
  CHECK(err.find("axis=2 samples=20000") != std::string::npos);
}

TEST_CASE("replay stops at a bad log line with its number and a non-zero exit", "[replay]") {
  Files files;
  make_log(files);
  write_config(files("dw.ini"));
  std::ifstream in(files("sensor.log"));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  REQUIRE(lines.size() > 5000U);
  struct Bad {
    const char* what;
    std::size_t line_no;
    std::string text;
    const char* message;
  } cases[] = {
      {"garbage", 1234, "hello", "expected '('"},
      {"hex", 2000, lines[1999].substr(0, lines[1999].size() - 1) + "G", "hex digit"},
      {"CAN FD", 3000, "(0000000003.000000) vcan0 0CFF10E2##1", "CAN FD"},
      {"time backwards", 4000, "(0000000000.000000) vcan0 0CFF10E2#07FDFF000000F807", "earlier than the previous line"},
  };
  for (const Bad& b : cases) {
    CAPTURE(b.what);
    std::vector<std::string> copy = lines;
    copy[b.line_no - 1] = b.text;
    {
      std::ofstream bad(files("bad.log"));
      for (const std::string& l : copy) bad << l << '\n';
    }
    const int rc = sh(testing::tool_command(DRIFTWATCH_EXE) + " --config '" + files("dw.ini") + "' --replay '" + files("bad.log") +
                      "' > '" + files("out.log") + "' 2> '" + files("err.txt") + "'");
    const std::string err = slurp(files("err.txt"));
    INFO(err);
    CHECK(rc == 1);
    CHECK(err.find("bad.log:" + std::to_string(b.line_no) + ": ") != std::string::npos);
    CHECK(err.find(b.message) != std::string::npos);
    CHECK(err.find("frames=") == std::string::npos);  // no status of a partial replay passed off as a result
  }
  // A missing file: named, non-zero.
  const int rc = sh(testing::tool_command(DRIFTWATCH_EXE) + " --config '" + files("dw.ini") + "' --replay '" + files("none.log") +
                    "' > /dev/null 2> '" + files("err.txt") + "'");
  CHECK(rc == 1);
  CHECK(slurp(files("err.txt")).find("none.log: cannot open") != std::string::npos);
}

TEST_CASE("replay of the golden monitor stream's log sends the frames recorded for the core monitor and the Cortex-M4",
          "[replay][cross]") {
  // tests/cross/monitor_stream_log.hpp: the log that firmware/baremetal links into the M4 image. Its replay through
  // the daemon must send, byte for byte, the frames the core monitor sends for the stream in memory
  // (golden_monitor_digest.hpp, also checked on the M4): the parser, the input filter and the tick grid of the
  // replay add nothing and lose nothing.
  Files files;
  {
    std::ofstream log(files("golden.log"));
    log << golden_monitor::stream_log();
    std::ofstream model(files("golden.json"));
    model << golden_monitor::stream_reference_json();
    std::ofstream ini(files("golden.ini"));
    ini << golden_monitor::stream_daemon_config() << "[model]\nfile = " << files("golden.json") << "\n";
  }
  const int rc = sh(testing::tool_command(DRIFTWATCH_EXE) + " --config '" + files("golden.ini") + "' --replay '" + files("golden.log") +
                    "' > '" + files("out.log") + "' 2> '" + files("err.txt") + "'");
  INFO(slurp(files("err.txt")));
  REQUIRE(rc == 0);
  std::ifstream out(files("out.log"));
  std::string line;
  golden_monitor::Digest d;
  hal::CandumpRecord r;
  std::string why;
  while (std::getline(out, line)) {
    INFO(line);
    REQUIRE(hal::parse_candump_line(line, r, why));
    golden_monitor::Digest::take(&d, r.frame);
  }
  CHECK(d.frames == golden_monitor::kGoldenFrames);
  CHECK(d.fnv == golden_monitor::kGoldenDigest);
}
