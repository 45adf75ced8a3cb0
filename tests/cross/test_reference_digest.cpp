// Cross-target identity on the reference data. test_golden_digest.cpp pins the core estimator on a synthetic
// workload; this test pins the path the reference-data tests and `driftlab sf` take through the host code
// as well: the recording reader's exact decimal-to-count conversion (host-sim/io/recording.cpp: the LSB
// rule, 128-bit intermediate counts, the headroom coarsening), the rate bias (sf_batch.cpp), the core
// estimator's exact sums of those counts, and run_sf's readout with the bias restored in 128-bit integers.
// That code has no __int128 on 32-bit ARM (core/fixed/wide_arith.hpp), so armhf computes it on the
// portable path and x86-64/aarch64 on the native one where wide_int.hpp has it.
//
// Per record, FNV-1a 64 (golden_scenario.hpp) over, in order: the quantisation's integers (LSB exponent,
// finest digit, exact/coarsened flags, rounded values, missing count); every count and status; the rate
// bias; every cumulative estimate of the estimator fed as run_sf feeds it (orders 1..4, octave ladder, full
// overlap): m, decimation, count, skipped, overflow flag, the words of the sum and of the sum of squares;
// then, from run_sf with unit LSB and tau0 (so that sf = sumsq / count and mean = sum / count are one IEEE
// division each, the same on every IEEE target), every estimate's m, count, and the bits of sf and mean.
// Floating-point fields that depend on libm's long double (the LSB as a double, the offset, rms) are not
// hashed: long double is 80-bit on x86-64, 128-bit on aarch64 and 64-bit on armhf.
//
// The digests were computed on x86-64 (Debian 12, g++ 12.2, Release) from $DRIFTWATCH_DATA; each case skips
// with a warning when its data file is absent. Regenerate only when the defined results change on purpose
// (copy the "computed" values of the failing CHECKs into kReferenceDigests and say why in the commit).
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "golden_scenario.hpp"
#include "io/recording.hpp"
#include "io/sf_batch.hpp"
#include "sf/estimator.hpp"
#include "sf/tau_ladder.hpp"
#include "test_data.hpp"

namespace golden = driftwatch::golden;
namespace io = driftwatch::io;
namespace sf = driftwatch::sf;

