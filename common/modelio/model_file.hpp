// Model files: the drift model as JSON, in SI units and the component/parameter names of
// core/model/components.hpp. Two shapes are read:
//
//   plain:  {"arw": {"N": 1e-4}, "gm_angle": {"sigma": 2e-3, "alpha": 0.05}}
//   full (what `driftlab fit --json` writes):
//     {"components": ["arw", "gm_angle"],
//      "params": {"arw": {"N": {"value": 1e-4, "stderr": 2e-6, "unit": "rad/s^0.5"}}, ...},
//      "chi2_dof": 1.03, "units": "SI", ...}
//   In "params" a parameter may also be a plain number. Extra top-level keys of the full shape are kept
//   out of the model (informative: "fit", "poly_order", ...).
//
// Checks, each a ModelError whose message says what and where ("FILE: arw.N: ..."): not JSON; not an object;
// unknown component (the known ones are listed); unknown parameter (the expected ones are listed); missing
// parameter; a value that is not a number, not finite, negative where the model needs >= 0 (amplitudes) or
// > 0 (alpha, beta, f); a negative stderr; a "unit" (per parameter) other than the model's SI unit; a
// "units" that is neither "SI" nor an object of those units; a "components" list that disagrees with
// "params" (listed without parameters, or parameters not listed). Host-side; throws.
#pragma once

#include <stdexcept>
#include <string>

#include "model/components.hpp"

namespace driftwatch::modelio {

class ModelError : public std::runtime_error {
 public:
  explicit ModelError(const std::string& what) : std::runtime_error(what) {}
};

struct ModelFile {
  model::Params params;
  bool has_stderr[model::kComponentCount][model::kMaxParams] = {};
  double stderr_si[model::kComponentCount][model::kMaxParams] = {};
  bool unresolved[model::kComponentCount][model::kMaxParams] = {};  // written as "unresolved": true
  bool has_chi2_dof = false;
  double chi2_dof = 0.0;
  std::string extra_json;  // written verbatim as additional top-level members (a JSON object's body), may be empty
};

// Parses `text`; `source` names it in messages (a path, "<stdin>").
ModelFile parse_model(const std::string& text, const std::string& source);
// Reads and parses a file ("-": standard input).
ModelFile read_model_file(const std::string& path);
// The full shape, pretty-printed with `indent` spaces (-1: one line). Non-finite stderr is written as null
// with "unresolved": true where flagged.
std::string write_model(const ModelFile& m, int indent = 2);

}  // namespace driftwatch::modelio
