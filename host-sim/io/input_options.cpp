#include "io/input_options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "io/input_error.hpp"
#include "sf/estimator.hpp"

namespace driftwatch::io {

double parse_positive(const std::string& opt, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || errno == ERANGE || !std::isfinite(v) || !(v > 0.0)) {
    throw UsageError(opt + " expects a positive finite number, got '" + printable(text) + "'");
  }
  return v;
}

std::uint64_t parse_count(const std::string& opt, const std::string& text, std::uint64_t max) {
  if (text.empty() || text.size() > 19U || text.find_first_not_of("0123456789") != std::string::npos) {
    throw UsageError(opt + " expects a positive integer, got '" + printable(text) + "'");
  }
  const std::uint64_t v = std::stoull(text);
  if (v == 0U || v > max) {
    throw UsageError(opt + " expects an integer in 1.." + std::to_string(max) + ", got '" + printable(text) + "'");
  }
  return v;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = text.find(',', start);
    out.push_back(text.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) break;
    start = c + 1U;
  }
  return out;
}

namespace {

// The shared options and whether each takes a value; `group` says which InputOptionSet flag enables it.
struct Shared {
  const char* name;
  bool InputOptionSet::*group;  // nullptr: always accepted
};
constexpr Shared kShared[] = {
    {"--column", nullptr},         {"--rate", nullptr},           {"--tau0", nullptr},
    {"--unit", nullptr},           {"--kind", &InputOptionSet::kind}, {"--orders", &InputOptionSet::orders},
    {"--taus", &InputOptionSet::taus}, {"--overlap", &InputOptionSet::overlap}, {"--binary", &InputOptionSet::binary},
    {"--lsb", &InputOptionSet::binary},
};

void apply_shared(const std::string& a, const std::string& value, InputOptions& o, bool& have_rate, bool& have_period,
                  bool& have_lsb) {
  if (a == "--column") {
    o.column = value;
  } else if (a == "--kind") {
    if (value != "rate" && value != "angle") throw UsageError("--kind expects rate or angle, got '" + printable(value) + "'");
    o.rate_kind = value == "rate";
  } else if (a == "--rate") {
    o.tau0_s = 1.0 / parse_positive(a, value);
    have_rate = true;
  } else if (a == "--tau0") {
    o.tau0_s = parse_positive(a, value);
    have_period = true;
  } else if (a == "--unit") {
    if (value.empty()) throw UsageError("--unit expects a unit name");
    o.unit = value;
  } else if (a == "--orders") {
    o.orders.clear();
    for (const std::string& s : split_list(value)) {
      o.orders.push_back(static_cast<unsigned>(parse_count("--orders", s, sf::kMaxOrder)));
    }
    std::sort(o.orders.begin(), o.orders.end());
    o.orders.erase(std::unique(o.orders.begin(), o.orders.end()), o.orders.end());
  } else if (a == "--taus") {
    if (value == "octave") {
      o.ladder = TauLadder::kOctave;
    } else if (value == "decade") {
      o.ladder = TauLadder::kDecade;
    } else if (value == "all") {
      o.ladder = TauLadder::kAll;
    } else {
      o.ladder = TauLadder::kList;
      o.m_list.clear();
      for (const std::string& s : split_list(value)) {
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) {
          throw UsageError("--taus expects octave, decade, all or a comma-separated list of m >= 1, got '" + printable(value) + "'");
        }
        o.m_list.push_back(static_cast<std::uint32_t>(parse_count("--taus", s, 0xFFFFFFFFU)));
      }
    }
  } else if (a == "--overlap") {
    o.overlap_p = value == "full" ? 0U : static_cast<std::uint32_t>(parse_count("--overlap", value, 0xFFFFFFFFU));
  } else if (a == "--binary") {
    if (value != "i32le") throw UsageError("--binary supports only i32le, got '" + printable(value) + "'");
    o.binary = true;
  } else if (a == "--lsb") {
    o.lsb = parse_positive(a, value);
    have_lsb = true;
  }
}

}  // namespace

