// The input options the host tools share: which recording, which column, what kind of samples at which
// period, in which unit, and how its structure functions are estimated. One parser for `driftlab sf`,
// `driftlab fit` and `driftlab explain`, so that the same option means the same thing with the same errors:
//
//   INPUT [--column NAME|INDEX] [--kind rate|angle] (--rate HZ | --tau0 S | --time-column NAME [--time-unit U]) [--unit U]
//         [--binary i32le --lsb V] [--orders 1,2,3] [--taus octave|decade|all|M1,M2,...] [--overlap full|P]
//
// A command says which of the optional groups it takes (InputOptionSet) and names its own options
// (CommandOption), which the parser hands to the command's handler with their value. The parsing is
// common/cli/argv.hpp's (both "--opt value" and "--opt=value", -h / --help, --version, "--"); INPUT is a
// file name or '-' (standard input).
//
// Errors: UsageError with one message naming the option and the offending text (an empty message means
// -h / --help: print the usage). The runner turns it into "driftlab CMD: MESSAGE" on stderr and exit 2:
//   unknown option '--bogus'           --rate needs a value          --timing takes no value
//   --rate given more than once (every option, shared or the command's own, takes one value)
//   --orders does not apply to this command (a shared option outside the command's InputOptionSet; the set's
//            `reason`, when given, follows in parentheses)
//   more than one INPUT ('a' and 'b') (unless many_inputs)   missing INPUT (a file name, or - for standard input)
//   --rate expects a positive finite number, got 'abc'   --orders expects an integer in 1..4, got '5'
//   give either --rate HZ or --tau0 S, not both          missing --rate HZ or --tau0 S (the sample period)
//   --binary i32le needs --lsb VALUE ...   --lsb applies to --binary input only ...
//   --column does not apply to --binary input ...        --kind expects rate or angle, got 'phase'
//   give either --rate / --tau0 or --time-column, not both   --time-unit applies with --time-column only
//   --time-column needs --column NAME|INDEX ...   --time-column 'T': the unit is not in the column name ...
// Host code (std::string, std::vector, exceptions at this edge).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cli/value.hpp"
#include "io/recording.hpp"
#include "io/sf_batch.hpp"
#include "io/usage_error.hpp"

namespace driftwatch::io {

// The optional groups a command takes (INPUT, --column, --rate / --tau0 and --unit are always there).
struct InputOptionSet {
  bool kind = true;     // --kind rate|angle
  bool orders = true;   // --orders
  bool taus = true;     // --taus
  bool overlap = true;  // --overlap
  bool binary = true;   // --binary i32le --lsb V
  std::string reason;   // why the groups left out do not apply, for their error ("" : none given)
  bool time = false;    // --time-column NAME [--time-unit U] (io/time_axis.hpp), instead of --rate / --tau0
  bool many_inputs = false;  // INPUT... (every one in InputOptions::inputs); else one INPUT
  bool own_columns = false;  // the command names its sample columns itself (characterise's --columns), so
                             // --time-column needs no --column
};

struct InputOptions {
  std::string input;                      // file name, or "-" (the first one with many_inputs)
  std::vector<std::string> inputs;        // every INPUT in command-line order (one without many_inputs)
  std::string column;                     // empty: the reader's rule (the only column)
  bool rate_kind = true;                  // --kind rate (default) or angle
  double tau0_s = 0.0;                    // from --tau0, or 1 / --rate
  std::string unit;                       // empty when --unit was not given (the command's default applies)
  std::vector<unsigned> orders{1U, 2U, 3U};  // ascending, without repeats, each 1..sf::kMaxOrder
  TauLadder ladder = TauLadder::kOctave;
  std::vector<std::uint32_t> m_list;      // with TauLadder::kList
  std::uint32_t overlap_p = 0;            // 0: full overlap
  bool binary = false;                    // --binary i32le
  double lsb = 0.0;                       // --lsb (binary only), input unit per count
  std::string time_column;                // --time-column: the rate comes from it (tau0_s is 0 until read_input)
  std::string time_unit;                  // s, ms, us or ns: --time-unit, or the column name's suffix
  std::string time_unit_from;             // "--time-unit" or "column name"
};

struct TimeAxis;

// An option of the command itself: `--name VALUE` (takes_value) or the flag `--name`.
struct CommandOption {
  std::string name;
  bool takes_value;
};
// Called for each of the command's own options in command-line order (value "" for flags); it may throw
// UsageError for a bad value.
using CommandOptionHandler = std::function<void(const std::string& name, const std::string& value)>;

// Parses argv[1..argc). Throws UsageError as listed above.
InputOptions parse_input_options(int argc, const char* const* argv, const InputOptionSet& accepted,
                                 const std::vector<CommandOption>& command_options = {},
                                 const CommandOptionHandler& handler = nullptr);

// The recording the options name: raw int32 LE counts (--binary i32le, --lsb), or the text column
// (--column), integrated to angle for --kind rate with headroom for `max_order`. Throws InputError.
Recording read_input(const InputOptions& o, unsigned max_order);
// The same; with --time-column the timestamps give the sample period (`axis`, required then: its tau0_s is
// what o.tau0_s would be) and each gap's missing samples are inserted into the sample column
// (io/time_axis.hpp). Throws InputError.
Recording read_input(const InputOptions& o, unsigned max_order, TimeAxis* axis);
// The text reader's options for them (the column, integrated for --kind rate, headroom for `max_order`).
TextOptions text_options(const InputOptions& o, unsigned max_order);

// The estimator request for a column of that recording: kind, orders, taus, overlap, tau0 and the column's
// LSB and quantisation bound.
SfRequest sf_request(const InputOptions& o, const Column& col);

// The value parsers for the commands' own options, with the same messages (common/cli/value.hpp):
// parse_positive "OPT expects a positive finite number, got 'TEXT'", parse_count "OPT expects a positive
// integer, got 'TEXT'" / "OPT expects an integer in 1..MAX, got 'TEXT'", split_list "a,b,,c" -> {a, b, "", c}.
using cli::parse_count;
using cli::parse_positive;
using cli::split_list;

}  // namespace driftwatch::io
