// common/modelio: both shapes read, the full shape round-trips, every bad input is a clear error.
#include <catch2/catch.hpp>
#include <string>

#include "modelio/model_file.hpp"

using namespace driftwatch;
using model::Component;

namespace {
std::string error_of(const std::string& text) {
  try {
    modelio::parse_model(text, "m.json");
  } catch (const modelio::ModelError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("model file: plain and full shapes") {
  const auto a = modelio::parse_model(R"({"arw":{"N":1e-4},"gm_angle":{"sigma":2e-3,"alpha":0.05}})", "a");
  CHECK(a.params.get(Component::kArw) == 1e-4);
  CHECK(a.params.get(Component::kGmAngle, 1) == 0.05);
  CHECK_FALSE(a.params.has(Component::kBias));
  const auto b = modelio::parse_model(
      R"({"components":["arw","bias"],"params":{"arw":{"N":{"value":1e-4,"stderr":2e-6,"unit":"rad/s^0.5"}},"bias":{"a1":-3e-6}},"chi2_dof":1.2,"units":"SI"})",
      "b");
  CHECK(b.params.get(Component::kBias) == -3e-6);
  CHECK(b.has_stderr[static_cast<std::size_t>(Component::kArw)][0]);
  CHECK(b.stderr_si[static_cast<std::size_t>(Component::kArw)][0] == 2e-6);
  CHECK(b.chi2_dof == 1.2);
  // Round trip.
  const auto c = modelio::parse_model(modelio::write_model(b), "c");
  CHECK(c.params.get(Component::kArw) == 1e-4);
  CHECK(c.params.get(Component::kBias) == -3e-6);
  CHECK(c.stderr_si[static_cast<std::size_t>(Component::kArw)][0] == 2e-6);
  CHECK(c.chi2_dof == 1.2);
}

TEST_CASE("model file: a three-parameter component (resonance) keeps its third parameter both ways") {
  const auto a = modelio::parse_model(R"({"resonance":{"sigma":4e-3,"beta":2.8,"f0":19.5}})", "r");
  CHECK(a.params.get(Component::kResonance, 0) == 4e-3);
  CHECK(a.params.get(Component::kResonance, 1) == 2.8);
  CHECK(a.params.get(Component::kResonance, 2) == 19.5);
  const auto b = modelio::parse_model(modelio::write_model(a), "r2");
  CHECK(b.params.get(Component::kResonance, 2) == 19.5);
  CHECK_THROWS_WITH(modelio::parse_model(R"({"resonance":{"sigma":4e-3,"beta":2.8,"f0":0}})", "r3"),
                    Catch::Contains("resonance.f0") && Catch::Contains("> 0"));
}

TEST_CASE("model file: errors say what and where") {
  CHECK_THAT(error_of("{"), Catch::Contains("m.json: not valid JSON"));
  CHECK_THAT(error_of("[1]"), Catch::Contains("must be a JSON object"));
  CHECK_THAT(error_of(R"({"arv":{"N":1}})"), Catch::Contains("unknown component 'arv'") && Catch::Contains("arw"));
  CHECK_THAT(error_of(R"({"arw":{"Q":1}})"), Catch::Contains("arw: unknown parameter 'Q' (expected: N)"));
  CHECK_THAT(error_of(R"({"gm_angle":{"sigma":1}})"), Catch::Contains("gm_angle: missing parameter 'alpha'"));
  CHECK_THAT(error_of(R"({"arw":{"N":-1}})"), Catch::Contains("arw.N: must be >= 0"));
  CHECK_THAT(error_of(R"({"gm_rate":{"sigma":1,"beta":0}})"), Catch::Contains("gm_rate.beta: must be > 0"));
  CHECK_THAT(error_of(R"({"arw":{"N":"1e-4"}})"), Catch::Contains("arw.N: expected a number, got string"));
  CHECK_THAT(error_of(R"({"arw":5})"), Catch::Contains("arw: expected an object of parameters"));
  CHECK_THAT(error_of(R"({"params":{"arw":{"N":{"value":1,"stderr":-1}}}})"), Catch::Contains("arw.N.stderr: negative"));
  CHECK_THAT(error_of(R"({"params":{"arw":{"N":{"stderr":1}}}})"), Catch::Contains("arw.N: missing \"value\""));
  CHECK_THAT(error_of(R"({"params":{"arw":{"N":{"value":1,"unit":"deg/h^0.5"}}}})"), Catch::Contains("arw.N.unit"));
  CHECK_THAT(error_of(R"({"params":{"arw":{"N":1}},"units":"deg"})"), Catch::Contains("SI"));
  CHECK_THAT(error_of(R"({"components":["arw","rrw"],"params":{"arw":{"N":1}}})"), Catch::Contains("lists 'rrw'"));
  CHECK_THAT(error_of(R"({"components":[],"params":{"arw":{"N":1}}})"), Catch::Contains("does not list it"));
  CHECK(error_of(R"({"bias":{"a1":-1}})").empty());  // a1 may be negative
}
