// Reading a recording for the host tools (driftlab sf/fit/explain, driftsim replay): columns of samples
// as exact integer counts with their LSB, ready for the fixed-point core (sf/estimator.hpp).
//
// Text input: comma- or whitespace-separated (decided by the first non-comment line: a comma there means
// comma-separated), `#` starts a comment, blank lines are skipped, an optional header row (the first row,
// when none of its cells is a number and one is text; empty cells do not count) names the columns;
// `.gz` is read directly; "-" is standard input.
// Cells: an empty cell (comma-separated only) is a missing sample (SampleStatus::kMissing, never
// guessed); "nan", "inf" and any non-numeric text are errors with FILE:LINE:COLUMN. Every row must have
// as many cells as the first one (a ragged row is an error). Only the selected columns are converted.
//
// The LSB rule (text input): every value is parsed exactly as mantissa * 10^e (decimal.hpp, never via a
// double). The column's LSB is 10^E with E = the smallest e of its last significant digits, so every
// value is an exact integer count and quantisation changes nothing. Only when those counts would not fit
// the core's int64 arithmetic with headroom is E raised (powers of ten) until
//     2^N_max * B <= min(2^62, 2^63 / sqrt(points))
// where B bounds the angle the estimator forms (rate input: the largest |running sum| of the counts minus
// their rounded mean, the de-biased integrated angle that io/sf_batch.hpp feeds the core, and twice the
// largest |count|; angle input: the largest |count - offset| after removing the column's mid-range
// offset, which no increment sees) and 2^N_max is the growth of the N-th increment (sum of |binomials|).
// The first bound keeps every difference in int64, the second keeps every sum of squares of up to
// `points` increments inside the 128-bit accumulator. The quantisation error is then at most LSB/2 per
// sample, reported in Quantisation (error_bound, rel_error_to_rms). Coarsening needs many significant
// digits: since 2^N_max * B ends near 2^63/sqrt(points), LSB/2 is about 10 * 2^N_max * sqrt(points) * B_value
// / 2^64, with B_value ~ 3 rms (angle) or ~ 3 rms sqrt(n) (the de-biased random walk of rates): below 1e-12
// of the rms for angle records up to ~10^9 samples and rate records up to ~10^6 (17-digit rates at 10^7
// samples: ~1e-11). sf_batch.hpp turns the error bound into a bound on each printed deviation.
//
// Binary input: raw little-endian int32 counts, one sample each, LSB given by the caller (no quantisation).
//
// Limits and memory: a line longer than ByteSource::kDefaultMaxLineBytes (1 MiB) is an error naming
// FILE:LINE (byte_source.hpp), so input without line ends (a decompression bomb) is refused after 1 MiB.
// read_text holds the record (io/sf_stream.hpp streams a text column from a regular file instead, through
// scan_text and read_text_blocks below, in memory independent of its length).
// A selected text column is held while it is read as exact int64 multiples of its finest decimal place,
// assembled into the counts: 9 bytes per sample and column (8 count + 1 status; the values are appended
// in 64 MiB chunks, so growth never copies the whole record), or 16 + 1 + 8 bytes for a column spanning
// more than 18 digits (kept as exact decimals until the LSB is known). Binary input: 9 bytes per sample
// (read_i32le_blocks reads it without holding it; io/sf_stream.hpp streams it into the estimator).
// Measured, 10^8 lines of "0" in a 0.87 MB gzip: `/usr/bin/time -v driftlab sf z.gz --rate 100
// --overlap 16` peaks at 0.95 GB (1.28 GB with full overlap, whose estimator history adds 8 (N m_max + 1)
// bytes).
// A last row without a newline is read, with a note in Recording::warnings; if it does not parse or has
// too few cells, the error adds that the file may be cut short.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fixed/wide_arith.hpp"
#include "sf/estimator.hpp"

