#include "io/units.hpp"

#include <cctype>

#include "io/input_options.hpp"
#include "math_constants.hpp"

namespace driftwatch::io {
namespace {

constexpr double kDeg = kPi / 180.0;

struct Entry {
  Unit unit;
  const char* aliases[3];   // further spellings for --unit (nullptr-terminated)
  const char* suffixes[4];  // column-name suffixes (nullptr-terminated)
};

constexpr Entry kUnits[] = {
    {{"rad/s", Quantity::kRate, 1.0, "rad/s"}, {nullptr}, {"_rad_s", "_rads", nullptr}},
    {{"mrad/s", Quantity::kRate, 1e-3, "rad/s"}, {nullptr}, {"_mrad_s", nullptr}},
    {{"deg/s", Quantity::kRate, kDeg, "rad/s"}, {"dps", nullptr}, {"_dps", "_deg_s", "_degs", nullptr}},
    {{"deg/h", Quantity::kRate, kDeg / 3600.0, "rad/s"}, {"dph", nullptr}, {"_dph", "_deg_h", nullptr}},
    {{"rad", Quantity::kAngle, 1.0, "rad"}, {nullptr}, {"_rad", nullptr}},
    {{"mrad", Quantity::kAngle, 1e-3, "rad"}, {nullptr}, {"_mrad", nullptr}},
    {{"deg", Quantity::kAngle, kDeg, "rad"}, {nullptr}, {"_deg", nullptr}},
    {{"m/s^2", Quantity::kAcceleration, 1.0, "m/s^2"}, {"mps2", "m/s2", nullptr}, {"_mps2", "_m_s2", nullptr}},
    {{"g", Quantity::kAcceleration, kStandardGravity_m_s2, "m/s^2"}, {nullptr}, {"_g", nullptr}},
    {{"mg", Quantity::kAcceleration, 1e-3 * kStandardGravity_m_s2, "m/s^2"}, {nullptr}, {"_mg", nullptr}},
};

bool ends_with_nocase(const std::string& s, const char* suffix) {
  const std::string t(suffix);
  if (t.size() >= s.size()) return false;  // the suffix alone is not a column name with a unit
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto a = static_cast<unsigned char>(s[s.size() - t.size() + i]);
    if (std::tolower(a) != static_cast<unsigned char>(t[i])) return false;
  }
  return true;
}

std::string suffix_examples() {
  std::string s;
  for (const Entry& e : kUnits) s += (s.empty() ? "" : ", ") + std::string(e.suffixes[0]);
  return s;
}

}  // namespace

const Unit* find_unit(const std::string& text) {
  for (const Entry& e : kUnits) {
    if (text == e.unit.name) return &e.unit;
    for (const char* const* a = e.aliases; *a != nullptr; ++a) {
      if (text == *a) return &e.unit;
    }
  }
  return nullptr;
}

const Unit* unit_from_column(const std::string& column_name) {
  // Longest matching suffix wins ("_mrad_s" before "_rad_s", "_mg" before "_g").
  const Unit* best = nullptr;
  std::size_t best_len = 0;
  for (const Entry& e : kUnits) {
    for (const char* const* s = e.suffixes; *s != nullptr; ++s) {
      const std::string suf(*s);
      if (suf.size() > best_len && ends_with_nocase(column_name, *s)) {
        best = &e.unit;
        best_len = suf.size();
      }
    }
  }
  return best;
}

const char* to_string(Quantity q) {
  switch (q) {
    case Quantity::kRate: return "rate";
    case Quantity::kAngle: return "angle";
    case Quantity::kAcceleration: return "acceleration";
  }
  return "unknown";
}

std::string unit_names(Quantity q) {
  std::string s;
  for (const Entry& e : kUnits) {
    if (e.unit.quantity == q) s += (s.empty() ? "" : ", ") + std::string(e.unit.name);
  }
  return s;
}

const Unit& resolve_unit(const std::string& option, const std::string& column_name, Quantity q, std::string& from) {
  const Unit* col = unit_from_column(column_name);
  if (option.empty()) {
    if (col == nullptr) {
      throw UsageError("column '" + column_name + "' has no unit in its name and no --unit was given: give --unit (" +
                       unit_names(q) + "); a column name ending in a unit suffix (" + suffix_examples() +
                       ") carries one");
    }
    if (col->quantity != q) {
      throw UsageError("column '" + column_name + "' is in " + col->name + " (" + to_string(col->quantity) +
                       "), the command needs a " + to_string(q) + " (" + unit_names(q) + ")");
    }
    from = "column name '" + column_name + "'";
    return *col;
  }
  const Unit* u = find_unit(option);
  if (u == nullptr) {
    throw UsageError("--unit '" + option + "' is not a known unit (" + to_string(q) + ": " + unit_names(q) + ")");
  }
  if (u->quantity != q) {
    throw UsageError("--unit " + option + " is a unit of " + std::string(to_string(u->quantity)) + ", the input is a " +
                     to_string(q) + " (use " + unit_names(q) + ")");
  }
  if (col != nullptr && col->quantity != u->quantity) {
    throw UsageError("--unit " + option + " contradicts the column name '" + column_name + "' (" + col->name + ")");
  }
  from = "--unit";
  return *u;
}

}  // namespace driftwatch::io
