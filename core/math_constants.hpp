// Mathematical constants shared by the core and the host tools (one definition, so no file carries its own
// digits of pi). C++17 has no std::numbers.
#pragma once

namespace driftwatch {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace driftwatch
