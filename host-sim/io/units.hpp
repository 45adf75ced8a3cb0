// The one unit table of the host tools: every physical unit an input may be in, its quantity, its factor to
// SI and the column-name suffixes that carry it. driftlab fit, explain (and every command that converts a
// recording to SI) take their unit from here, so a unit is spelled and converted the same way everywhere,
// and never assumed: it comes from --unit or from the column's name, else the command stops (UsageError).
//
//   quantity      unit     to SI             column suffixes
//   rate          rad/s    1 rad/s           _rad_s _rads
//                 mrad/s   1e-3 rad/s        _mrad_s
//                 deg/s    pi/180 rad/s      _dps _deg_s _degs
//                 deg/h    pi/180/3600 rad/s _dph _deg_h
//   angle         rad      1 rad             _rad
//                 mrad     1e-3 rad          _mrad
//                 deg      pi/180 rad        _deg
//   acceleration  m/s^2    1 m/s^2           _mps2 _m_s2
//                 g        9.80665 m/s^2     _g              (standard gravity, ISO 80000-3)
//                 mg       9.80665e-3 m/s^2  _mg
// Aliases accepted for --unit: dps (deg/s), dph (deg/h), mps2 and m/s2 (m/s^2). A suffix matches at the end
// of the column name, case-insensitively ("gyro_x_dps", "ACC_Z_G"). Host code (std::string, exceptions).
#pragma once

#include <string>

namespace driftwatch::io {

enum class Quantity { kRate, kAngle, kAcceleration };

struct Unit {
  const char* name;       // canonical spelling, printed
  Quantity quantity;
  double to_si;           // SI value of one unit (rad/s, rad or m/s^2)
  const char* si_name;    // "rad/s", "rad", "m/s^2"
};

inline constexpr double kStandardGravity_m_s2 = 9.80665;

// The unit named `text` (canonical or alias), or nullptr.
const Unit* find_unit(const std::string& text);

// The unit a column name carries by its suffix, or nullptr.
const Unit* unit_from_column(const std::string& column_name);

// "rate", "angle", "acceleration".
const char* to_string(Quantity q);

// The canonical names of a quantity's units, comma-separated ("rad/s, mrad/s, deg/s, deg/h").
std::string unit_names(Quantity q);

// The unit a command uses for a column: --unit (`option`, empty when not given) if given, else the column
// name's; it must be of quantity `q`. `from` is set to "--unit" or "column name '...'" (for the printout).
// Throws UsageError: "COLUMN: no unit: give --unit (rad/s, ...); a column name ending in _dps, ... carries
// one" when neither gives one, "--unit 'X' is not a known unit (...)", "--unit deg is a unit of angle, the
// input is a rate (use ...)"; "--unit deg/s contradicts the column name 'acc_x_g' (g)" when both
// disagree in quantity. A --unit of the column's quantity overrides the name's (a mislabelled column).
const Unit& resolve_unit(const std::string& option, const std::string& column_name, Quantity q, std::string& from);

}  // namespace driftwatch::io
