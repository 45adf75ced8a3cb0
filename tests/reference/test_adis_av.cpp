// The peer Allan-variance curve of adis16405_imu1 (SMAC-Group `avar`, $DRIFTWATCH_DATA/avar-reference-av):
// rate samples in deg/s at 100 Hz, all three gyro channels, m = 2 .. 2^18.
// avar's "mo" estimator sums the T - 2m + 1 overlapping terms but the last and divides by 2 (T - 2m + 1)
// (PROVENANCE.md). Our D^2 keeps every term; removing the last increment (computed independently here from
// the integer counts) reproduces avar's convention to its printed 15 digits, and the standard overlapping
// AVAR = D^2 / (2 tau^2) stays within the 6e-6 relative difference that PROVENANCE.md documents.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "io/recording.hpp"
#include "io/sf_batch.hpp"
#include "test_data.hpp"

namespace {
struct AvRow {
  std::uint32_t m;
  double tau_s;
  double avar;
};
}  // namespace

TEST_CASE("ADIS16405 imu1: Allan variance of all three gyro channels matches the avar package", "[reference][adis]") {
  DRIFTWATCH_REQUIRE_DATA(data, "imudata-adis16405/adis16405_imu1.csv.gz");
  DRIFTWATCH_REQUIRE_DATA(ref, "avar-reference-av/adis_av.csv");
  std::map<std::string, std::vector<AvRow>> rows;
  {
    std::ifstream in(ref);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string ch, m, tau, avar;
      std::getline(ss, ch, ',');
      std::getline(ss, m, ',');
      std::getline(ss, tau, ',');
      std::getline(ss, avar, ',');
      rows[ch].push_back(AvRow{static_cast<std::uint32_t>(std::stoul(m)), std::stod(tau), std::stod(avar)});
    }
  }
  const std::map<std::string, std::string> column_of{
      {"Gyro_X", "gyro_x_dps"}, {"Gyro_Y", "gyro_y_dps"}, {"Gyro_Z", "gyro_z_dps"}};
  driftwatch::io::TextOptions t;
  for (const auto& kv : column_of) t.columns.push_back(kv.second);
  t.integrate = true;
  t.max_order = 2;
  const driftwatch::io::Recording rec = driftwatch::io::read_text(data, t);
  REQUIRE(rec.rows == 1000000U);
  std::size_t k = 0;
  for (const auto& kv : column_of) {
    const driftwatch::io::Column& col = rec.columns.at(k++);
    INFO("channel " << kv.first << " column " << col.name);
    REQUIRE(col.name == kv.second);
    // The documented grid: 0.05 deg/s per sensor LSB; every value is exact at the chosen decimal LSB.
    CHECK(col.quant.exact);
    CHECK(col.quant.lsb == Approx(0.01).epsilon(1e-15));
    const std::vector<AvRow>& ref_rows = rows.at(kv.first);
    REQUIRE(ref_rows.size() == 18U);
    driftwatch::io::SfRequest r;
    r.kind = driftwatch::sf::InputKind::kRateCounts;
    r.orders = {2U};
    r.ladder = driftwatch::io::TauLadder::kList;
    for (const AvRow& row : ref_rows) r.m_list.push_back(row.m);
    r.tau0_s = 0.01;
    r.lsb = col.quant.lsb;
    const driftwatch::io::SfResult res = driftwatch::io::run_sf(col.counts, col.status, r);
    // Independent integration of the counts: x_0 = 0, x_k = x_{k-1} + y_k.
    const std::size_t n = col.counts.size();
    std::vector<std::int64_t> x(n + 1U, 0);
    for (std::size_t i = 0; i < n; ++i) x[i + 1U] = x[i] + col.counts[i];
    double worst_exact = 0.0;
    double worst_standard = 0.0;
    for (std::size_t i = 0; i < ref_rows.size(); ++i) {
      const AvRow& row = ref_rows[i];
      const driftwatch::sf::Readout& e = res.estimates.at(i).readout;
      INFO("m = " << row.m);
      REQUIRE(e.m == row.m);
      REQUIRE(e.count == n - 2U * row.m + 1U);
      CHECK(e.tau_s == Approx(row.tau_s).epsilon(1e-12));
      const double tau = e.tau_s;
      const double standard = e.sf / (2.0 * tau * tau);
      const std::int64_t last = x[n] - 2 * x[n - row.m] + x[n - 2U * row.m];
      const double last_deg = static_cast<double>(last) * col.quant.lsb * r.tau0_s;
      const double convention =
          (e.sf * static_cast<double>(e.count) - last_deg * last_deg) / (2.0 * tau * tau * static_cast<double>(e.count));
      const double rel_exact = std::fabs(convention - row.avar) / row.avar;
      const double rel_standard = std::fabs(standard - row.avar) / row.avar;
      CHECK(rel_exact < 1e-12);
      CHECK(rel_standard < 6e-6);
      worst_exact = std::max(worst_exact, rel_exact);
      worst_standard = std::max(worst_standard, rel_standard);
    }
    WARN(kv.first << ": avar convention reproduced to " << worst_exact << " relative; standard OAVAR differs by up to "
                  << worst_standard);
  }
}
