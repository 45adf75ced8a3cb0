// `driftlab sf` streams a --binary i32le file with bounded overlap (io/sf_stream.hpp) and holds the record
// otherwise; both paths print the same bytes. The streamed output is compared with --hold's, the path is read
// from --timing, and the block driver is checked against run_sf over held counts with missing samples.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "io/sf_batch.hpp"
#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

namespace {

using driftwatch::testing::Outcome;
// driftlab in a scratch directory; `prefix` may be a pipe into it ("cat F | ").
struct Scratch : driftwatch::testing::Scratch {
  Scratch() : driftwatch::testing::Scratch("driftlab_stream") {}
  Outcome run(const std::string& prefix, const std::string& args) const {
    return run_shell(prefix + driftwatch::testing::tool_command(DRIFTLAB_EXE) + " " + args);
  }
};

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// A random walk plus white noise around an offset (the rate bias is non-zero), int32 little endian.
std::string i32le_record(std::uint64_t seed, std::size_t n) {
  std::uint64_t x = seed;
  auto next = [&x]() {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::int64_t>((x >> 33U) & 0xFFFFU) - 32768;
  };
  std::string bytes;
  std::int64_t walk = 0;
  for (std::size_t i = 0; i < n; ++i) {
    walk += next() / 256;
    const std::int64_t v = 100000 + walk + next();
    const auto u = static_cast<std::uint32_t>(static_cast<std::int32_t>(v));
    for (unsigned b = 0; b < 4U; ++b) bytes.push_back(static_cast<char>((u >> (8U * b)) & 0xFFU));
  }
  return bytes;
}

}  // namespace

TEST_CASE("sf: a streamed binary record prints the same bytes as the held one", "[cli][stream]") {
  Scratch s;
  const std::uint64_t seed = 20261218;
  INFO("seed " << seed);
  const std::string bin = s.path("rec.i32");
  // 70000 samples: more than 4 read blocks of 16384, not a multiple of the 4096-sample push_block runs.
  std::ofstream(bin, std::ios::binary) << i32le_record(seed, 70000);
  REQUIRE(std::system(("gzip -c '" + bin + "' > '" + bin + ".gz'").c_str()) == 0);
  const char* const option_sets[] = {
      "--rate 100 --overlap 16",
      "--rate 100 --overlap 4 --orders 1,2,3,4 --kind angle",
      "--tau0 0.5 --overlap 2 --taus decade --format csv",
      "--rate 1 --overlap 16 --taus 1,3,7,100,1000 --orders 2",
  };
  const std::string small = s.path("small.i32");
  // --taus all: 10000 taus in 157 instances, more than one 8 MiB pass over the file.
  std::ofstream(small, std::ios::binary) << i32le_record(seed + 1U, 20000);
  std::vector<std::pair<std::string, std::string>> runs;
  for (const char* opts : option_sets) {
    runs.emplace_back(bin, opts);
    runs.emplace_back(bin + ".gz", opts);
  }
  runs.emplace_back(small, "--rate 1 --overlap 16 --taus all --orders 1,2");
  for (const auto& [f, opts] : runs) {
    {
      INFO(f << " " << opts);
      const std::string args = "sf '" + f + "' --binary i32le --lsb 0.001 " + opts + " --timing";
      const Outcome streamed = s.run("", args);
      const Outcome held = s.run("", args + " --hold");
      INFO(streamed.err << held.err);
      REQUIRE(streamed.code == 0);
      REQUIRE(held.code == 0);
      CHECK(contains(streamed.err, "record streamed in 2 passes"));
      CHECK(contains(held.err, "record held"));
      CHECK(streamed.out.size() > 1000U);
      CHECK(streamed.out == held.out);
    }
  }
}