namespace {

struct Record {
  const char* file;  // under DRIFTWATCH_DATA
  const char* column;  // "" for the file's only column
  sf::InputKind kind;
};

// Angle (phase) and rate (frequency) records, small and large, with fine and coarse decimal digits.
constexpr Record kRecords[] = {
    {"allantools-phasedat/PHASE.DAT", "", sf::InputKind::kAngleCounts},
    {"allantools-nbs14/nbs14_1000point_freq.txt", "", sf::InputKind::kRateCounts},
    {"allantools-pink-frequency/pink_frequency.txt", "", sf::InputKind::kRateCounts},
    {"allantools-keysight53230a-tic/tic_phase.txt", "", sf::InputKind::kAngleCounts},
    {"imudata-adis16405/adis16405_imu1.csv.gz", "gyro_z_dps", sf::InputKind::kRateCounts},
};
constexpr std::size_t kRecordCount = sizeof(kRecords) / sizeof(kRecords[0]);

constexpr std::uint64_t kReferenceDigests[kRecordCount] = {
    0xb4b259003c3e6c68ULL,  // PHASE.DAT, angle
    0x36a53d9cebd14d4aULL,  // NBS14 1000-point frequency, rate
    0xb4d4d37b804eccd7ULL,  // pink frequency, rate
    0xe0e7fb2c73e97db2ULL,  // Keysight 53230A TIC phase, angle
    0x7e5529c2f80db62cULL,  // ADIS16405 imu1 gyro_z, rate
};

std::uint64_t bits_of(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

struct alignas(sf::Estimator::kStorageAlign) Block {
  unsigned char bytes[sf::Estimator::kStorageAlign];
};

std::uint64_t digest_of(const std::string& path, const Record& r, std::uint64_t& estimates) {
  constexpr unsigned kOrder = 4;
  io::TextOptions t;
  if (r.column[0] != '\0') t.columns.push_back(r.column);
  t.integrate = r.kind == sf::InputKind::kRateCounts;
  t.max_order = kOrder;
  const io::Recording rec = io::read_text(path, t);
  const io::Column& c = rec.columns.at(0);
  golden::Fnv1a64 h;
  h.add(static_cast<std::uint64_t>(static_cast<std::int64_t>(c.quant.lsb_exp10)));
  h.add(static_cast<std::uint64_t>(static_cast<std::int64_t>(c.quant.finest_exp10)));
  h.add((c.quant.exact ? 1U : 0U) | (c.quant.coarsened ? 2U : 0U));
  h.add(c.quant.long_values);
  h.add(c.missing);
  for (std::size_t i = 0; i < c.counts.size(); ++i) {
    h.add(static_cast<std::uint64_t>(c.counts[i]));
    h.add(static_cast<std::uint64_t>(c.status[i]));
  }
  const bool rate = r.kind == sf::InputKind::kRateCounts;
  const std::int64_t bias = rate ? io::rate_bias_counts(c.counts, c.status) : 0;
  h.add(static_cast<std::uint64_t>(bias));

  // The core estimator on the counts as run_sf feeds it (rate: minus the bias).
  const std::uint64_t points = rate ? c.counts.size() + 1U : c.counts.size();
  std::uint32_t ms[sf::Estimator::kMaxLevels];
  const std::size_t levels =
      sf::octave_ladder(static_cast<std::uint32_t>((points - 1U) / kOrder), ms, sf::Estimator::kMaxLevels);
  sf::Config cfg;
  cfg.kind = r.kind;
  cfg.max_order = kOrder;
  cfg.m_list = ms;
  cfg.m_count = levels;
  const std::size_t bytes = sf::Estimator::state_bytes(cfg);
  REQUIRE(bytes > 0U);
  std::unique_ptr<Block[]> storage(new Block[bytes / sizeof(Block) + 1U]);
  sf::Estimator est;
  REQUIRE(est.init(cfg, storage.get(), bytes) == sf::ConfigStatus::kOk);
  for (std::size_t i = 0; i < c.counts.size(); ++i) est.push(c.counts[i] - bias, c.status[i]);
  for (std::size_t level = 0; level < est.level_count(); ++level) {
    for (unsigned order = 1; order <= kOrder; ++order) {
      golden::add_estimate_fields(h, est.cumulative(level, order));
    }
  }

  // run_sf (bias restored in integers for N = 1) with unit scales.
  io::SfRequest q;
  q.kind = r.kind;
  q.orders = {1U, 2U, 3U, 4U};
  q.tau0_s = 1.0;
  q.lsb = 1.0;
  const io::SfResult res = io::run_sf(c.counts, c.status, q);
  REQUIRE(res.rate_bias_counts == bias);
  for (const io::SfEstimate& e : res.estimates) {
    h.add(e.readout.m);
    h.add(e.readout.count);
    h.add(bits_of(e.readout.sf));
    h.add(bits_of(e.readout.mean));
  }
  estimates = res.estimates.size();
  return h.h;
}

}  // namespace

TEST_CASE("reference records: counts, exact sums and readouts are bit-identical to the x86-64 digests", "[cross][reference]") {
  for (std::size_t i = 0; i < kRecordCount; ++i) {
    const Record& r = kRecords[i];
    CAPTURE(i, r.file, r.column);
    const std::string path = driftwatch::testing::data_file(r.file);
    if (path.empty()) {
      WARN("reference data absent: " << driftwatch::testing::data_dir() << "/" << r.file
                                     << " (set DRIFTWATCH_DATA); this record was not compared");
      continue;
    }
    std::uint64_t estimates = 0;
    const std::uint64_t computed = digest_of(path, r, estimates);
    CAPTURE(estimates);
    CHECK(computed == kReferenceDigests[i]);
  }
}
