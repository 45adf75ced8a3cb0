// --time-column (io/time_axis.hpp): the sample period from the timestamps, gaps as missing samples (counted,
// never interpolated), jitter reported. Expected values come from how each record is built, not from the
// reader.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "io/input_error.hpp"
#include "io/input_options.hpp"
#include "io/time_axis.hpp"
#include "driftlab_run.hpp"

using namespace driftwatch;

namespace {

using driftwatch::testing::contains;
using driftwatch::testing::Outcome;
using Scratch = driftwatch::testing::DriftlabScratch;

// 2000 slots at 100 Hz; slots 700..702 absent (one gap of 4 periods); interior timestamps jittered by
// +-1e-4 s alternately, the first and last exact (so the mean period is 0.01 s exactly). `gapped` also
// writes the same samples without timestamps, the absent slots as empty cells.
struct Built {
  std::string timed;
  std::string gapped;
  double jitter_rms = 0.0;
  double jitter_max = 0.0;
};

Built build(int n, double scale, const char* time_name) {
  Built b;
  b.timed = std::string(time_name) + ",w\n";
  b.gapped = "w,z\n";  // two columns: an empty cell (not a blank line, which is skipped) marks a missing sample
  std::uint64_t x = 5;
  double prev_t = 0.0;
  int prev_slot = -1;
  double sumsq = 0.0;
  int intervals = 0;
  char buf[80];
  for (int i = 0; i < n; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    const long long w = static_cast<long long>((x >> 40U) % 2001U) - 1000;
    if (i >= 700 && i < 703) {
      b.gapped += ",0\n";
      continue;
    }
    const double j = (i == 0 || i == n - 1) ? 0.0 : (i % 2 != 0 ? 1e-4 : -1e-4);
    const double t = i * 0.01 + j;
    std::snprintf(buf, sizeof buf, "%.4f,%lld\n", t * scale, w);
    b.timed += buf;
    std::snprintf(buf, sizeof buf, "%lld,0\n", w);
    b.gapped += buf;
    if (prev_slot >= 0) {
      // dt - k * 0.01 with k the slots spanned: the jitter of this end minus that of the previous one.
      const double r = (t - prev_t) - (i - prev_slot) * 0.01;
      sumsq += r * r;
      b.jitter_max = std::max(b.jitter_max, std::fabs(r));
      ++intervals;
    }
    prev_t = t;
    prev_slot = i;
  }
  b.jitter_rms = std::sqrt(sumsq / intervals);
  return b;
}

}  // namespace

TEST_CASE("time column: rate, one gap of three samples and the jitter, from the timestamps", "[cli][time]") {
  Scratch s;
  const Built b = build(2000, 1.0, "t_s");
  std::ofstream(s.path("timed.csv")) << b.timed;
  std::ofstream(s.path("gapped.csv")) << b.gapped;
  const char* av[] = {"sf", "timed.csv", "--column", "w", "--time-column", "t_s"};
  io::InputOptionSet accepted;
  accepted.time = true;
  io::InputOptions o = io::parse_input_options(6, av, accepted);
  CHECK(o.time_unit == "s");
  CHECK(o.time_unit_from == "column name");
  o.input = s.path("timed.csv");
  io::TimeAxis ax;
  const io::Recording rec = io::read_input(o, 3, &ax);
  CHECK(ax.rows == 1997U);
  CHECK(ax.gaps == 1U);
  CHECK(ax.missing_inserted == 3U);
  CHECK(rec.rows == 2000U);
  CHECK(rec.columns.front().missing == 3U);
  CHECK(ax.tau0_s == Approx(0.01).epsilon(1e-13));
  CHECK(ax.rate_hz == Approx(100.0).epsilon(1e-13));
  CHECK(ax.longest_gap_s == Approx(0.04).epsilon(1e-9));  // slots 699 and 703, both odd (+1e-4)
  CHECK(ax.jitter_rms_s == Approx(b.jitter_rms).epsilon(1e-9));
  CHECK(ax.jitter_max_s == Approx(b.jitter_max).epsilon(1e-9));
  for (std::size_t i = 700; i < 703; ++i) CHECK(rec.columns.front().status[i] == sf::SampleStatus::kMissing);

  // The estimator sees the gap as the same missing samples as empty cells at the known rate.
  const Outcome timed = s.run("sf '" + s.path("timed.csv") + "' --column w --time-column t_s --orders 1,2,3");
  const Outcome gapped = s.run("sf '" + s.path("gapped.csv") + "' --column w --rate 100 --orders 1,2,3");
  INFO(timed.err << gapped.err);
  REQUIRE(timed.code == 0);
  REQUIRE(gapped.code == 0);
  CHECK(contains(timed.err, "1 gap in time column 't_s'"));
  CHECK(contains(timed.err, "3 samples inserted as missing"));
  const auto jt = nlohmann::json::parse(timed.out);
  const auto jg = nlohmann::json::parse(gapped.out);
  CHECK(jt["time_axis"]["gaps"] == 1);
  CHECK(jt["missing"] == 3);
  REQUIRE(jt["estimates"].size() == jg["estimates"].size());
  REQUIRE(jt["estimates"].size() > 10U);
  for (std::size_t k = 0; k < jt["estimates"].size(); ++k) {
    const auto& a = jt["estimates"][k];
    const auto& g = jg["estimates"][k];
    INFO("estimate " << k);
    CHECK(a["count"] == g["count"]);
    CHECK(a["skipped"] == g["skipped"]);
    REQUIRE(a["sf"].is_null() == g["sf"].is_null());
    if (!g["sf"].is_null()) CHECK(a["sf"].get<double>() == Approx(g["sf"].get<double>()).epsilon(1e-12));
  }
}

