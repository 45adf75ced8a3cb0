// The reference model the daemon compares against: a JSON file, either the plain shape
// {"arw": {"N": 1e-4}, "rrw": {"K": 2e-7}, ...} (SI units, names from core/model/components.hpp) or what
// `driftlab fit --json` prints (an object with "params", each parameter an object with "value"); read by
// common/modelio, the project's one model-file reader.
#pragma once

#include <cstddef>
#include <string>

#include "model/components.hpp"

namespace driftwatch::firmware {

// How well the file says each parameter is known; sent in the state field of the model-parameter frames
// (PGN 0xFF31). A parameter is poorly constrained when the fit marked it "unresolved" or its standard error
// is not below its magnitude (|value| <= 1 sigma: the data cannot tell it from zero). A plain-shape file
// carries no uncertainty, so nothing in it is poorly constrained.
struct ReferenceQuality {
  bool poorly_constrained[model::kComponentCount][model::kMaxParams] = {};
};

// The largest model file read (a `driftlab fit --json` output is a few KiB).
inline constexpr std::size_t kMaxModelBytes = 4U << 20;
// "" on success, else "model <path>: <what and where>" (also for a file that is not a regular file or is larger
// than kMaxModelBytes). `quality` (optional) receives the per-parameter standing.
std::string load_reference_model(const std::string& path, model::Params& out, ReferenceQuality* quality = nullptr);
std::string parse_reference_model(const std::string& text, const std::string& where, model::Params& out,
                                  ReferenceQuality* quality = nullptr);

}  // namespace driftwatch::firmware