InputOptions parse_input_options(int argc, const char* const* argv, const InputOptionSet& accepted,
                                 const std::vector<CommandOption>& command_options,
                                 const CommandOptionHandler& handler) {
  InputOptions o;
  bool have_input = false;
  bool have_rate = false;
  bool have_period = false;
  bool have_lsb = false;
  std::vector<std::string> seen;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    std::string value;
    bool inline_value = false;
    if (a.size() > 2U && a.compare(0, 2U, "--") == 0) {
      const std::size_t eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1U);
        a.resize(eq);
        inline_value = true;
      }
    } else if (a != "-" && !a.empty() && a[0] == '-') {
      if (a == "-h") throw UsageError("");
      throw UsageError("unknown option '" + printable(a) + "'");
    } else {
      if (have_input && !accepted.many_inputs) {
        throw UsageError("more than one INPUT ('" + printable(o.input) + "' and '" + printable(a) + "')");
      }
      if (!have_input) o.input = a;
      o.inputs.push_back(a);
      have_input = true;
      continue;
    }
    if (a == "--help") throw UsageError("");
    // One value per option: "--rate 100 --rate 200" is a mistake, not "the last one wins".
    if (std::find(seen.begin(), seen.end(), a) != seen.end()) throw UsageError(printable(a) + " given more than once");
    seen.push_back(a);
    bool shared = false;
    bool not_here = false;  // a shared option this command does not take
    for (const Shared& s : kShared) {
      if (a != s.name) continue;
      shared = s.group == nullptr || accepted.*(s.group);
      not_here = !shared;
    }
    const CommandOption* own = nullptr;
    for (const CommandOption& c : command_options) {
      if (a == c.name) own = &c;
    }
    if (not_here && own == nullptr) throw UsageError(a + " does not apply to this command");
    if (!shared && own == nullptr) throw UsageError("unknown option '" + printable(a) + "'");
    const bool takes_value = shared || own->takes_value;
    if (!takes_value) {
      if (inline_value) throw UsageError(a + " takes no value");
      if (handler) handler(a, "");
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= argc) throw UsageError(a + " needs a value");
      value = argv[++i];
    }
    if (shared) {
      apply_shared(a, value, o, have_rate, have_period, have_lsb);
    } else if (handler) {
      handler(a, value);
    }
  }
  if (!have_input) throw UsageError("missing INPUT (a file name, or - for standard input)");
  if (have_rate && have_period) throw UsageError("give either --rate HZ or --tau0 S, not both");
  if (!have_rate && !have_period) throw UsageError("missing --rate HZ or --tau0 S (the sample period)");
  if (o.binary && !have_lsb) throw UsageError("--binary i32le needs --lsb VALUE (input unit per count)");
  if (!o.binary && have_lsb) throw UsageError("--lsb applies to --binary input only (text input chooses its LSB)");
  if (o.binary && !o.column.empty()) throw UsageError("--column does not apply to --binary input (one column)");
  return o;
}

Recording read_input(const InputOptions& o, unsigned max_order) {
  if (o.binary) return read_binary_i32le(o.input, o.lsb);
  TextOptions t;
  if (!o.column.empty()) t.columns.push_back(o.column);
  t.integrate = o.rate_kind;
  t.max_order = max_order;
  return read_text(o.input, t);
}

SfRequest sf_request(const InputOptions& o, const Column& col) {
  SfRequest req;
  req.kind = o.rate_kind ? sf::InputKind::kRateCounts : sf::InputKind::kAngleCounts;
  req.orders = o.orders;
  req.ladder = o.ladder;
  req.m_list = o.m_list;
  req.overlap_p = o.overlap_p;
  req.tau0_s = o.tau0_s;
  req.lsb = col.quant.lsb;
  req.sample_error_bound = col.quant.error_bound;
  return req;
}

}  // namespace driftwatch::io
