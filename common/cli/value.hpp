// The value parsers of the command-line options (argv.hpp), each throwing UsageError with one message that
// names the option and quotes the text (printable()):
//   parse_finite        "OPT expects a finite number, got 'TEXT'"
//   parse_positive      "OPT expects a positive finite number, got 'TEXT'"
//   parse_non_negative  "OPT expects a finite number >= 0, got 'TEXT'"
//   parse_unsigned      "OPT expects an unsigned integer, got 'TEXT'"           (0..2^64-1)
//   parse_count         "OPT expects a positive integer, got 'TEXT'" / "OPT expects an integer in 1..MAX, got 'TEXT'"
//   parse_choice        "OPT expects A, B or C, got 'TEXT'"
// Numbers are read in the C locale's format, the whole text (no leading blanks, no trailing characters).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace driftwatch::cli {

double parse_finite(const std::string& opt, const std::string& text);
double parse_positive(const std::string& opt, const std::string& text);
double parse_non_negative(const std::string& opt, const std::string& text);
std::uint64_t parse_unsigned(const std::string& opt, const std::string& text);
std::uint64_t parse_count(const std::string& opt, const std::string& text, std::uint64_t max);
// `text` if it is one of `choices`.
std::string parse_choice(const std::string& opt, const std::string& text, std::initializer_list<const char*> choices);
// "a,b,,c" -> {"a", "b", "", "c"}.
std::vector<std::string> split_list(const std::string& text);

}  // namespace driftwatch::cli