namespace driftwatch::io {

struct TextOptions {
  // Columns to read: a header name, or a 0-based index. Empty: the file's only column (an error when it
  // has several, so that a wrong column is never analysed silently).
  std::vector<std::string> columns;
  bool integrate = false;     // the counts are rates the estimator integrates (headroom covers the sum)
  unsigned max_order = 4;     // highest structure-function order the counts will feed
  // A column of timestamps read beside them into Recording::time (exact counts under the LSB rule for angle
  // input of order 1: every interval exact); empty: none. io/time_axis.hpp turns it into the sample period.
  std::string time_column;
};

struct Quantisation {
  int lsb_exp10 = 0;            // LSB = 10^lsb_exp10 (text input)
  double lsb = 1.0;             // input unit per count
  bool exact = true;            // every value is an exact multiple of the LSB (counts lose nothing)
  bool coarsened = false;       // the LSB is coarser than the finest digit, for headroom
  int finest_exp10 = 0;         // the finest digit place in the column
  double error_bound = 0.0;     // max |value - (offset + count * lsb)|, input unit (0 when exact)
  double rms = 0.0;             // rms of the column's values, input unit
  double rel_error_to_rms = 0.0;  // error_bound / rms
  std::uint64_t long_values = 0;  // values with more than 18 significant digits (rounded at the 18th)
};

struct Column {
  std::string name;                        // header name, or "column K" without a header
  std::size_t index = 0;                   // 0-based field index
  std::vector<std::int64_t> counts;        // one per row; 0 where missing
  std::vector<sf::SampleStatus> status;    // kMissing for empty cells
  std::size_t missing = 0;
  double offset = 0.0;                     // value = offset + count * lsb (angle input: mid-range removed)
  Quantisation quant;

  double value(std::size_t i) const { return offset + static_cast<double>(counts[i]) * quant.lsb; }
};

struct Recording {
  std::string source;                // the path, or "<stdin>"
  std::size_t rows = 0;              // data rows (samples per column)
  std::vector<std::string> header;   // column names; empty when the file has no header row
  std::size_t field_count = 0;       // cells per row
  std::vector<Column> columns;       // in the order requested
  std::vector<Column> time;          // TextOptions::time_column's column (one), or empty
  // Notes the tools print on stderr (the input is read, but something may be wrong): the last data row
  // without a newline. A row cut short that does not parse or has too few cells is an error instead.
  std::vector<std::string> warnings;
};

// True when the column has no noise at all: every valid rate count equal (rate input), or every valid angle
// count on one straight line (angle input: the second differences of consecutive valid samples are zero).
// Every increment of order >= 2 is then exactly zero and the order-1 increments have zero variance: there
// is no noise to fit (a stuck sensor, a noise-free simulation). Exact, on the integer counts.
bool noise_free(const Column& col, bool rate_kind);

// Throws InputError with "what and where" for every problem listed above.
Recording read_text(const std::string& path, const TextOptions& options);

// Streaming a text column (io/sf_stream.hpp), one column: the record is read twice (or, when the LSB rule
// must coarsen, a few times) and never held.
// scan_text, pass 1: every row parsed and checked (the errors of read_text, so a malformed row fails before
// any output), with the LSB rule's statistics gathered as the values go by (exact multiples of the finest
// place seen so far: the usual case, no coarsening, is decided in this pass; otherwise the file is read
// again per attempt, as read_text iterates its held values). `rec` is read_text's recording without counts
// and status; `rate_bias_counts` (integrate) is rate_bias_counts() of the counts read_text would give.
struct TextScan {
  Recording rec;
  int lsb_exp10 = 0;
  wide::I128 offset_counts{};          // the angle offset in LSB counts (0 for rate input)
  std::int64_t rate_bias_counts = 0;
  unsigned passes = 1;                 // passes over the file so far
};
TextScan scan_text(const std::string& path, const TextOptions& options);
// Pass 2: the column's counts and status, exactly read_text's, handed to `block` in order, up to 16384 at
// a time (`status` nullptr: all valid). Throws InputError when the file no longer holds the rows it held.
void read_text_blocks(const std::string& path, const TextOptions& options, const TextScan& scan,
                      const std::function<void(const std::int64_t*, const sf::SampleStatus*, std::size_t)>& block);

// The rms of int32 counts in input units, as read_binary_i32le and scan_binary_i32le (io/sf_stream.hpp) both
// compute it (the same order, the same bits): the squared counts summed in double, scaled by lsb at the end.
class I32Rms {
 public:
  void add(const std::int32_t* counts, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const double c = counts[i];
      sumsq_ += c * c;
    }
    n_ += n;
  }
  double rms(double lsb) const { return n_ == 0U ? 0.0 : std::sqrt(sumsq_ / static_cast<double>(n_)) * lsb; }

 private:
  double sumsq_ = 0.0;
  std::uint64_t n_ = 0;
};

// Raw little-endian int32 counts; `lsb` (> 0) is the input unit per count. Throws InputError.
Recording read_binary_i32le(const std::string& path, double lsb);

// The same counts handed to `block` in order, up to 65536 at a time, as they are read (memory: one 256 KiB
// buffer; io/sf_stream.hpp reads a file twice this way instead of holding it). `source` (if given) gets the
// input's name before the first block. Throws the errors of read_binary_i32le (empty, not a whole number of
// samples, cannot open or read).
void read_i32le_blocks(const std::string& path, const std::function<void(const std::int32_t*, std::size_t)>& block,
                       std::string* source = nullptr);

}  // namespace driftwatch::io