TEST_CASE("sf: standard input, full overlap and text are held", "[cli][stream]") {
  Scratch s;
  const std::string bin = s.path("rec.i32");
  std::ofstream(bin, std::ios::binary) << i32le_record(7, 5000);
  const Outcome piped = s.run("cat '" + bin + "' | ", "sf - --binary i32le --lsb 1 --rate 1 --overlap 16 --timing");
  REQUIRE(piped.code == 0);
  CHECK(contains(piped.err, "record held"));
  const Outcome full = s.run("", "sf '" + bin + "' --binary i32le --lsb 1 --rate 1 --timing");
  REQUIRE(full.code == 0);
  CHECK(contains(full.err, "record held"));
  std::ofstream(s.path("rec.txt")) << "1\n2\n3\n4\n5\n6\n7\n8\n9\n";
  const Outcome text = s.run("", "sf '" + s.path("rec.txt") + "' --rate 1 --overlap 16 --timing");
  REQUIRE(text.code == 0);
  CHECK(contains(text.err, "record held"));
}

TEST_CASE("sf: a streamed binary file keeps the reader's errors and exit code", "[cli][stream]") {
  Scratch s;
  std::ofstream(s.path("short.bin"), std::ios::binary) << std::string("\x01\x00\x00\x00\x02\x00\x00", 7);
  std::ofstream(s.path("empty.bin"), std::ios::binary) << "";
  const Outcome cut = s.run("", "sf '" + s.path("short.bin") + "' --rate 1 --binary i32le --lsb 0.1 --overlap 16");
  CHECK(cut.code == 1);
  CHECK(cut.out.empty());
  CHECK(contains(cut.err, "7 bytes is not a whole number of int32 samples"));
  const Outcome empty = s.run("", "sf '" + s.path("empty.bin") + "' --rate 1 --binary i32le --lsb 0.1 --overlap 16");
  CHECK(empty.code == 1);
  CHECK(empty.out.empty());
  CHECK(contains(empty.err, "no data"));
}

TEST_CASE("run_sf_blocks gives run_sf's estimates whatever the passes and blocks", "[cli][stream]") {
  std::vector<std::int64_t> counts;
  std::vector<driftwatch::sf::SampleStatus> status;
  std::uint64_t x = 99;
  for (std::size_t i = 0; i < 20000; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    counts.push_back(static_cast<std::int64_t>(x >> 40U) - 5000000);
    status.push_back(i % 997U == 5U ? driftwatch::sf::SampleStatus::kMissing : driftwatch::sf::SampleStatus::kValid);
  }
  driftwatch::io::SfRequest req;
  req.orders = {1U, 2U, 3U};
  req.ladder = driftwatch::io::TauLadder::kAll;
  req.overlap_p = 8;
  const driftwatch::io::SfPlan plan = driftwatch::io::plan_sf(counts.size(), req);
  REQUIRE(plan.groups.size() > 2U);
  const driftwatch::io::SfResult ref = driftwatch::io::run_sf(counts, status, req, plan);
  // Blocks of 1000 (not 4096); every instance in one pass, then two instances per pass.
  const driftwatch::io::BlockReader read = [&](const driftwatch::io::BlockSink& sink) {
    for (std::size_t i = 0; i < counts.size(); i += 1000U) sink(counts.data() + i, status.data() + i, 1000U);
  };
  const std::int64_t bias = driftwatch::io::rate_bias_counts(counts, status);
  CHECK(bias != 0);
  for (const std::size_t pass_bytes : {std::size_t{1} << 30U, 2U * plan.state_bytes + 64U}) {
    INFO("pass storage " << pass_bytes);
    const driftwatch::io::SfResult got = driftwatch::io::run_sf_blocks(read, bias, req, plan, pass_bytes);
    REQUIRE(got.estimates.size() == ref.estimates.size());
    CHECK(got.counters.missing == ref.counters.missing);
    CHECK(got.counters.missing > 0U);
    for (std::size_t k = 0; k < ref.estimates.size(); ++k) {
      const auto& a = got.estimates[k].readout;
      const auto& b = ref.estimates[k].readout;
      INFO("estimate " << k);
      CHECK(a.m == b.m);
      CHECK(a.order == b.order);
      CHECK(a.count == b.count);
      CHECK(a.sf == b.sf);
      CHECK(a.mean == b.mean);
      CHECK(got.estimates[k].edf == ref.estimates[k].edf);
    }
  }
}
