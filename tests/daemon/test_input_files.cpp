// The daemon's input files (configuration, model, state) must be regular files of bounded size, read without
// ever blocking; the status file is replaced atomically and only if it is a regular file; the state path must be absent, empty or a driftwatch state file, and is never clobbered.
// A FIFO that the old reader would have waited on forever: an alarm turns such a hang into a failure.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "config.hpp"
#include "reference_model.hpp"
#include "regular_file.hpp"
#include "state_file.hpp"

using namespace driftwatch::firmware;

namespace {

struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/driftwatch-input-XXXXXX";
    REQUIRE(::mkdtemp(tmpl) != nullptr);
    path = tmpl;
  }
  ~TempDir() {
    for (const char* f : {"/fifo", "/cfg.ini", "/big.ini", "/other.txt", "/state.bin", "/state.bin.tmp", "/empty.bin", "/link.bin", "/status.txt", "/status.txt.tmp"})
      std::remove((path + f).c_str());
    ::rmdir(path.c_str());
  }
  std::string operator/(const char* f) const { return path + "/" + f; }
};

std::string contents(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// The alarm fails the test (SIGALRM terminates the test binary) if a call blocks.
struct NoHang {
  NoHang() { ::alarm(20); }
  ~NoHang() { ::alarm(0); }
};

}  // namespace

TEST_CASE("a configuration that is a FIFO, a device or a directory is refused at once, by kind", "[config][files]") {
  TempDir d;
  REQUIRE(::mkfifo((d / "fifo").c_str(), 0600) == 0);
  NoHang guard;
  DaemonConfig c;
  std::string e = load_config(d / "fifo", c);
  CHECK(e.find("not a regular file (a FIFO)") != std::string::npos);
  e = load_config("/dev/zero", c);  // an endless file: no bad_alloc, no read at all
  CHECK(e.find("config /dev/zero: not a regular file (a character device)") != std::string::npos);
  e = load_config(d.path, c);
  CHECK(e.find("not a regular file (a directory)") != std::string::npos);
  driftwatch::model::Params p;
  e = load_reference_model(d / "fifo", p);
  CHECK(e.find("model ") == 0U);
  CHECK(e.find("not a regular file (a FIFO)") != std::string::npos);
}

TEST_CASE("a configuration larger than kMaxConfigBytes is refused", "[config][files]") {
  TempDir d;
  {
    std::ofstream f(d / "big.ini");
    f << "[model]\nfile = /tmp/m.json\n";
    f << std::string(kMaxConfigBytes, '#') << "\n";
  }
  DaemonConfig c;
  const std::string e = load_config(d / "big.ini", c);
  CHECK(e.find("larger than 1048576 bytes") != std::string::npos);
  {
    std::ofstream f(d / "cfg.ini");
    f << "[model]\nfile = /tmp/m.json\n";
  }
  CHECK(load_config(d / "cfg.ini", c).empty());
}

