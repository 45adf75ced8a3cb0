// The reference model the daemon compares against: a JSON file, either the plain shape
// {"arw": {"N": 1e-4}, "rrw": {"K": 2e-7}, ...} (SI units, names from core/model/components.hpp) or what
// `driftlab fit --json` prints (an object with "params", each parameter an object with "value"); read by
// common/modelio, the project's one model-file reader.
#pragma once

#include <cstddef>
#include <string>

#include "model/components.hpp"
#include "monitor/config.hpp"

namespace driftwatch::firmware {

// How well the file says each parameter is known (core/monitor/config.hpp).
using monitor::ReferenceQuality;

// The largest model file read (a `driftlab fit --json` output is a few KiB).
inline constexpr std::size_t kMaxModelBytes = 4U << 20;
// "" on success, else "model <path>: <what and where>" (also for a file that is not a regular file or is larger
// than kMaxModelBytes). `quality` (optional) receives the per-parameter standing.
std::string load_reference_model(const std::string& path, model::Params& out, ReferenceQuality* quality = nullptr);
std::string parse_reference_model(const std::string& text, const std::string& where, model::Params& out,
                                  ReferenceQuality* quality = nullptr);

}  // namespace driftwatch::firmware
