// Sequential reading of a file, a gzip file (detected by its magic bytes, so `.gz` needs no flag) or
// standard input ("-"): a plain regular file with read(2), everything else through zlib (gzread passes
// uncompressed data through unchanged).
//
// Memory: one buffer of at most max_line_bytes + kChunkBytes (the partial line kept across a refill plus
// one chunk), whatever the size of the input. A line longer than max_line_bytes is an error naming
// FILE:LINE, so a decompression bomb without line ends (2 GB of NUL bytes in a 2 MB gzip) fails after
// reading max_line_bytes, not after filling memory.
// Cost: every byte is scanned for '\n' once (a refill resumes the search where it stopped; scanned_bytes()
// counts it, so the linear cost is testable).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace driftwatch::io {

class ByteSource {
 public:
  static constexpr std::size_t kChunkBytes = std::size_t{1} << 18U;
  // Longest accepted line (without its '\n'): far above any recording's row, far below memory.
  static constexpr std::size_t kDefaultMaxLineBytes = std::size_t{1} << 20U;

  // Opens `path` ("-" = standard input). Throws InputError ("cannot open PATH: reason").
  explicit ByteSource(const std::string& path, std::size_t max_line_bytes = kDefaultMaxLineBytes);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  // Next line without its '\n' (and without a trailing '\r'); false at the end. Throws InputError on a read
  // error and on a line longer than max_line_bytes ("FILE:LINE: line longer than N bytes ...").
  bool next_line(std::string& line);
  // The same as a view into the buffer (no copy), valid until the next call of next_line() or read().
  bool next_line(std::string_view& line);
  // True when the last line next_line() returned ended at the end of the input without a '\n'.
  bool last_line_unterminated() const { return unterminated_; }
  // Up to `bytes` bytes into `out`; returns how many were read (0 at the end). Throws on a read error.
  std::size_t read(void* out, std::size_t bytes);

  const std::string& name() const { return name_; }  // the path, or "<stdin>"
  std::uint64_t scanned_bytes() const { return scanned_; }  // bytes searched for '\n' so far

 private:
  void fill();
  // Up to `bytes` into `out`, fewer only at the end of the input. Throws InputError on a read error.
  std::size_t pull(void* out, std::size_t bytes);
  void* gz_ = nullptr;  // gzFile
  int raw_fd_ = -1;     // a plain regular file, read without zlib
  std::string name_;
  std::unique_ptr<char[]> buf_;
  std::size_t size_ = 0;  // bytes of buf_ holding data
  std::size_t cap_ = 0;   // bytes allocated
  std::size_t pos_ = 0;   // start of the unread data in buf_
  std::size_t scan_ = 0;  // buf_[pos_, scan_) holds no '\n' (already searched)
  std::size_t max_line_ = kDefaultMaxLineBytes;
  std::uint64_t line_no_ = 0;
  std::uint64_t scanned_ = 0;
  bool eof_ = false;
  bool unterminated_ = false;
};

}  // namespace driftwatch::io
