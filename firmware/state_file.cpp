#include "state_file.hpp"

#include "regular_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace driftwatch::firmware {
namespace {

constexpr char kMagic[8] = {'D', 'W', 'S', 'T', 'A', 'T', 'E', '\0'};
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kSectionHeaderBytes = 32;
constexpr std::uint64_t kMaxEstimatorBytes = 1ULL << 30;
constexpr std::size_t kMaxStateFileBytes = std::size_t{1} << 31;

void put_u32(std::vector<unsigned char>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void put_u64(std::vector<unsigned char>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
std::uint32_t get_u32(const unsigned char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t get_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
void set_u32(std::vector<unsigned char>& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<unsigned char>(v >> (8 * i));
}

std::string errno_text(const char* what, const std::string& path) {
  return std::string(what) + " " + path + ": " + std::strerror(errno);
}

}  // namespace

std::uint32_t crc32_ieee(const unsigned char* data, std::size_t n, std::uint32_t crc) {
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1U) != 0U ? (crc >> 1) ^ 0xEDB88320U : crc >> 1;
  }
  return ~crc;
}

std::vector<unsigned char> encode_state(const std::vector<AxisState>& axes) {
  std::vector<unsigned char> b(kMagic, kMagic + 8);
  put_u32(b, kStateVersion);
  put_u32(b, static_cast<std::uint32_t>(axes.size()));
  put_u64(b, 0);  // payload bytes, patched below
  put_u32(b, 0);  // crc, patched below
  put_u32(b, 0);
  for (const AxisState& a : axes) {
    put_u32(b, a.axis);
    put_u32(b, 0);
    put_u64(b, static_cast<std::uint64_t>(a.next_index));
    put_u64(b, a.samples);
    put_u64(b, a.estimator.size());
    b.insert(b.end(), a.estimator.begin(), a.estimator.end());
  }
  const std::uint64_t payload = b.size() - kHeaderBytes;
  for (std::size_t i = 0; i < 8; ++i) b[16 + i] = static_cast<unsigned char>(payload >> (8 * i));
  set_u32(b, 24, crc32_ieee(b.data() + kHeaderBytes, b.size() - kHeaderBytes));
  return b;
}

std::string decode_state(const unsigned char* data, std::size_t n, std::vector<AxisState>& out) {
  if (n < kHeaderBytes) return "truncated: " + std::to_string(n) + " bytes, shorter than the 32-byte header";
  if (std::memcmp(data, kMagic, 8) != 0) return "not a driftwatch state file (bad magic)";
  const std::uint32_t version = get_u32(data + 8);
  if (version != kStateVersion) return "format version " + std::to_string(version) + ", this build reads " + std::to_string(kStateVersion);
  const std::uint32_t sections = get_u32(data + 12);
  const std::uint64_t payload = get_u64(data + 16);
  if (payload != n - kHeaderBytes)
    return "truncated or padded: header says " + std::to_string(payload + kHeaderBytes) + " bytes, file has " + std::to_string(n);
  if (crc32_ieee(data + kHeaderBytes, n - kHeaderBytes) != get_u32(data + 24)) return "CRC mismatch (corrupt)";
  if (get_u32(data + 28) != 0U) return "reserved header field is not zero";
  if (sections > 3) return "section count " + std::to_string(sections) + " (at most 3 axes)";
  std::vector<AxisState> axes;
  std::size_t at = kHeaderBytes;
  for (std::uint32_t s = 0; s < sections; ++s) {
    if (n - at < kSectionHeaderBytes) return "section " + std::to_string(s) + " truncated";
    AxisState a;
    a.axis = get_u32(data + at);
    if (get_u32(data + at + 4) != 0U) return "section " + std::to_string(s) + ": reserved field is not zero";
    a.next_index = static_cast<std::int64_t>(get_u64(data + at + 8));
    a.samples = get_u64(data + at + 16);
    if (a.axis != s) return "section " + std::to_string(s) + " is for axis " + std::to_string(a.axis);
    if (a.next_index < -1 || a.next_index > kMaxStateSamples)
      return "section " + std::to_string(s) + ": next sample index " + std::to_string(a.next_index) + " outside -1..2^53";
    if (a.samples > static_cast<std::uint64_t>(kMaxStateSamples))
      return "section " + std::to_string(s) + ": sample count " + std::to_string(a.samples) + " above 2^53";
    const std::uint64_t bytes = get_u64(data + at + 24);
    at += kSectionHeaderBytes;
    if (bytes > kMaxEstimatorBytes || bytes > n - at) return "section " + std::to_string(s) + ": estimator bytes run past the end";
    a.estimator.assign(data + at, data + at + bytes);
    at += static_cast<std::size_t>(bytes);
    axes.push_back(std::move(a));
  }
  if (at != n) return "trailing bytes after the last section";
  out = std::move(axes);
  return "";
}

std::string write_state_file(const std::string& path, const std::vector<AxisState>& axes) {
  // The target is checked at every write, not only at start-up: it may have been replaced meanwhile.
  const std::string target = check_state_target(path);
  if (!target.empty()) return target;
  const std::vector<unsigned char> bytes = encode_state(axes);
  return write_file_atomically(path, bytes.data(), bytes.size());
}

std::string read_state_file(const std::string& path, std::vector<AxisState>& out, bool& missing) {
  std::string bytes;
  const std::string why = read_regular_file(path, kMaxStateFileBytes, bytes, &missing, false);
  if (missing) return "";
  if (!why.empty()) return path + ": " + why;
  const std::string bad = decode_state(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), out);
  return bad.empty() ? "" : path + ": " + bad;
}

std::string check_state_target(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return "";
    return errno_text("cannot stat", path);
  }
  if (!S_ISREG(st.st_mode))
    return path + ": " + file_kind(static_cast<unsigned>(st.st_mode)) + ", not a regular file; refusing to replace it with the state";
  if (st.st_size == 0) return "";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return errno_text("cannot open", path);
  char head[8] = {};
  ssize_t got = 0;
  do {
    got = ::read(fd, head, sizeof(head));
  } while (got < 0 && errno == EINTR);
  ::close(fd);
  if (got != static_cast<ssize_t>(sizeof(head)) || std::memcmp(head, kMagic, sizeof(head)) != 0)
    return path + ": exists and is not a driftwatch state file; refusing to overwrite it (move it away or set another [state] file)";
  return "";
}

}  // namespace driftwatch::firmware
