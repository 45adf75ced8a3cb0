// The JSON object of a recording's time axis (io/time_axis.hpp: `--time-column`), the same in every driftlab
// command that takes a time column (sf, fit, characterise): the inferred rate, gaps and jitter. Host code.
#pragma once

#include <nlohmann/json.hpp>

#include "io/time_axis.hpp"

namespace driftwatch::host {

nlohmann::ordered_json time_axis_json(const io::TimeAxis& axis);

}  // namespace driftwatch::host
