// Bad input to `driftlab sf` gets one clear message on stderr, nothing on stdout, and a non-zero exit.
// Runs the built binary (DRIFTLAB_EXE) on small files written here.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

namespace {

using driftwatch::testing::Outcome;
using driftwatch::testing::slurp;
// driftlab in a scratch directory.
struct Scratch : driftwatch::testing::Scratch {
  Scratch() : driftwatch::testing::Scratch("driftlab_cli", DRIFTLAB_EXE) {}
};

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

void expect_error(const Outcome& o, std::initializer_list<std::string> fragments) {
  INFO("stderr: " << o.err);
  INFO("stdout: " << o.out);
  CHECK(o.code != 0);
  CHECK(o.out.empty());
  for (const std::string& f : fragments) CHECK(contains(o.err, f));
  // One message: no multi-page dumps.
  CHECK(o.err.size() < 600U);
}

const std::string kGood = "# ok\n1.0\n2.5\n-0.5\n3.0\n0.0\n1.5\n2.0\n-1.0\n0.5\n1.0\n";

}  // namespace

TEST_CASE("sf: a valid file succeeds (the error cases below are not failing for another reason)", "[cli]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);
  const Outcome o = s.run("sf '" + f + "' --rate 10 --unit deg/s");
  INFO(o.err);
  CHECK(o.code == 0);
  CHECK(contains(o.out, "\"estimates\""));
  CHECK(contains(o.out, "\"unit\": \"deg/s\""));
  const Outcome piped = s.run("sf - --rate 10 --unit deg/s", f);
  CHECK(piped.code == 0);
  CHECK(contains(piped.out, "<stdin>"));
  CHECK(piped.out.substr(piped.out.find("\"estimates\"")) == o.out.substr(o.out.find("\"estimates\"")));
}

TEST_CASE("sf: empty file and comment-only file", "[cli]") {
  Scratch s;
  expect_error(s.run("sf '" + s.file("empty.txt", "") + "' --rate 1"), {"empty.txt", "no data"});
  expect_error(s.run("sf '" + s.file("comments.txt", "# a\n#b\n\n") + "' --rate 1"), {"comments.txt", "no data"});
  expect_error(s.run("sf '" + s.file("header.csv", "a,b\n") + "' --rate 1 --column a"), {"header.csv", "no data rows"});
}

TEST_CASE("sf: a non-numeric cell is reported as file:line:column", "[cli]") {
  Scratch s;
  const std::string f = s.file("text.txt", "# header comment\n1.0\n2.0\n  abc\n");
  expect_error(s.run("sf '" + f + "' --rate 1"), {f + ":4:3:", "non-numeric", "abc"});
  const std::string c = s.file("cells.csv", "x,y\n1,2\n3,4x\n");
  expect_error(s.run("sf '" + c + "' --rate 1 --column y"), {c + ":3:3:", "4x", "'y'"});
}

TEST_CASE("sf: unknown column, column index out of range, several columns without --column", "[cli]") {
  Scratch s;
  const std::string c = s.file("two.csv", "alpha,beta\n1,2\n3,4\n5,6\n");
  expect_error(s.run("sf '" + c + "' --rate 1 --column gamma"), {"unknown column 'gamma'", "'alpha'", "'beta'"});
  expect_error(s.run("sf '" + c + "' --rate 1 --column 2"), {"column index 2 out of range", "2 columns"});
  expect_error(s.run("sf '" + c + "' --rate 1"), {"2 columns", "--column"});
  const std::string w = s.file("noheader.txt", "1 2\n3 4\n5 6\n");
  expect_error(s.run("sf '" + w + "' --rate 1 --column beta"), {"unknown column 'beta'", "no header"});
}

TEST_CASE("sf: missing --rate/--tau0, both given, missing input, nonexistent file", "[cli]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);
  expect_error(s.run("sf '" + f + "'"), {"missing --rate"});
  expect_error(s.run("sf '" + f + "' --rate 1 --tau0 1"), {"not both"});
  expect_error(s.run("sf --rate 1"), {"missing INPUT"});
  expect_error(s.run("sf '" + s.dir() + "/nope.txt' --rate 1"), {"cannot open", "nope.txt"});
}

TEST_CASE("sf: too few samples for a requested tau names m and the record length", "[cli]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);  // 10 rate samples -> 11 angle points
  expect_error(s.run("sf '" + f + "' --rate 1 --taus 1,4"), {"m = 4", "10 samples", "11 angle points", "largest usable m is 3"});
  expect_error(s.run("sf '" + s.file("one.txt", "5\n") + "' --rate 1 --kind angle"), {"record too short", "1 sample"});
}

