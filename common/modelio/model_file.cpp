#include "modelio/model_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli/printable.hpp"

namespace driftwatch::modelio {
namespace {

using nlohmann::json;

std::string known_components() {
  std::string s;
  for (const model::ComponentInfo& ci : model::kComponents) s += (s.empty() ? "" : ", ") + std::string(ci.name);
  return s;
}

std::string expected_params(const model::ComponentInfo& ci) {
  std::string s;
  for (std::size_t k = 0; k < ci.param_count; ++k) s += (k ? ", " : "") + std::string(ci.params[k].name);
  return s;
}

// Which values a parameter may take.
enum class Domain { kAny, kNonNegative, kPositive };
Domain domain(model::Component c, std::size_t k) {
  using model::Component;
  switch (c) {
    case Component::kBias:
    case Component::kRamp:
    case Component::kPoly: return Domain::kAny;
    case Component::kGmAngle:
    case Component::kGmRate:
    case Component::kSinusoid:
    case Component::kResonance: return k == 0 ? Domain::kNonNegative : Domain::kPositive;
    case Component::kBiasStep: return k == 0 ? Domain::kAny : Domain::kNonNegative;
    default: return Domain::kNonNegative;
  }
}

double number(const json& v, const std::string& where) {
  if (!v.is_number()) throw ModelError(where + ": expected a number, got " + std::string(v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw ModelError(where + ": not a finite number");
  return x;
}

// nlohmann::json keeps the last of two equal keys silently; a model file with "arw" twice is ambiguous, so
// the parser callback refuses it, naming the key and the object that holds it.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}
  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        objects_.push_back(Object{{}, objects_.empty() ? std::string("the top level") : objects_.back().last, {}});
        break;
      case json::parse_event_t::object_end:
        if (!objects_.empty()) objects_.pop_back();
        break;
      case json::parse_event_t::key: {
        if (objects_.empty() || !parsed.is_string()) break;
        Object& o = objects_.back();
        const std::string key = parsed.get<std::string>();
        if (std::find(o.keys.begin(), o.keys.end(), key) != o.keys.end()) {
          throw ModelError(source_ + ": key \"" + cli::printable(key) + "\" appears twice in " +
                           (o.name == "the top level" ? o.name : "\"" + cli::printable(o.name) + "\""));
        }
        o.keys.push_back(key);
        o.last = key;
        break;
      }
      default: break;
    }
    return true;
  }

 private:
  struct Object {
    std::vector<std::string> keys;
    std::string name;
    std::string last;
  };
  std::string source_;
  std::vector<Object> objects_;
};

}  // namespace

