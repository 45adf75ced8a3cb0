// The unit table (io/units.hpp) and the rule that a unit is never assumed: fit and explain refuse a column
// without a unit in its name unless --unit is given, and print the unit they used.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "io/input_options.hpp"
#include "io/units.hpp"
#include "tool_command.hpp"

#ifndef DRIFTLAB_EXE
#error "DRIFTLAB_EXE (path of the driftlab binary) must be defined"
#endif

using namespace driftwatch;

TEST_CASE("unit table: factors to SI and the column-name suffixes", "[cli][units]") {
  const double deg = 3.14159265358979323846 / 180.0;
  REQUIRE(io::find_unit("deg/s") != nullptr);
  CHECK(io::find_unit("deg/s")->to_si == Approx(deg).epsilon(1e-15));
  CHECK(io::find_unit("dps") == io::find_unit("deg/s"));
  CHECK(io::find_unit("deg/h")->to_si == Approx(deg / 3600.0).epsilon(1e-15));
  CHECK(io::find_unit("g")->to_si == 9.80665);
  CHECK(io::find_unit("mg")->to_si == Approx(9.80665e-3).epsilon(1e-15));
  CHECK(io::find_unit("m/s^2")->quantity == io::Quantity::kAcceleration);
  CHECK(io::find_unit("furlong/s") == nullptr);
  CHECK(io::unit_from_column("gyro_x_dps") == io::find_unit("deg/s"));
  CHECK(io::unit_from_column("GYRO_X_DPS") == io::find_unit("deg/s"));
  CHECK(io::unit_from_column("w_rad_s") == io::find_unit("rad/s"));
  CHECK(io::unit_from_column("w_mrad_s") == io::find_unit("mrad/s"));
  CHECK(io::unit_from_column("drift_dph") == io::find_unit("deg/h"));
  CHECK(io::unit_from_column("acc_z_g") == io::find_unit("g"));
  CHECK(io::unit_from_column("acc_z_mg") == io::find_unit("mg"));
  CHECK(io::unit_from_column("acc_z_mps2") == io::find_unit("m/s^2"));
  CHECK(io::unit_from_column("rate") == nullptr);
  CHECK(io::unit_from_column("_dps") == nullptr);  // a suffix alone names no column
  CHECK(io::unit_from_column("column 0") == nullptr);
}

TEST_CASE("resolve_unit: --unit or the column name, of the right quantity, never a default", "[cli][units]") {
  std::string from;
  CHECK(io::resolve_unit("", "gyro_x_dps", io::Quantity::kRate, from).name == std::string("deg/s"));
  CHECK(from == "column name 'gyro_x_dps'");
  CHECK(io::resolve_unit("rad/s", "gyro_x_dps", io::Quantity::kRate, from).name == std::string("rad/s"));
  CHECK(from == "--unit");
  CHECK_THROWS_WITH(io::resolve_unit("", "rate", io::Quantity::kRate, from),
                    Catch::Contains("no unit in its name") && Catch::Contains("--unit"));
  CHECK_THROWS_WITH(io::resolve_unit("deg", "rate", io::Quantity::kRate, from), Catch::Contains("unit of angle"));
  CHECK_THROWS_WITH(io::resolve_unit("parsec", "rate", io::Quantity::kRate, from), Catch::Contains("not a known unit"));
  CHECK_THROWS_WITH(io::resolve_unit("deg/s", "acc_x_g", io::Quantity::kRate, from), Catch::Contains("contradicts"));
  CHECK_THROWS_WITH(io::resolve_unit("", "acc_x_g", io::Quantity::kRate, from), Catch::Contains("needs a rate"));
}

namespace {
using driftwatch::testing::Outcome;

// The scratch directory of this file's runs and records, removed at exit.
const driftwatch::testing::Scratch& scratch() {
  static const driftwatch::testing::Scratch s("driftlab_units", DRIFTLAB_EXE);
  return s;
}

Outcome run_tool(const std::string& args) { return scratch().run(args); }

// A white-noise rate record (deterministic LCG), one column named `name`.
std::string record(const std::string& name) {
  const std::string p = scratch().path(name + ".csv");
  std::ofstream f(p);
  f << name << "\n";
  std::uint64_t s = 12345;
  for (int i = 0; i < 4096; ++i) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    f << static_cast<double>(static_cast<std::int64_t>(s >> 40) - (1LL << 23)) * 1e-6 << "\n";
  }
  return p;
}
}  // namespace

TEST_CASE("explain and fit without --unit on a column without a unit in its name exit 2 and say so", "[cli][units]") {
  const std::string plain = record("rate");
  const Outcome e = run_tool("explain '" + plain + "' --rate 100 --runs 10");
  CAPTURE(e.err);
  CHECK(e.code == 2);
  CHECK(e.out.empty());
  CHECK_THAT(e.err, Catch::Contains("column 'rate' has no unit in its name") && Catch::Contains("--unit"));
  const Outcome f = run_tool("fit '" + plain + "' --rate 100");
  CAPTURE(f.err);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains("no unit in its name"));
  // Named at the command line, before the record is read: the same message.
  const Outcome named = run_tool("fit '" + plain + "' --column rate --rate 100");
  CHECK(named.code == 2);
  CHECK_THAT(named.err, Catch::Contains("no unit in its name"));
  std::remove(plain.c_str());
}

TEST_CASE("fit takes the unit from the column name and prints it; --unit overrides it", "[cli][units]") {
  const std::string dps = record("gyro_dps");
  const Outcome f = run_tool("fit '" + dps + "' --rate 100 --model arw");
  CAPTURE(f.err);
  CHECK(f.code == 0);
  CHECK_THAT(f.out, Catch::Contains("input in deg/s from the column name 'gyro_dps'"));
  const Outcome g = run_tool("fit '" + dps + "' --rate 100 --model arw --unit rad/s");
  CHECK(g.code == 0);
  CHECK_THAT(g.out, Catch::Contains("input in rad/s from the --unit"));
  const Outcome bad = run_tool("fit '" + dps + "' --rate 100 --model arw --unit deg");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("unit of angle"));
  std::remove(dps.c_str());
}