TEST_CASE("time column: the unit from --time-unit or the name; nanosecond epochs stay exact", "[cli][time]") {
  Scratch s;
  std::ofstream(s.path("ms.csv")) << build(1000, 1000.0, "stamp").timed;
  const Outcome none = s.run("sf '" + s.path("ms.csv") + "' --column w --time-column stamp");
  CHECK(none.code == 2);
  CHECK(contains(none.err, "the unit is not in the column name"));
  const Outcome ms = s.run("sf '" + s.path("ms.csv") + "' --column w --time-column stamp --time-unit ms");
  REQUIRE(ms.code == 0);
  const auto j = nlohmann::json::parse(ms.out);
  CHECK(j["time_axis"]["unit"] == "ms");
  CHECK(j["time_axis"]["unit_from"] == "--time-unit");
  CHECK(j["tau0_s"].get<double>() == Approx(0.01).epsilon(1e-13));
  // 19-digit nanosecond timestamps (2023 epoch), 250 Hz, no gap, no jitter.
  std::string ns = "t_ns,w\n";
  for (long long i = 0; i < 500; ++i) ns += std::to_string(1700000000000000000LL + i * 4000000LL) + "," + std::to_string(i % 7) + "\n";
  std::ofstream(s.path("ns.csv")) << ns;
  const Outcome o = s.run("sf '" + s.path("ns.csv") + "' --column w --time-column t_ns");
  REQUIRE(o.code == 0);
  const auto jn = nlohmann::json::parse(o.out);
  CHECK(jn["time_axis"]["rate_hz"].get<double>() == Approx(250.0).epsilon(1e-15));
  CHECK(jn["time_axis"]["gaps"] == 0);
  CHECK(jn["time_axis"]["jitter_max_s"].get<double>() == 0.0);
}

TEST_CASE("time column: repeated, decreasing or empty timestamps and option mistakes are errors", "[cli][time]") {
  Scratch s;
  std::ofstream(s.path("rep.csv")) << "t_s,w\n0.00,1\n0.01,2\n0.01,3\n0.03,4\n";
  std::ofstream(s.path("dec.csv")) << "t_s,w\n0.00,1\n0.01,2\n0.02,3\n0.015,4\n0.04,5\n";
  std::ofstream(s.path("empty.csv")) << "t_s,w\n0.00,1\n,2\n0.02,3\n";
  const Outcome rep = s.run("sf '" + s.path("rep.csv") + "' --column w --time-column t_s");
  CHECK(rep.code == 1);
  CHECK(rep.out.empty());
  CHECK(contains(rep.err, "time column 't_s', data row 3: timestamp repeats"));
  const Outcome dec = s.run("sf '" + s.path("dec.csv") + "' --column w --time-column t_s");
  CHECK(dec.code == 1);
  CHECK(contains(dec.err, "data row 4: timestamp decreases"));
  const Outcome empty = s.run("sf '" + s.path("empty.csv") + "' --column w --time-column t_s");
  CHECK(empty.code == 1);
  CHECK(contains(empty.err, "data row 2: empty timestamp"));
  const Outcome both = s.run("sf '" + s.path("rep.csv") + "' --column w --time-column t_s --rate 100");
  CHECK(both.code == 2);
  CHECK(contains(both.err, "not both"));
  const Outcome nocol = s.run("sf '" + s.path("rep.csv") + "' --time-column t_s");
  CHECK(nocol.code == 2);
  CHECK(contains(nocol.err, "--time-column needs --column"));
  const Outcome unit = s.run("sf '" + s.path("rep.csv") + "' --column w --rate 100 --time-unit s");
  CHECK(unit.code == 2);
  CHECK(contains(unit.err, "--time-unit applies with --time-column only"));
  // A timestamp 10^7 s ahead is a gap of 10^9 periods: refused before any missing sample is held.
  std::ofstream(s.path("far.csv")) << "t_s,w\n0.00,1\n0.01,2\n0.02,3\n0.03,4\n0.04,5\n10000000.04,6\n";
  const Outcome far = s.run("sf '" + s.path("far.csv") + "' --column w --time-column t_s");
  CHECK(far.code == 1);
  CHECK(far.out.empty());
  CHECK(contains(far.err, "the gaps would make the record 1000000005 samples long, more than 2^28"));
}

