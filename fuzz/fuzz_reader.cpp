// libFuzzer target: the recording reader of the host tools (host-sim/io) on arbitrary bytes, plain or
// gzip (the reader detects gzip by content, so the fuzzer reaches zlib too). Properties: no crash, hang or
// sanitizer report; read_text returns a recording whose columns have one count and one status per row, or
// throws InputError; ByteSource never returns a line longer than its cap (64 bytes here, so the cap and a
// refill in the middle of a line are both reached with small inputs).
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/byte_source.hpp"
#include "io/input_error.hpp"
#include "io/recording.hpp"

namespace {
// The input as a file the reader can open by name (an in-memory file; no disk I/O per run).
const std::string& input_path(const std::uint8_t* data, std::size_t size) {
  static const int fd = ::memfd_create("fuzz_reader", 0);
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  if (fd < 0 || ::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) std::abort();
  return path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1U) return 0;
  // The first byte chooses the options; the rest is the file.
  const std::uint8_t pick = data[0];
  const std::string& path = input_path(data + 1, size - 1U);
  driftwatch::io::TextOptions t;
  t.integrate = (pick & 1U) != 0U;
  t.max_order = 1U + ((pick >> 1U) & 3U);
  if ((pick & 8U) != 0U) t.columns.push_back(std::to_string((pick >> 4U) & 3U));
  if ((pick & 64U) != 0U) t.columns.push_back("a");
  try {
    const driftwatch::io::Recording rec = driftwatch::io::read_text(path, t);
    for (const driftwatch::io::Column& c : rec.columns) {
      if (c.counts.size() != rec.rows || c.status.size() != rec.rows || c.missing > rec.rows) std::abort();
    }
  } catch (const driftwatch::io::InputError&) {
  }
  try {
    driftwatch::io::ByteSource in(path, 64);
    std::string line;
    std::uint64_t returned = 0;
    while (in.next_line(line)) {
      if (line.size() > 64U) std::abort();
      returned += line.size();
    }
    if (returned > in.scanned_bytes()) std::abort();
  } catch (const driftwatch::io::InputError&) {
  }
  return 0;
}
