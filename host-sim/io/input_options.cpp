#include "io/input_options.hpp"

#include <algorithm>

#include "cli/argv.hpp"
#include "io/input_error.hpp"
#include "io/time_axis.hpp"
#include "sf/estimator.hpp"

namespace driftwatch::io {

namespace {

// The shared options; `group` says which InputOptionSet flag enables each (nullptr: always accepted).
struct Shared {
  const char* name;
  bool InputOptionSet::*group;
};
constexpr Shared kShared[] = {
    {"--column", nullptr},         {"--rate", nullptr},           {"--tau0", nullptr},
    {"--unit", nullptr},           {"--kind", &InputOptionSet::kind}, {"--orders", &InputOptionSet::orders},
    {"--taus", &InputOptionSet::taus}, {"--overlap", &InputOptionSet::overlap}, {"--binary", &InputOptionSet::binary},
    {"--lsb", &InputOptionSet::binary},    {"--time-column", &InputOptionSet::time},
    {"--time-unit", &InputOptionSet::time},
};

struct Seen {
  bool rate = false;
  bool period = false;
  bool lsb = false;
};

void apply_shared(const std::string& a, const std::string& value, InputOptions& o, Seen& seen) {
  if (a == "--column") {
    o.column = value;
  } else if (a == "--kind") {
    o.rate_kind = cli::parse_choice(a, value, {"rate", "angle"}) == "rate";
  } else if (a == "--rate") {
    o.tau0_s = 1.0 / parse_positive(a, value);
    seen.rate = true;
  } else if (a == "--tau0") {
    o.tau0_s = parse_positive(a, value);
    seen.period = true;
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
    seen.lsb = true;
  } else if (a == "--time-column") {
    if (value.empty()) throw UsageError("--time-column expects a column name or index");
    o.time_column = value;
  } else if (a == "--time-unit") {
    if (time_unit_seconds(value) == 0.0) throw UsageError("--time-unit expects s, ms, us or ns, got '" + printable(value) + "'");
    o.time_unit = value;
  }
}

}  // namespace

InputOptions parse_input_options(int argc, const char* const* argv, const InputOptionSet& accepted,
                                 const std::vector<CommandOption>& command_options,
                                 const CommandOptionHandler& handler) {
  InputOptions o;
  bool have_input = false;
  Seen seen;
  std::vector<cli::Option> table;
  auto own = [&](const std::string& name) {
    for (const CommandOption& c : command_options)
      if (c.name == name) return true;
    return false;
  };
  for (const Shared& s : kShared) {
    const std::string name = s.name;
    if (s.group == nullptr || accepted.*(s.group)) {
      table.push_back(cli::value_option(name, [&o, &seen, name](const std::string& v) { apply_shared(name, v, o, seen); }));
    } else if (!own(name)) {
      const std::string why = accepted.reason.empty() ? "" : " (" + accepted.reason + ")";
      table.push_back(cli::value_option(name, [name, why](const std::string&) {
        throw UsageError(name + " does not apply to this command" + why);
      }));
    }
  }
  for (const CommandOption& c : command_options) {
    const std::string name = c.name;
    table.push_back(cli::Option{name, c.takes_value, [&handler, name](const std::string& v) { if (handler) handler(name, v); },
                                false, {}});
  }
  cli::parse(argc, argv, table, [&](const std::string& a) {
    if (have_input && !accepted.many_inputs) {
      throw UsageError("more than one INPUT ('" + printable(o.input) + "' and '" + printable(a) + "')");
    }
    if (!have_input) o.input = a;
    o.inputs.push_back(a);
    have_input = true;
  });
  if (!have_input) throw UsageError("missing INPUT (a file name, or - for standard input)");
  if (seen.rate && seen.period) throw UsageError("give either --rate HZ or --tau0 S, not both");
  const bool timed = !o.time_column.empty();
  if (timed && (seen.rate || seen.period)) {
    throw UsageError("give either --rate / --tau0 or --time-column, not both (the time column gives the rate)");
  }
  if (!o.time_unit.empty() && !timed) throw UsageError("--time-unit applies with --time-column only");
  if (!seen.rate && !seen.period && !timed) {
    throw UsageError(accepted.time ? "missing --rate HZ, --tau0 S or --time-column NAME (the sample period)"
                                   : "missing --rate HZ or --tau0 S (the sample period)");
  }
  if (o.binary && !seen.lsb) throw UsageError("--binary i32le needs --lsb VALUE (input unit per count)");
  if (!o.binary && seen.lsb) throw UsageError("--lsb applies to --binary input only (text input chooses its LSB)");
  if (o.binary && !o.column.empty()) throw UsageError("--column does not apply to --binary input (one column)");
  if (timed) {
    if (o.binary) throw UsageError("--time-column does not apply to --binary input (counts only)");
    if (o.column.empty() && !accepted.own_columns) throw UsageError("--time-column needs --column NAME|INDEX for the samples");
    if (o.column == o.time_column) throw UsageError("--time-column and --column name the same column");
    o.time_unit = time_unit_for(o.time_column, o.time_unit, o.time_unit_from);
  }
  return o;
}

TextOptions text_options(const InputOptions& o, unsigned max_order) {
  TextOptions t;
  if (!o.column.empty()) t.columns.push_back(o.column);
  t.integrate = o.rate_kind;
  t.max_order = max_order;
  return t;
}

Recording read_input(const InputOptions& o, unsigned max_order) {
  if (!o.time_column.empty()) throw std::logic_error("read_input: --time-column needs the TimeAxis overload");
  return read_input(o, max_order, nullptr);
}

Recording read_input(const InputOptions& o, unsigned max_order, TimeAxis* axis) {
  if (o.binary) return read_binary_i32le(o.input, o.lsb);
  TextOptions t = text_options(o, max_order);
  t.time_column = o.time_column;
  Recording rec = read_text(o.input, t);
  if (!o.time_column.empty()) {
    if (axis == nullptr) throw std::logic_error("read_input: --time-column without a TimeAxis");
    *axis = apply_time_axis(rec, o.time_unit, o.time_unit_from);
  }
  return rec;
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