TEST_CASE("sf: NaN and infinite values are errors with their location", "[cli]") {
  Scratch s;
  const std::string n = s.file("nan.txt", "1\n2\nnan\n4\n");
  expect_error(s.run("sf '" + n + "' --rate 1"), {n + ":3:1:", "NaN"});
  const std::string i = s.file("inf.csv", "a,b\n1,2\n3,-inf\n");
  expect_error(s.run("sf '" + i + "' --rate 1 --column b"), {i + ":3:3:", "infinite", "-inf"});
}

TEST_CASE("sf: values beyond double precision are refused, not turned into inf", "[cli]") {
  Scratch s;
  expect_error(s.run("sf '" + s.file("huge.txt", "1\n1e400\n2\n") + "' --rate 1"), {"huge.txt", "outside the range"});
}

TEST_CASE("sf: ragged rows and truncated binary files", "[cli]") {
  Scratch s;
  const std::string r = s.file("ragged.csv", "a,b,c\n1,2,3\n4,5\n");
  expect_error(s.run("sf '" + r + "' --rate 1 --column a"), {r + ":3:", "ragged", "2 fields, expected 3"});
  const std::string b = s.file("short.bin", std::string("\x01\x00\x00\x00\x02\x00\x00", 7));
  expect_error(s.run("sf '" + b + "' --rate 1 --binary i32le --lsb 0.1"), {"7 bytes", "int32"});
}

TEST_CASE("sf: bad option values", "[cli]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);
  const std::string q = "sf '" + f + "' ";
  expect_error(s.run(q + "--rate -1"), {"--rate", "positive"});
  expect_error(s.run(q + "--rate abc"), {"--rate", "'abc'"});
  expect_error(s.run(q + "--tau0 0"), {"--tau0", "positive"});
  expect_error(s.run(q + "--rate 1 --orders 5"), {"--orders", "1..4"});
  expect_error(s.run(q + "--rate 1 --orders 1,x"), {"--orders", "'x'"});
  expect_error(s.run(q + "--rate 1 --taus weekly"), {"--taus", "weekly"});
  expect_error(s.run(q + "--rate 1 --taus 0,2"), {"--taus"});
  expect_error(s.run(q + "--rate 1 --overlap 0"), {"--overlap"});
  expect_error(s.run(q + "--rate 1 --format xml"), {"--format", "xml"});
  expect_error(s.run(q + "--rate 1 --kind phase"), {"--kind", "phase"});
  expect_error(s.run(q + "--rate 1 --binary f32 --lsb 1"), {"--binary", "f32"});
  expect_error(s.run(q + "--rate 1 --binary i32le"), {"--lsb"});
  expect_error(s.run(q + "--rate 1 --lsb 0.1"), {"--lsb", "--binary"});
  expect_error(s.run(q + "--rate 1 --bogus 3"), {"unknown option '--bogus'"});
  expect_error(s.run(q + "--rate"), {"--rate needs a value"});
}

TEST_CASE("sf: a full standard output is an error, not exit 0", "[cli][output]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);
  const std::string err = s.dir() + "/stderr";
  const int st = std::system((driftwatch::testing::tool_command(DRIFTLAB_EXE) + " sf '" + f + "' --rate 10 > /dev/full 2> '" + err + "'").c_str());
  REQUIRE(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 1);
  CHECK(contains(slurp(err), "driftlab sf: <stdout>: write failed: No space left on device"));
}

TEST_CASE("sf: results beyond double precision are null with a warning and exit 3", "[cli][range]") {
  Scratch s;
  // One 1e300 cell: the counts are exact, but sf = counts^2 * lsb^2 overflows double.
  const Outcome big = s.run("sf '" + s.file("big.txt", "1\n2\n3\n1e300\n2\n1\n3\n2\n") + "' --rate 100");
  INFO(big.err);
  CHECK(big.code == 3);
  CHECK(contains(big.err, "beyond double precision"));
  CHECK(contains(big.out, "\"beyond_double\": true"));
  CHECK_FALSE(contains(big.out, "inf"));
  // --rate 1e-300: tau0 = 1e300 s, every angle increment overflows.
  const std::string f = s.file("good.txt", kGood);
  const Outcome slow = s.run("sf '" + f + "' --rate 1e-300");
  CHECK(slow.code == 3);
  CHECK(contains(slow.err, "beyond double precision"));
  // --lsb 1e300 on binary counts; and the CSV form prints empty values, never inf.
  const std::string b = s.file("c.bin", std::string("\x01\x00\x00\x00\x05\x00\x00\x00\x02\x00\x00\x00\x07\x00\x00\x00\x03\x00\x00\x00", 20));
  const Outcome lsb = s.run("sf '" + b + "' --binary i32le --lsb 1e300 --rate 1 --format csv");
  CHECK(lsb.code == 3);
  CHECK(contains(lsb.err, "beyond double precision"));
  CHECK_FALSE(contains(lsb.out, "inf"));
  // In range: exit 0, no warning.
  const Outcome ok = s.run("sf '" + f + "' --rate 100");
  CHECK(ok.code == 0);
  CHECK(ok.err.empty());
}