TEST_CASE("time column in fit and characterise: the gap as missing samples, rate, gaps and jitter reported",
          "[cli][time]") {
  Scratch s;
  const Built b = build(2000, 1.0, "t_s");
  std::ofstream(s.path("timed.csv")) << b.timed;
  std::ofstream(s.path("gapped.csv")) << b.gapped;
  // fit: the same model as from the record with empty cells at the known rate, and the time axis reported.
  const Outcome ft = s.run("fit '" + s.path("timed.csv") + "' --column w --unit deg/s --model sensor --time-column t_s --json");
  const Outcome fg = s.run("fit '" + s.path("gapped.csv") + "' --column w --unit deg/s --model sensor --rate 100 --json");
  INFO(ft.err << fg.err);
  REQUIRE(ft.code == fg.code);
  CHECK(contains(ft.err, "driftlab fit: note: 1 gap in time column 't_s'"));
  const auto jft = nlohmann::json::parse(ft.out);
  const auto jfg = nlohmann::json::parse(fg.out);
  const auto& fax = jft["input"]["time_axis"];
  CHECK(fax["gaps"] == 1);
  CHECK(fax["missing_inserted"] == 3);
  CHECK(fax["jitter_rms_s"].get<double>() == Approx(b.jitter_rms).epsilon(1e-9));
  CHECK(jft["input"]["samples"] == 2000);
  CHECK(jft["input"]["tau0_s"].get<double>() == Approx(0.01).epsilon(1e-13));
  CHECK(jft["fit"]["status"] == jfg["fit"]["status"]);
  CHECK(jft["fit"]["chi2"].get<double>() == Approx(jfg["fit"]["chi2"].get<double>()).epsilon(1e-9));
  const double n_fit = jft["params"]["filtered_arw"]["N"]["value"].get<double>();
  CHECK(n_fit > 0.0);
  CHECK(n_fit == Approx(jfg["params"]["filtered_arw"]["N"]["value"].get<double>()).epsilon(1e-9));
  const Outcome text = s.run("fit '" + s.path("timed.csv") + "' --column w --unit deg/s --model sensor --time-column t_s");
  CHECK(contains(text.out, "time column 't_s' (s, from the column name): rate 100 Hz"));
  CHECK(contains(text.out, "1 gap (3 samples inserted as missing, longest 0.04 s)"));

  // characterise: each INPUT's time axis in its JSON object and table; the numbers as at the known rate.
  const Outcome ct = s.run("characterise '" + s.path("timed.csv") + "' --columns w --unit deg/s --time-column t_s --json '" +
                           s.path("t.json") + "'");
  const Outcome cg = s.run("characterise '" + s.path("gapped.csv") + "' --columns w --unit deg/s --rate 100 --json '" +
                           s.path("g.json") + "'");
  INFO(ct.out << ct.err << cg.err);
  REQUIRE(ct.code == cg.code);
  CHECK(contains(ct.err, "driftlab characterise: note: "));
  CHECK(contains(ct.err, "1 gap in time column 't_s' (longest 0.04 s): 3 samples inserted as missing"));
  CHECK(contains(ct.out, "1 gap (3 samples inserted as missing, longest 0.04 s), jitter rms"));
  std::ifstream tf(s.path("t.json")), gf(s.path("g.json"));
  const auto jct = nlohmann::json::parse(tf);
  const auto jcg = nlohmann::json::parse(gf);
  REQUIRE(jct.size() == 1U);
  const auto& a = jct[0];
  const auto& g = jcg[0];
  CHECK(a["time_axis"]["gaps"] == 1);
  CHECK(a["time_axis"]["missing_inserted"] == 3);
  CHECK(a["time_axis"]["jitter_max_s"].get<double>() == Approx(b.jitter_max).epsilon(1e-9));
  CHECK(a["rate_hz"].get<double>() == Approx(100.0).epsilon(1e-13));
  CHECK(a["samples"] == 2000);
  CHECK(a["missing"] == 3);
  CHECK(a["status"] == g["status"]);
  const double n_t = a["parameters"]["arw"]["value_si"].get<double>();
  CHECK(n_t > 0.0);
  CHECK(n_t == Approx(g["parameters"]["arw"]["value_si"].get<double>()).epsilon(1e-9));
  REQUIRE(a["allan"]["rows"].size() == g["allan"]["rows"].size());
  for (std::size_t k = 0; k < a["allan"]["rows"].size(); ++k) {
    CHECK(a["allan"]["rows"][k][1].get<double>() == Approx(g["allan"]["rows"][k][1].get<double>()).epsilon(1e-9));
  }
  CHECK(!g.contains("time_axis"));
  // --time-column with --rate is refused, and the time column cannot be a sample column too.
  const Outcome twice = s.run("characterise '" + s.path("timed.csv") + "' --columns w --accel-columns t_s --unit deg/s "
                              "--accel-unit g --time-column t_s");
  CHECK(twice.code == 2);
  CHECK(contains(twice.err, "column 't_s' is the time column"));
  const Outcome both = s.run("characterise '" + s.path("timed.csv") + "' --columns w --unit deg/s --time-column t_s --rate 100");
  CHECK(both.code == 2);
  CHECK(contains(both.err, "not both"));
}
