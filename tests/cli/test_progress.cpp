// Progress on stderr (io/progress.hpp): only on a terminal, never with --quiet, never on stdout; the format
// checked by forcing it with DRIFTWATCH_PROGRESS=always.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "io/progress.hpp"
#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

using driftwatch::io::Progress;

namespace {

std::string read_all(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char b[512];
  std::size_t got = 0;
  while ((got = std::fread(b, 1, sizeof b, f)) > 0) s.append(b, got);
  return s;
}

using driftwatch::testing::Outcome;

// The scratch directory of this file's runs and records, removed at exit.
const driftwatch::testing::Scratch& scratch() {
  static const driftwatch::testing::Scratch s("driftlab_progress", DRIFTLAB_EXE);
  return s;
}

// Runs driftlab with `env` assignments ("VAR=value", or empty) before it.
Outcome run_tool(const std::string& env, const std::string& args) {
  return scratch().run_shell(env + " " + driftwatch::testing::tool_command(DRIFTLAB_EXE) + " " + args);
}

// 4096 samples of white rate (deterministic LCG) in deg/s.
std::string record() {
  const std::string p = scratch().path("record.csv");
  std::ofstream f(p);
  f << "gyro_dps\n";
  std::uint64_t s = 4242;
  for (int i = 0; i < 4096; ++i) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    f << static_cast<double>(static_cast<std::int64_t>(s >> 40) - (1LL << 23)) * 1e-6 << "\n";
  }
  return p;
}

}  // namespace

TEST_CASE("progress is shown on a terminal unless quiet; DRIFTWATCH_PROGRESS overrides the terminal test",
          "[cli][progress]") {
  CHECK(Progress::decide(false, nullptr, true));
  CHECK_FALSE(Progress::decide(false, nullptr, false));
  CHECK_FALSE(Progress::decide(true, nullptr, true));
  CHECK(Progress::decide(false, "always", false));
  CHECK_FALSE(Progress::decide(true, "always", false));  // --quiet wins
  CHECK_FALSE(Progress::decide(false, "never", true));
  CHECK(Progress::decide(false, "other", true));  // an unknown value leaves the terminal test
}

TEST_CASE("progress on a file: nothing unless forced; forced, one line redrawn in place and cleared",
          "[cli][progress]") {
  unsetenv("DRIFTWATCH_PROGRESS");
  {
    std::FILE* f = std::tmpfile();
    REQUIRE(f != nullptr);
    {
      Progress p("tool", false, f);
      CHECK_FALSE(p.enabled());
      p.update("stage", 0.5);
    }
    CHECK(read_all(f).empty());
    std::fclose(f);
  }
  setenv("DRIFTWATCH_PROGRESS", "always", 1);
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  {
    Progress p("tool", false, f);
    CHECK(p.enabled());
    p.update("band", 0.4);
    p.update("fit", 1.7);  // a new stage is drawn at once; the fraction is clamped
  }
  unsetenv("DRIFTWATCH_PROGRESS");
  CHECK(read_all(f) == "\rtool: band  40%\033[K\rtool: fit 100%\033[K\r\033[K");
  std::fclose(f);
}

TEST_CASE("explain: no progress when stderr is not a terminal, --quiet accepted, forced progress only on stderr",
          "[cli][progress]") {
  const std::string rec = record();
  const std::string args = "explain '" + rec + "' --rate 100 --runs 10 --max-causes 1";
  const Outcome plain = run_tool("DRIFTWATCH_PROGRESS=", args);
  CAPTURE(plain.err);
  REQUIRE(plain.code == 0);
  CHECK(plain.err.find('\r') == std::string::npos);
  const Outcome quiet = run_tool("DRIFTWATCH_PROGRESS=always", args + " --quiet");
  CAPTURE(quiet.err);
  CHECK(quiet.code == 0);
  CHECK(quiet.err.find('\r') == std::string::npos);
  CHECK(quiet.out == plain.out);
  const Outcome forced = run_tool("DRIFTWATCH_PROGRESS=always", args);
  CAPTURE(forced.err);
  CHECK(forced.code == 0);
  CHECK_THAT(forced.err, Catch::Contains("\rdriftlab explain: baseline band ") && Catch::Contains("%\033[K"));
  CHECK(forced.out == plain.out);  // stdout untouched
  std::remove(rec.c_str());
}

TEST_CASE("explain --timing: one row per stage on stderr, with or without progress; stdout untouched", "[cli][progress]") {
  const std::string rec = record();
  const std::string args = "explain '" + rec + "' --rate 100 --runs 10 --max-causes 1 --threads 2";
  const Outcome plain = run_tool("DRIFTWATCH_PROGRESS=", args);
  REQUIRE(plain.code == 0);
  CHECK(plain.err.find("timing") == std::string::npos);
  for (const char* env : {"DRIFTWATCH_PROGRESS=", "DRIFTWATCH_PROGRESS=always"}) {
    const Outcome timed = run_tool(env, args + " --timing");
    CAPTURE(env, timed.err);
    CHECK(timed.code == 0);
    CHECK(timed.out == plain.out);
    CHECK_THAT(timed.err, Catch::Contains("driftlab explain: timing (s)") && Catch::Contains("\n  reading the record ") &&
                              Catch::Contains("\n  baseline band ") && Catch::Contains("\n  total: wall ") &&
                              Catch::Contains("critical path"));
    // Each stage once, in order, even when the progress line reports it many times.
    const std::size_t first = timed.err.find("\n  baseline band ");
    CHECK(timed.err.find("\n  baseline band ", first + 1U) == std::string::npos);
    CHECK(timed.err.find("\n  baseline fit ") < first);
  }
  std::remove(rec.c_str());
}

TEST_CASE("characterise: progress per input and per axis only on stderr when forced, none with --quiet",
          "[cli][progress]") {
  const std::string rec = record();
  const std::string args = "characterise '" + rec + "' --rate 100 --threads 1";
  const Outcome plain = run_tool("DRIFTWATCH_PROGRESS=", args);
  CAPTURE(plain.err);
  REQUIRE(plain.out.find("gyro_dps") != std::string::npos);
  CHECK(plain.err.find('\r') == std::string::npos);
  const Outcome quiet = run_tool("DRIFTWATCH_PROGRESS=always", args + " --quiet");
  CAPTURE(quiet.err);
  CHECK(quiet.code == plain.code);
  CHECK(quiet.err.find('\r') == std::string::npos);
  CHECK(quiet.out == plain.out);
  const Outcome forced = run_tool("DRIFTWATCH_PROGRESS=always", args);
  CAPTURE(forced.err);
  CHECK(forced.code == plain.code);
  CHECK_THAT(forced.err, Catch::Contains("\rdriftlab characterise: reading inputs   0%\033[K") &&
                             Catch::Contains("\rdriftlab characterise: fitting axes   0%\033[K") &&
                             Catch::EndsWith("%\033[K\r\033[K"));  // the line cleared at the end
  CHECK(forced.out == plain.out);  // stdout untouched
  CHECK(forced.out.find('\r') == std::string::npos);
  std::remove(rec.c_str());
}
