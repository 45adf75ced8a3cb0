#include "io/sf_stream.hpp"

#include <cmath>
#include <sys/stat.h>
#include <vector>

#include "io/input_error.hpp"

namespace driftwatch::io {

bool rereadable_file(const std::string& path) {
  struct stat st {};
  return path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

Recording scan_binary_i32le(const std::string& path, double lsb, bool rate, std::int64_t& bias_counts) {
  if (!(lsb > 0.0) || !std::isfinite(lsb)) throw InputError("--lsb must be a positive finite number");
  Recording rec;
  rec.field_count = 1;
  Column col;
  col.name = "i32le";
  col.quant.lsb = lsb;
  col.quant.exact = true;
  I32Rms rms;  // the same rms as read_binary_i32le's
  RateBias bias;
  std::size_t rows = 0;
  read_i32le_blocks(
      path,
      [&](const std::int32_t* v, std::size_t n) {
        rms.add(v, n);
        if (rate) bias.add(v, n);
        rows += n;
      },
      &rec.source);
  col.quant.rms = rms.rms(lsb);
  rec.rows = rows;
  rec.columns.push_back(std::move(col));
  bias_counts = rate ? bias.counts() : 0;
  return rec;
}

namespace {
// Estimator storage fed in one pass over the file: every instance of an octave or decade ladder (a few KiB
// each with bounded overlap); a ladder of thousands of taus (--taus all) reads the file once per 8 MiB of
// instances instead of holding it.
constexpr std::size_t kPassStorageBytes = std::size_t{8} << 20U;
}  // namespace

SfResult stream_sf_i32le(const std::string& path, std::int64_t bias_counts, const SfRequest& request, const SfPlan& plan) {
  std::vector<std::int64_t> block;
  std::uint64_t seen = 0;
  std::string name;
  bool changed = false;
  const BlockReader read = [&](const BlockSink& sink) {
    if (seen != 0U && seen != plan.samples) changed = true;
    seen = 0;
    read_i32le_blocks(
        path,
        [&](const std::int32_t* v, std::size_t n) {
          block.assign(v, v + n);
          seen += n;
          if (seen <= plan.samples) sink(block.data(), nullptr, n);
        },
        &name);
  };
  SfResult res = run_sf_blocks(read, bias_counts, request, plan, kPassStorageBytes);
  if (changed || seen != plan.samples) {
    throw InputError(name + ": changed while it was read (" + std::to_string(plan.samples) + " samples, then " +
                     std::to_string(seen) + ")");
  }
  return res;
}

SfResult stream_sf_text(const std::string& path, const TextOptions& options, const TextScan& scan, const SfRequest& request,
                        const SfPlan& plan) {
  const BlockReader read = [&](const BlockSink& sink) { read_text_blocks(path, options, scan, sink); };
  return run_sf_blocks(read, scan.rate_bias_counts, request, plan, kPassStorageBytes);
}

}  // namespace driftwatch::io