TEST_CASE("sf: repeated options, duplicate header names, escape sequences and a bomb", "[cli][input]") {
  Scratch s;
  const std::string f = s.file("good.txt", kGood);
  expect_error(s.run("sf '" + f + "' --rate 10 --rate 20"), {"--rate given more than once"});
  expect_error(s.run("sf '" + f + "' --rate 10 --format csv --format=json"), {"--format given more than once"});
  const std::string d = s.file("dup.csv", "a,a,b\n1,2,3\n2,3,4\n3,4,5\n");
  expect_error(s.run("sf '" + d + "' --rate 1 --column a"), {d + ":1:", "column name 'a' appears more than once", "columns 0 and 1"});
  // A terminal escape sequence and a NUL in a cell reach the message escaped, never raw.
  const Outcome e = s.run("sf '" + s.file("esc.txt", std::string("1\n2\n\x1b[31mred\x00x\n", 15)) + "' --rate 1");
  expect_error(e, {":3:1: non-numeric value '\\x1b[31mred\\x00x'"});
  CHECK(e.err.find('\x1b') == std::string::npos);
  // 4 MB of NUL bytes without a line end: refused at the line cap, not read into memory.
  const std::string z = s.dir() + "/zeros.gz";
  REQUIRE(std::system(("head -c 4000000 /dev/zero | gzip -1 > '" + z + "'").c_str()) == 0);
  expect_error(s.run("sf '" + z + "' --rate 100"), {z + ":1: line longer than 1048576 bytes"});
  // A last line cut mid-number: an error when it no longer parses, a warning when it does.
  expect_error(s.run("sf '" + s.file("cut.txt", "1\n2\n3\n4\n1.5e") + "' --rate 1"), {":5:1:", "may be cut short"});
  const Outcome w = s.run("sf '" + s.file("cut2.txt", "1\n2\n3\n4\n1.5") + "' --rate 1");
  CHECK(w.code == 0);
  CHECK(contains(w.err, "warning: "));
  CHECK(contains(w.err, ":5: the last line has no newline"));
}

TEST_CASE("explain: a report file that cannot be written is an error, and no partial file is left", "[cli][output]") {
  Scratch s;
  // 4000 rates of uniform pseudo-random noise (a fixed LCG: the test needs a record, not a particular one).
  std::string rates = "rate\n";
  std::uint64_t x = 12345U;
  for (int k = 0; k < 4000; ++k) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    rates += std::to_string(static_cast<double>(x >> 11U) / 9007199254740992.0 - 0.5) + "\n";
  }
  const std::string f = s.file("noise.csv", rates);
  const std::string dir = s.dir() + "/report";
  const std::string err = s.dir() + "/stderr";
  const std::string cmd = driftwatch::testing::tool_command(DRIFTLAB_EXE) + " explain '" + f + "' --rate 100 --unit rad/s --runs 10 --report '" + dir + "'";
  // A file size limit of one block fails the first data file partway (SIGXFSZ ignored: write returns EFBIG).
  const int st = std::system(("(trap '' XFSZ; ulimit -f 1; exec " + cmd + ") > /dev/null 2> '" + err + "'").c_str());
  REQUIRE(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 1);
  CHECK(contains(slurp(err), "/report/sf_order1.dat: write failed: File too large"));
  const int left = std::system(("test -z \"$(ls -A '" + dir + "')\"").c_str());
  CHECK(left == 0);  // neither sf_order1.dat nor its temporary
  const int full = std::system((cmd + " > /dev/full 2> '" + err + "'").c_str());
  CHECK(WEXITSTATUS(full) == 1);
  CHECK(contains(slurp(err), "<stdout>: write failed"));
  CHECK(std::system(("test -s '" + dir + "/README.md'").c_str()) == 0);  // the report itself was written
}
