#include "io/time_axis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "io/input_error.hpp"
#include "io/usage_error.hpp"

namespace driftwatch::io {

double time_unit_seconds(const std::string& unit) {
  if (unit == "s") return 1.0;
  if (unit == "ms") return 1e-3;
  if (unit == "us") return 1e-6;
  if (unit == "ns") return 1e-9;
  return 0.0;
}

std::string time_unit_for(const std::string& column, const std::string& explicit_unit, std::string& from) {
  if (!explicit_unit.empty()) {
    if (time_unit_seconds(explicit_unit) == 0.0) {
      throw UsageError("--time-unit expects s, ms, us or ns, got '" + printable(explicit_unit) + "'");
    }
    from = "--time-unit";
    return explicit_unit;
  }
  for (const char* u : {"ns", "us", "ms", "s"}) {
    const std::string suffix = std::string("_") + u;
    if (column.size() > suffix.size() && column.compare(column.size() - suffix.size(), suffix.size(), suffix) == 0) {
      from = "column name";
      return u;
    }
  }
  throw UsageError("--time-column '" + printable(column) +
                   "': the unit is not in the column name (_s, _ms, _us, _ns); give --time-unit s|ms|us|ns");
}

TimeAxis infer_time_axis(const Recording& rec, const Column& time, const std::string& unit, std::vector<std::uint32_t>& slots) {
  TimeAxis ax;
  ax.column = time.name;
  ax.unit = unit;
  ax.rows = rec.rows;
  const double unit_s = time_unit_seconds(unit);
  const double lsb_s = time.quant.lsb * unit_s;  // seconds per count
  ax.time_lsb_s = lsb_s;
  const std::size_t n = time.counts.size();
  const auto where = [&](std::size_t i) {
    return rec.source + ": time column '" + printable(time.name) + "', data row " + std::to_string(i + 1U);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (time.status[i] != sf::SampleStatus::kValid) throw InputError(where(i) + ": empty timestamp");
  }
  if (n < 2U) throw InputError(rec.source + ": time column '" + printable(time.name) + "': fewer than 2 timestamps");
  // Exact intervals in counts: |count| <= 2^62 each (angle headroom), so a difference fits int64.
  std::vector<std::int64_t> dt(n - 1U);
  for (std::size_t i = 1; i < n; ++i) {
    dt[i - 1U] = time.counts[i] - time.counts[i - 1U];
    if (dt[i - 1U] <= 0) {
      throw InputError(where(i) + ": timestamp " + (dt[i - 1U] == 0 ? "repeats" : "decreases") +
                       " (timestamps must increase strictly)");
    }
  }
  std::vector<std::int64_t> sorted = dt;
  const std::size_t mid = sorted.size() / 2U;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid), sorted.end());
  const std::int64_t t0 = sorted[mid];  // the upper median: an interval that occurs
  ax.nominal_s = static_cast<double>(t0) * lsb_s;
  slots.assign(n, 1U);
  std::uint64_t total = 0;
  std::int64_t longest = 0;
  for (std::size_t i = 0; i + 1U < n; ++i) {
    // k = round(dt / t0), half up, in integers (dt, t0 > 0 and below 2^63).
    const std::uint64_t d = static_cast<std::uint64_t>(dt[i]);
    const std::uint64_t p = static_cast<std::uint64_t>(t0);
    const std::uint64_t k = d / p + ((d % p) >= p - (d % p) ? 1U : 0U);
    if (k == 0U) {
      throw InputError(where(i + 1U) + ": interval " + std::to_string(static_cast<double>(dt[i]) * lsb_s) +
                       " s is below half the median interval " + std::to_string(ax.nominal_s) +
                       " s (duplicate or out-of-order timestamps?)");
    }
    if (k > 0xFFFFFFFFULL) throw InputError(where(i + 1U) + ": a gap of more than 2^32 sample periods");
    slots[i + 1U] = static_cast<std::uint32_t>(k);
    total += k;
    if (k >= 2U) {
      ++ax.gaps;
      ax.missing_inserted += k - 1U;
      longest = std::max(longest, dt[i]);
    }
  }
  const std::int64_t span = time.counts[n - 1U] - time.counts[0];
  ax.tau0_s = static_cast<double>(span) * lsb_s / static_cast<double>(total);
  ax.rate_hz = 1.0 / ax.tau0_s;
  ax.longest_gap_s = static_cast<double>(longest) * lsb_s;
  // Jitter in counts (long double: dt - k * span / total without cancelling the interval itself).
  const long double period = static_cast<long double>(span) / static_cast<long double>(total);
  long double sumsq = 0.0L;
  long double worst = 0.0L;
  for (std::size_t i = 0; i + 1U < n; ++i) {
    const long double r = static_cast<long double>(dt[i]) - static_cast<long double>(slots[i + 1U]) * period;
    sumsq += r * r;
    worst = std::max(worst, std::fabs(r));
  }
  ax.jitter_rms_s = static_cast<double>(std::sqrt(sumsq / static_cast<long double>(n - 1U))) * lsb_s;
  ax.jitter_max_s = static_cast<double>(worst) * lsb_s;
  return ax;
}