TEST_CASE("the state path must be absent, empty or a state file; anything else is refused and left untouched", "[state][files]") {
  TempDir d;
  NoHang guard;
  const std::vector<AxisState> st(1);
  SECTION("absent, then our own file") {
    CHECK(check_state_target(d / "state.bin").empty());
    REQUIRE(write_state_file(d / "state.bin", st).empty());
    CHECK(check_state_target(d / "state.bin").empty());
    REQUIRE(write_state_file(d / "state.bin", st).empty());
  }
  SECTION("empty") {
    { std::ofstream f(d / "empty.bin"); }
    CHECK(check_state_target(d / "empty.bin").empty());
  }
  SECTION("a regular file of something else") {
    { std::ofstream f(d / "other.txt"); f << "precious notes\n"; }
    const std::string e = check_state_target(d / "other.txt");
    CHECK(e.find("is not a driftwatch state file; refusing to overwrite it") != std::string::npos);
    CHECK_FALSE(write_state_file(d / "other.txt", st).empty());
    CHECK(contents(d / "other.txt") == "precious notes\n");
  }
  SECTION("a FIFO: refused for reading and writing, nothing blocks") {
    REQUIRE(::mkfifo((d / "fifo").c_str(), 0600) == 0);
    CHECK(check_state_target(d / "fifo").find("a FIFO, not a regular file") != std::string::npos);
    CHECK_FALSE(write_state_file(d / "fifo", st).empty());
    std::vector<AxisState> out;
    bool missing = true;
    CHECK(read_state_file(d / "fifo", out, missing).find("not a regular file (a FIFO)") != std::string::npos);
    CHECK_FALSE(missing);
    struct stat sb {};
    REQUIRE(::lstat((d / "fifo").c_str(), &sb) == 0);
    CHECK(S_ISFIFO(sb.st_mode));  // still the FIFO, not renamed over
  }
  SECTION("a device") {
    CHECK(check_state_target("/dev/null").find("a character device") != std::string::npos);
    CHECK_FALSE(write_state_file("/dev/null", st).empty());
  }
  SECTION("a symbolic link, at the path or at the temporary name") {
    { std::ofstream f(d / "other.txt"); f << "precious notes\n"; }
    REQUIRE(::symlink((d / "other.txt").c_str(), (d / "link.bin").c_str()) == 0);
    CHECK(check_state_target(d / "link.bin").find("a symbolic link") != std::string::npos);
    REQUIRE(::symlink((d / "other.txt").c_str(), (d / "state.bin.tmp").c_str()) == 0);
    CHECK_FALSE(write_state_file(d / "state.bin", st).empty());
    CHECK(contents(d / "other.txt") == "precious notes\n");
  }
}

TEST_CASE("the status file is replaced whole, and never written through a FIFO, a device or a link", "[status][files]") {
  TempDir d;
  NoHang guard;
  SECTION("absent, then replaced whole") {
    CHECK(check_replaceable(d / "status.txt").empty());
    REQUIRE(write_file_atomically(d / "status.txt", "samples=1\n", 10).empty());
    CHECK(contents(d / "status.txt") == "samples=1\n");
    CHECK(check_replaceable(d / "status.txt").empty());
    REQUIRE(write_file_atomically(d / "status.txt", "samples=22\n", 11).empty());
    CHECK(contents(d / "status.txt") == "samples=22\n");
    struct stat sb {};
    CHECK(::lstat((d / "status.txt.tmp").c_str(), &sb) != 0);  // no temporary left behind
  }
  SECTION("a FIFO at the path is refused by kind") {
    REQUIRE(::mkfifo((d / "status.txt").c_str(), 0600) == 0);
    CHECK(check_replaceable(d / "status.txt").find("a FIFO, not a regular file") != std::string::npos);
  }
  SECTION("a device at the path is refused by kind") {
    CHECK(check_replaceable("/dev/null").find("a character device, not a regular file") != std::string::npos);
  }
  SECTION("a FIFO or a link at the temporary name fails at once, the old status stays") {
    REQUIRE(write_file_atomically(d / "status.txt", "old\n", 4).empty());
    REQUIRE(::mkfifo((d / "status.txt.tmp").c_str(), 0600) == 0);
    CHECK_FALSE(write_file_atomically(d / "status.txt", "new\n", 4).empty());
    CHECK(contents(d / "status.txt") == "old\n");
    std::remove((d / "status.txt.tmp").c_str());
    { std::ofstream f(d / "other.txt"); f << "precious notes\n"; }
    REQUIRE(::symlink((d / "other.txt").c_str(), (d / "status.txt.tmp").c_str()) == 0);
    CHECK_FALSE(write_file_atomically(d / "status.txt", "new\n", 4).empty());
    CHECK(contents(d / "other.txt") == "precious notes\n");
    CHECK(contents(d / "status.txt") == "old\n");
  }
}
