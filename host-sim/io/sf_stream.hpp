// Structure functions of a recording that is never held: the record is read twice from its file, once to
// learn what the estimator must know before the first sample (the length, which fixes the taus; the rate
// bias of sf_batch.hpp, a mean over the whole column; for text, the LSB of recording.hpp's rule), once to
// feed the core estimator block by block.
//
// Taken (driftlab sf) for `--binary i32le` input and for one text column from a regular file (plain or
// gzip), with bounded overlap (--overlap P) or with full overlap over one estimator instance: the memory is
// the estimator state (sf_batch.hpp's plan: kilobytes per instance with --overlap P, every instance fed in
// the same pass or, for ladders of thousands of taus, 8 MiB of instances per pass over the file; with full
// overlap its int64 angle history, 8 (N m_max + 1) bytes) plus a 256 KiB read buffer and a 512 KiB block,
// whatever the record length. The results are those of the held path (run_sf on read_binary_i32le's or
// read_text's counts) bit for bit: the same counts in the same order, the same bias rule, and push_block
// leaves the state push() leaves whatever the block sizes.
// Text: the first pass is recording.hpp's scan_text (every row checked, the LSB decided from statistics
// gathered on the way; only a column whose LSB must be coarsened for headroom is read once more per
// attempt and once for the rate bias), the second read_text_blocks; the counts are read_text's bit for bit.
// Not taken (the record is held, recording.hpp): standard input and pipes (they cannot be read twice; the
// output is the same), a time column (io/time_axis.hpp), full overlap over several instances (each would
// read the file again).
// Cost: one extra decoding pass over the file (no estimator work in it).
#pragma once

#include <cstdint>
#include <string>

#include "io/recording.hpp"
#include "io/sf_batch.hpp"

namespace driftwatch::io {

// True when `path` names a regular file (it can be read twice and is not "-").
bool rereadable_file(const std::string& path);

// First pass: the recording without its counts (rows, source, the one column's name, LSB and rms, status
// empty) and, for rate input, rate_bias_counts() of the counts. Throws read_binary_i32le's errors.
Recording scan_binary_i32le(const std::string& path, double lsb, bool rate, std::int64_t& bias_counts);

// Second pass: run_sf_blocks over the file's counts (one pass, or one per 8 MiB of estimator state). Throws InputError when the file no longer
// holds plan.samples counts (changed between the passes).
SfResult stream_sf_i32le(const std::string& path, std::int64_t bias_counts, const SfRequest& request, const SfPlan& plan);

// Second pass over a text column scanned by scan_text (the same `options`).
SfResult stream_sf_text(const std::string& path, const TextOptions& options, const TextScan& scan, const SfRequest& request,
                        const SfPlan& plan);

}  // namespace driftwatch::io