void insert_gaps(Column& c, const std::vector<std::uint32_t>& slots) {
  std::size_t extra = 0;
  for (std::uint32_t k : slots) extra += k - 1U;
  if (extra == 0U) return;
  std::vector<std::int64_t> counts;
  std::vector<sf::SampleStatus> status;
  counts.reserve(c.counts.size() + extra);
  status.reserve(c.counts.size() + extra);
  for (std::size_t i = 0; i < c.counts.size(); ++i) {
    for (std::uint32_t j = 1; j < slots[i]; ++j) {
      counts.push_back(0);
      status.push_back(sf::SampleStatus::kMissing);
    }
    counts.push_back(c.counts[i]);
    status.push_back(c.status[i]);
  }
  c.counts = std::move(counts);
  c.status = std::move(status);
  c.missing += extra;
}

TimeAxis apply_time_axis(Recording& rec, const std::string& unit, const std::string& unit_from) {
  std::vector<std::uint32_t> slots;
  TimeAxis axis = infer_time_axis(rec, rec.time.front(), unit, slots);
  axis.unit_from = unit_from;
  // The gaps' missing samples are held like the record's own (9 bytes a sample and column): a timestamp far
  // ahead would otherwise ask for gigabytes. 2^28 samples is 74 hours at 1 kHz.
  constexpr std::uint64_t kMaxTimedSamples = std::uint64_t{1} << 28U;
  const std::uint64_t total = static_cast<std::uint64_t>(rec.rows) + axis.missing_inserted;
  if (total > kMaxTimedSamples) {
    throw InputError(rec.source + ": time column: the gaps would make the record " + std::to_string(total) +
                     " samples long, more than 2^28 (" + std::to_string(kMaxTimedSamples) +
                     "): split the record at its long gaps");
  }
  for (Column& c : rec.columns) insert_gaps(c, slots);
  rec.rows = static_cast<std::size_t>(total);
  return axis;
}

std::string gap_note(const TimeAxis& axis) {
  if (axis.gaps == 0U) return {};
  char b[512];
  std::snprintf(b, sizeof b,
                "%llu gap%s in time column '%s' (longest %.6g s): %llu samples inserted as missing (not interpolated; "
                "increments spanning them are skipped)",
                static_cast<unsigned long long>(axis.gaps), axis.gaps == 1U ? "" : "s", axis.column.c_str(),
                axis.longest_gap_s, static_cast<unsigned long long>(axis.missing_inserted));
  return b;
}

std::string time_axis_line(const TimeAxis& axis) {
  char b[640];
  std::snprintf(b, sizeof b,
                "time column '%s' (%s, from the %s): rate %.10g Hz (median interval %.6g s), %llu gap%s (%llu samples "
                "inserted as missing, longest %.6g s), jitter rms %.3g s, max %.3g s",
                axis.column.c_str(), axis.unit.c_str(), axis.unit_from.c_str(), axis.rate_hz, axis.nominal_s,
                static_cast<unsigned long long>(axis.gaps), axis.gaps == 1U ? "" : "s",
                static_cast<unsigned long long>(axis.missing_inserted), axis.longest_gap_s, axis.jitter_rms_s,
                axis.jitter_max_s);
  return b;
}

}  // namespace driftwatch::io
