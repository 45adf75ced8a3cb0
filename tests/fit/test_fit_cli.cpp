// driftlab fit / driftlab loop end to end: a simulated record (host-sim/sim) written as a CSV in deg/s, fitted
// with --json; the output must be a valid model file (host-sim/modelio) near the truth, and driftlab loop
// on it must give m_YD = a1 H0(0) of the fitted a1. Bad arguments exit non-zero with a message.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "modelio/model_file.hpp"
#include "sim/synth.hpp"
#include "tool_command.hpp"
#include "math_constants.hpp"

using namespace driftwatch;
using model::Component;

namespace {
// The runs' outputs and records, in a directory removed when the test binary exits.
const driftwatch::testing::Scratch& scratch() {
  static const driftwatch::testing::Scratch s("driftlab_fit_cli", std::string(DRIFTWATCH_BINARY_DIR) + "/host-sim/driftlab");
  return s;
}

struct Run {
  int status;
  std::string out;
  std::string err;
};

Run run(const std::string& args) {
  const driftwatch::testing::Outcome o = scratch().run(args);
  return {o.code, o.out, o.err};
}
}  // namespace

TEST_CASE("driftlab fit --json is a model file; driftlab loop reads it") {
  model::Params truth;
  truth.set(Component::kBias, 2e-5);
  truth.set(Component::kArw, 3e-4);
  truth.set(Component::kGmAngle, 1e-3, 0.05);
  const auto rates = sim::generate_rates(truth, 1.0, 20000, 42);
  const std::string csv = scratch().path("fit_cli_record.csv");
  {
    std::ofstream f(csv);
    f << "rate_deg_s\n";
    char b[40];
    for (double r : rates) {
      std::snprintf(b, sizeof b, "%.9e\n", r * 180.0 / driftwatch::kPi);
      f << b;
    }
  }
  const Run fit = run("fit " + csv + " --rate 1 --unit deg/s --orders 1 --model paper --json");
  CAPTURE(fit.err, "seed 42");
  REQUIRE(fit.status == 0);
  const modelio::ModelFile m = modelio::parse_model(fit.out, "driftlab fit output");
  REQUIRE(m.params.has(Component::kBias));
  REQUIRE(m.params.has(Component::kArw));
  REQUIRE(m.params.has(Component::kGmAngle));
  CHECK(m.has_chi2_dof);
  // The model's own components: the verdict is ok (fit/verdict.hpp), its limit reported.
  const auto fit_json = nlohmann::json::parse(fit.out);
  CHECK(fit_json["fit"]["status"] == "ok");
  CHECK(fit_json["fit"]["chi2_dof_limit"].get<double>() > fit_json["chi2_dof"].get<double>());
  // Near the truth (well within the fit's own error bars for this seed; loose on purpose).
  CHECK(m.params.get(Component::kBias) == Approx(2e-5).epsilon(0.3));
  CHECK(m.params.get(Component::kArw) == Approx(3e-4).epsilon(0.5));
  CHECK(m.params.get(Component::kGmAngle, 1) == Approx(0.05).epsilon(0.5));
  const std::string model_path = scratch().path("fit_cli_model.json");
  {
    std::ofstream f(model_path);
    f << fit.out;
  }
  const Run lp = run("loop --model " + model_path + " --num '1 0' --den '1 2' --json");
  CAPTURE(lp.err);
  REQUIRE(lp.status == 0);
  const auto j = nlohmann::json::parse(lp.out);
  CHECK(j["m_yd"].get<double>() == Approx(m.params.get(Component::kBias) / 2.0).epsilon(1e-9));
  CHECK(j["sigma_y"].get<double>() >= j["sigma_yr"].get<double>());
  // The human table names IEEE 952 units.
  const Run table = run("fit " + csv + " --rate 1 --unit deg/s --orders 1");
  CHECK(table.status == 0);
  CHECK_THAT(table.out, Catch::Contains("status ok"));
  CHECK_THAT(table.out, Catch::Contains("deg/sqrt(h)") && Catch::Contains("deg/h"));
}

TEST_CASE("driftlab fit: a model lacking the record's component is a misfit, exit 3, with a hint") {
  // White rate plus a rate random walk that dominates D^2 beyond ~200 s; fitted with arw alone.
  model::Params truth;
  truth.set(Component::kArw, 3e-4);
  truth.set(Component::kRrw, 3e-6);
  const auto rates = sim::generate_rates(truth, 1.0, 40000, 7);
  const std::string csv = scratch().path("fit_cli_misfit.csv");
  {
    std::ofstream f(csv);
    f << "rate\n";
    char b[40];
    for (double r : rates) {
      std::snprintf(b, sizeof b, "%.9e\n", r);
      f << b;
    }
  }
  const Run miss = run("fit " + csv + " --rate 1 --unit rad/s --orders 2,3 --model arw --json");
  CAPTURE(miss.err, "seed 7");
  CHECK(miss.status == 3);
  const auto j = nlohmann::json::parse(miss.out);
  CHECK(j["fit"]["status"] == "misfit");
  CHECK(j["chi2_dof"].get<double>() > j["fit"]["chi2_dof_limit"].get<double>());
  CHECK_THAT(miss.err, Catch::Contains("try driftlab explain") && Catch::Contains("above the model"));
  const Run full = run("fit " + csv + " --rate 1 --unit rad/s --orders 2,3 --model arw,rrw --json");
  CAPTURE(full.err);
  CHECK(full.status == 0);
  CHECK(nlohmann::json::parse(full.out)["fit"]["status"] == "ok");
}

TEST_CASE("driftlab fit / loop: bad arguments are clear errors") {
  const Run a = run("fit /nonexistent.csv --rate 1 --unit deg/s --model arw,nosuch");
  CHECK(a.status == 2);
  CHECK_THAT(a.err, Catch::Contains("unknown component 'nosuch'"));
  // A column named without a unit and no --unit: a usage error before the file is opened.
  const Run b = run("fit /nonexistent.csv --column rate --rate 1");
  CHECK(b.status == 2);
  CHECK_THAT(b.err, Catch::Contains("--unit"));
  const std::string model_path = scratch().path("fit_cli_plain.json");
  {
    std::ofstream f(model_path);
    f << R"({"bias":{"a1":1e-5},"arw":{"N":1e-4}})";
  }
  const Run c = run("loop --model " + model_path + " --num '1 0 0' --den '1 2'");
  CHECK(c.status == 2);
  CHECK_THAT(c.err, Catch::Contains("not proper"));
  const Run d = run("loop --model " + model_path + " --num '1' --den '1 2' --json");
  REQUIRE(d.status == 0);
  const auto j = nlohmann::json::parse(d.out);
  CHECK(j["m_yd"].is_null());
  CHECK(j["status"]["m_yd"] == "unbounded");
  std::ofstream(model_path) << R"({"arw":{"N":-1}})";
  const Run e = run("loop --model " + model_path + " --num '1 0' --den '1 2'");
  CHECK(e.status == 1);
  CHECK_THAT(e.err, Catch::Contains("arw.N: must be >= 0"));
}