ModelFile parse_model(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text, DuplicateKeyCheck(source));
  } catch (const json::parse_error& e) {
    throw ModelError(source + ": not valid JSON (byte " + std::to_string(e.byte) + "): " + cli::printable(e.what(), 200));
  }
  if (!j.is_object()) throw ModelError(source + ": a model file must be a JSON object, got " + std::string(j.type_name()));
  ModelFile m;
  const bool full = j.contains("params");
  const json& comps = full ? j["params"] : j;
  if (!comps.is_object()) throw ModelError(source + ": \"params\" must be an object of components");
  if (full) {
    if (j.contains("chi2_dof") && !j["chi2_dof"].is_null()) {
      m.chi2_dof = number(j["chi2_dof"], source + ": chi2_dof");
      m.has_chi2_dof = true;
    }
    if (j.contains("units")) {
      const json& u = j["units"];
      if (u.is_string()) {
        if (u.get<std::string>() != "SI") {
          throw ModelError(source + ": units: '" + cli::printable(u.get<std::string>()) + "' — model files are in SI units (\"SI\")");
        }
      } else if (u.is_object()) {
        for (auto it = u.begin(); it != u.end(); ++it) {
          model::Component c{};
          if (!model::component_from_name(it.key().c_str(), c)) {
            throw ModelError(source + ": units: unknown component '" + cli::printable(it.key()) + "'");
          }
          if (!it.value().is_object()) throw ModelError(source + ": units." + it.key() + ": expected an object");
          const model::ComponentInfo& ci = model::info(c);
          for (auto p = it.value().begin(); p != it.value().end(); ++p) {
            bool ok = false;
            for (std::size_t k = 0; k < ci.param_count; ++k) {
              if (p.key() == ci.params[k].name) {
                ok = p.value().is_string() && p.value().get<std::string>() == ci.params[k].unit;
                if (!ok) {
                  throw ModelError(source + ": units." + cli::printable(it.key()) + "." + cli::printable(p.key()) + ": expected \"" + ci.params[k].unit +
                                   "\" (model files are SI)");
                }
              }
            }
            if (!ok) throw ModelError(source + ": units." + cli::printable(it.key()) + ": unknown parameter '" + cli::printable(p.key()) + "'");
          }
        }
      } else {
        throw ModelError(source + ": units: expected \"SI\" or an object of units");
      }
    }
  }
  for (auto it = comps.begin(); it != comps.end(); ++it) {
    model::Component c{};
    if (!model::component_from_name(it.key().c_str(), c)) {
      throw ModelError(source + ": unknown component '" + cli::printable(it.key()) + "' (known: " + known_components() + ")");
    }
    const model::ComponentInfo& ci = model::info(c);
    const auto cidx = static_cast<std::size_t>(c);
    const std::string where = source + ": " + ci.name;
    if (!it.value().is_object()) {
      throw ModelError(where + ": expected an object of parameters {" + expected_params(ci) + "}, got " +
                       std::string(it.value().type_name()));
    }
    for (auto p = it.value().begin(); p != it.value().end(); ++p) {
      bool known = false;
      for (std::size_t k = 0; k < ci.param_count; ++k) known = known || p.key() == ci.params[k].name;
      if (!known) throw ModelError(where + ": unknown parameter '" + cli::printable(p.key()) + "' (expected: " + expected_params(ci) + ")");
    }
    double v[model::kMaxParams] = {};
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      const std::string pw = where + "." + ci.params[k].name;
      if (!it.value().contains(ci.params[k].name)) {
        throw ModelError(where + ": missing parameter '" + ci.params[k].name + "' (" + ci.params[k].unit + ")");
      }
      const json& pv = it.value()[ci.params[k].name];
      if (pv.is_object()) {
        for (auto f = pv.begin(); f != pv.end(); ++f) {
          if (f.key() != "value" && f.key() != "stderr" && f.key() != "unit" && f.key() != "unresolved") {
            throw ModelError(pw + ": unknown field '" + cli::printable(f.key()) + "' (expected value, stderr, unit, unresolved)");
          }
        }
        if (!pv.contains("value")) throw ModelError(pw + ": missing \"value\"");
        v[k] = number(pv["value"], pw + ".value");
        if (pv.contains("stderr") && !pv["stderr"].is_null()) {
          const double se = number(pv["stderr"], pw + ".stderr");
          if (se < 0.0) throw ModelError(pw + ".stderr: negative (" + std::to_string(se) + ")");
          m.stderr_si[cidx][k] = se;
          m.has_stderr[cidx][k] = true;
        }
        if (pv.contains("unit")) {
          if (!pv["unit"].is_string() || pv["unit"].get<std::string>() != ci.params[k].unit) {
            throw ModelError(pw + ".unit: expected \"" + std::string(ci.params[k].unit) + "\" (model files are SI)");
          }
        }
        if (pv.contains("unresolved")) {
          if (!pv["unresolved"].is_boolean()) throw ModelError(pw + ".unresolved: expected true or false");
          m.unresolved[cidx][k] = pv["unresolved"].get<bool>();
        }
      } else {
        v[k] = number(pv, pw);
      }
      const Domain d = domain(c, k);
      if (d == Domain::kNonNegative && v[k] < 0.0) throw ModelError(pw + ": must be >= 0, got " + std::to_string(v[k]));
      if (d == Domain::kPositive && !(v[k] > 0.0)) throw ModelError(pw + ": must be > 0, got " + std::to_string(v[k]));
    }
    m.params.set(c, v[0], v[1], v[2]);
  }
  if (full && j.contains("components")) {
    const json& list = j["components"];
    if (!list.is_array()) throw ModelError(source + ": \"components\" must be an array of names");
    bool listed[model::kComponentCount] = {};
    for (const json& n : list) {
      if (!n.is_string()) throw ModelError(source + ": components: expected names, got " + std::string(n.type_name()));
      model::Component c{};
      if (!model::component_from_name(n.get<std::string>().c_str(), c)) {
        throw ModelError(source + ": components: unknown component '" + cli::printable(n.get<std::string>()) + "' (known: " +
                         known_components() + ")");
      }
      if (!m.params.has(c)) throw ModelError(source + ": components lists '" + cli::printable(n.get<std::string>()) + "' but params has none");
      listed[static_cast<std::size_t>(c)] = true;
    }
    for (std::size_t i = 0; i < model::kComponentCount; ++i) {
      if (m.params.present[i] && !listed[i]) {
        throw ModelError(source + ": params has '" + model::kComponents[i].name + "' but components does not list it");
      }
    }
  }
  return m;
}

ModelFile read_model_file(const std::string& path) {
  std::string text;
  if (path == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
    return parse_model(text, "<stdin>");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open model file: " + std::strerror(errno));
  // A model file is a few kB; a cap keeps /dev/zero or a wrong multi-GB file from filling memory.
  constexpr std::size_t kMaxModelBytes = std::size_t{1} << 24U;
  text.resize(kMaxModelBytes + 1U);
  in.read(&text[0], static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxModelBytes) {
    throw ModelError(path + ": larger than " + std::to_string(kMaxModelBytes) + " bytes: not a model file");
  }
  if (in.bad()) throw ModelError(path + ": cannot read model file: " + std::strerror(errno));
  return parse_model(text, path);
}

std::string write_model(const ModelFile& m, int indent) {
  json j = json::object();
  json comps = json::array();
  json params = json::object();
  for (std::size_t i = 0; i < model::kComponentCount; ++i) {
    if (!m.params.present[i]) continue;
    const model::ComponentInfo& ci = model::kComponents[i];
    comps.push_back(ci.name);
    json c = json::object();
    for (std::size_t k = 0; k < ci.param_count; ++k) {
      json p = json::object();
      p["value"] = m.params.value[i][k];
      if (m.has_stderr[i][k]) {
        if (std::isfinite(m.stderr_si[i][k])) {
          p["stderr"] = m.stderr_si[i][k];
        } else {
          p["stderr"] = nullptr;
        }
      }
      if (m.unresolved[i][k]) p["unresolved"] = true;
      p["unit"] = ci.params[k].unit;
      c[ci.params[k].name] = p;
    }
    params[ci.name] = c;
  }
  j["components"] = comps;
  j["params"] = params;
  if (m.has_chi2_dof) {
    if (std::isfinite(m.chi2_dof)) {
      j["chi2_dof"] = m.chi2_dof;
    } else {
      j["chi2_dof"] = nullptr;
    }
  }
  j["units"] = "SI";
  if (!m.extra_json.empty()) {
    const json extra = json::parse("{" + m.extra_json + "}");
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  }
  return j.dump(indent);
}

}  // namespace driftwatch::modelio
