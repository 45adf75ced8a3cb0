// libFuzzer target: the candump reader of the offline replay (hal/candump). The input is a log, read the replay's
// way (hal::parse_candump_repeats() in place, batches of 1..8 lines by the first byte, the other lines split off
// at their newline for hal::parse_candump_line()) and line by line with parse_candump_line() alone. Properties:
// no crash or sanitizer report; both ways accept and refuse the same lines and leave the same record after each.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "candump.hpp"

using namespace driftwatch::hal;

namespace {
bool same(const CandumpRecord& a, const CandumpRecord& b) {
  return a.sec == b.sec && a.usec == b.usec && a.iface == b.iface && a.frame == b.frame && a.frame.dlc == b.frame.dlc &&
         a.rtr == b.rtr;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1U) return 0;
  const std::size_t batch = 1U + (data[0] & 7U);
  const std::string_view log(reinterpret_cast<const char*>(data + 1), size - 1U);
  CandumpRecord replay;
  CandumpRecord reference;
  std::string why;
  CandumpFrame frames[8];
  std::size_t at = 0;  // the replay's position: always at the start of a line
  std::size_t line_at = 0;
  while (at < log.size()) {
    const char* p = log.data() + at;
    const std::size_t got = parse_candump_repeats(p, log.data() + log.size(), replay, frames, batch);
    for (std::size_t i = 0; i < got; ++i) {  // each of them as the reference reads it
      const std::size_t nl = log.find('\n', line_at);
      if (nl == std::string_view::npos || !parse_candump_line(log.substr(line_at, nl - line_at), reference, why)) std::abort();
      if (frames[i].frame != reference.frame || frames[i].time_ns != reference.sec * 1000000000ULL + reference.usec * 1000ULL)
        std::abort();
      line_at = nl + 1U;
    }
    if (got != 0U) {
      if (p != log.data() + line_at || !same(replay, reference)) std::abort();
      at = line_at;
      continue;
    }
    const std::size_t nl = log.find('\n', at);
    const std::size_t end = nl == std::string_view::npos ? log.size() : nl;
    const std::string_view line = log.substr(at, end - at);
    const bool ok = parse_candump_line(line, replay, why);
    if (ok != parse_candump_line(line, reference, why) || (ok && !same(replay, reference))) std::abort();
    at = end == log.size() ? end : end + 1U;
    line_at = at;
  }
  return 0;
}
