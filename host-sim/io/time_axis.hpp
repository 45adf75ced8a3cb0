// The sample period of a recording from its timestamps (`--time-column NAME`), with its gaps and jitter.
//
// Unit: `--time-unit s|ms|us|ns`, or else the column name's suffix `_s`, `_ms`, `_us`, `_ns` (an error
// when neither says it: a timestamp is never assumed to be in seconds).
// Rule, on the exact integer counts the reader makes of the timestamps (recording.hpp's LSB rule, angle
// kind, so every difference is exact): every timestamp present (an empty time cell is an error naming the
// data row), strictly increasing; the nominal period T0 is the median of the intervals; each interval
// spans k = round(dt / T0) periods (an interval with k = 0, below T0 / 2, is an error: duplicate or
// out-of-order timestamps). An interval with k >= 2 (dt >= 1.5 T0) is a gap: k - 1 samples are missing
// there and are inserted as missing samples (sf::SampleStatus::kMissing), which the estimator skips
// (every increment that would span one is dropped and counted in `skipped`) — never interpolated.
// The sample period is tau0 = (t_last - t_first) / (sum of k), the mean over the record; the jitter is
// dt - k tau0 per interval, reported as rms and largest magnitude in seconds.
// Memory: the record is held (the median needs every interval); io/sf_stream.hpp's streaming is not taken.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/recording.hpp"

namespace driftwatch::io {

struct TimeAxis {
  std::string column;              // the time column's name
  std::string unit;                // s, ms, us or ns
  std::string unit_from;           // "--time-unit" or "column name"
  double tau0_s = 0.0;             // the inferred sample period
  double rate_hz = 0.0;            // 1 / tau0_s
  double nominal_s = 0.0;          // T0, the median interval
  std::uint64_t rows = 0;          // timestamps read
  std::uint64_t gaps = 0;          // intervals of k >= 2 periods
  std::uint64_t missing_inserted = 0;  // sum of k - 1 over the gaps
  double longest_gap_s = 0.0;      // the longest gap interval (0 without gaps)
  double jitter_rms_s = 0.0;       // of dt - k tau0
  double jitter_max_s = 0.0;
  double time_lsb_s = 0.0;         // the timestamps' LSB in seconds (their resolution as printed)
};

// Seconds per unit of `unit` (s, ms, us, ns); 0 for anything else.
double time_unit_seconds(const std::string& unit);

// The unit of `column`: `explicit_unit` if given (UsageError when it is not s, ms, us or ns), else the
// name's suffix; `from` says which. Throws UsageError when neither gives one.
std::string time_unit_for(const std::string& column, const std::string& explicit_unit, std::string& from);

// The time axis of `time` (a column of rec.rows timestamps in `unit`); `slots` gets k per row (1 for the
// first). Throws InputError for a missing, repeated or decreasing timestamp, naming the data row.
TimeAxis infer_time_axis(const Recording& rec, const Column& time, const std::string& unit, std::vector<std::uint32_t>& slots);

// Column `c` with the k - 1 missing samples of each gap inserted before the row that ends it.
void insert_gaps(Column& c, const std::vector<std::uint32_t>& slots);

// The time axis of a recording read with TextOptions::time_column: infer_time_axis on rec.time.front(), the
// gaps' missing samples inserted into every sample column and counted in rec.rows. `unit_from` is copied
// into the result. Throws InputError as infer_time_axis.
TimeAxis apply_time_axis(Recording& rec, const std::string& unit, const std::string& unit_from);

// The note a command prints on stderr when the time axis has gaps ("" without): "N gap(s) in time column
// 'T' (longest X s): M samples inserted as missing (not interpolated; increments spanning them are skipped)".
std::string gap_note(const TimeAxis& axis);

// One line for a command's text output: "time column 'T' (s, from the column name): rate R Hz (median
// interval X s), G gaps (M samples inserted as missing, longest L s), jitter rms J s, max K s".
std::string time_axis_line(const TimeAxis& axis);

}  // namespace driftwatch::io
