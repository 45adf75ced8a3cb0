#include "io/byte_source.hpp"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/input_error.hpp"

namespace driftwatch::io {

namespace {
constexpr std::size_t kChunk = ByteSource::kChunkBytes;

std::string gz_message(gzFile f, const std::string& name) {
  int code = 0;
  const char* msg = gzerror(f, &code);
  if (code == Z_ERRNO) return "cannot read " + name + ": " + std::strerror(errno);
  return "cannot read " + name + ": " + (msg != nullptr ? msg : "zlib error") +
         (code == Z_DATA_ERROR || code == Z_BUF_ERROR ? " (corrupt or truncated gzip data)" : "");
}
}  // namespace

ByteSource::ByteSource(const std::string& path, std::size_t max_line_bytes)
    : name_(path == "-" ? "<stdin>" : path), max_line_(max_line_bytes) {
  gzFile f = nullptr;
  errno = 0;
  if (path == "-") {
    const int fd = ::dup(0);
    if (fd >= 0) f = gzdopen(fd, "rb");
  } else {
    // A regular file without the gzip magic is read with read(2) directly (zlib would copy it once more);
    // anything else through zlib, which also passes plain data through.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
      struct stat st {};
      unsigned char magic[2] = {0, 0};
      if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
          !(::pread(fd, magic, 2, 0) == 2 && magic[0] == 0x1fU && magic[1] == 0x8bU)) {
        raw_fd_ = fd;
        return;
      }
      f = gzdopen(fd, "rb");
      if (f == nullptr) ::close(fd);
    }
  }
  if (f == nullptr) {
    throw InputError("cannot open " + name_ + ": " + (errno != 0 ? std::strerror(errno) : "zlib could not open it"));
  }
  gzbuffer(f, static_cast<unsigned>(kChunk));
  gz_ = f;
}

ByteSource::~ByteSource() {
  if (gz_ != nullptr) gzclose(static_cast<gzFile>(gz_));
  if (raw_fd_ >= 0) ::close(raw_fd_);
}

std::size_t ByteSource::pull(void* out, std::size_t bytes) {
  if (raw_fd_ >= 0) {
    auto* dst = static_cast<char*>(out);
    std::size_t done = 0;
    while (done < bytes) {
      const ssize_t got = ::read(raw_fd_, dst + done, bytes - done);
      if (got < 0) {
        if (errno == EINTR) continue;
        throw InputError("cannot read " + name_ + ": " + std::strerror(errno));
      }
      if (got == 0) break;
      done += static_cast<std::size_t>(got);
    }
    return done;
  }
  const int got = gzread(static_cast<gzFile>(gz_), out, static_cast<unsigned>(bytes));
  if (got < 0) throw InputError(gz_message(static_cast<gzFile>(gz_), name_));
  if (got == 0) {
    int code = 0;
    gzerror(static_cast<gzFile>(gz_), &code);
    if (code != Z_OK && code != Z_STREAM_END) throw InputError(gz_message(static_cast<gzFile>(gz_), name_));
  }
  return static_cast<std::size_t>(got);
}

void ByteSource::fill() {
  if (eof_) return;
  // The partial line moves to the front; the buffer grows only when it and a chunk do not fit (up to
  // max_line_ + kChunk: a longer partial line has been refused by next_line). Never zero-filled.
  const std::size_t keep = size_ - pos_;
  if (cap_ < keep + kChunk) {
    const std::size_t cap = std::min(std::max(2U * cap_, keep + kChunk), std::max(max_line_, keep) + kChunk);
    std::unique_ptr<char[]> grown(new char[cap]);
    if (keep > 0U) std::memcpy(grown.get(), buf_.get() + pos_, keep);
    buf_ = std::move(grown);
    cap_ = cap;
  } else if (keep > 0U && pos_ > 0U) {
    std::memmove(buf_.get(), buf_.get() + pos_, keep);
  }
  scan_ -= pos_;
  pos_ = 0;
  size_ = keep;
  const std::size_t got = pull(buf_.get() + size_, kChunk);
  size_ += got;
  if (got == 0U) eof_ = true;
}

bool ByteSource::next_line(std::string_view& line) {
  for (;;) {
    const char* base = buf_.get();
    const void* hit = scan_ < size_ ? std::memchr(base + scan_, '\n', size_ - scan_) : nullptr;
    const std::size_t nl = hit == nullptr ? std::string::npos : static_cast<std::size_t>(static_cast<const char*>(hit) - base);
    const std::size_t stop = nl == std::string::npos ? size_ : nl;
    scanned_ += stop - scan_ + (nl == std::string::npos ? 0U : 1U);
    scan_ = stop;
    if (stop - pos_ > max_line_) {
      throw InputError(name_ + ":" + std::to_string(line_no_ + 1U) + ": line longer than " + std::to_string(max_line_) +
                       " bytes (not a text recording? binary counts need --binary i32le)");
    }
    if (nl != std::string::npos) {
      line = std::string_view(base + pos_, nl - pos_);
      pos_ = nl + 1U;
      scan_ = pos_;
      unterminated_ = false;
      break;
    }
    if (eof_) {
      if (pos_ >= size_) return false;
      line = std::string_view(base + pos_, size_ - pos_);
      pos_ = size_;
      scan_ = pos_;
      unterminated_ = true;
      break;
    }
    fill();
  }
  ++line_no_;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return true;
}

bool ByteSource::next_line(std::string& line) {
  std::string_view v;
  if (!next_line(v)) return false;
  line.assign(v.data(), v.size());
  return true;
}

std::size_t ByteSource::read(void* out, std::size_t bytes) {
  auto* dst = static_cast<unsigned char*>(out);
  std::size_t done = 0;
  while (done < bytes) {
    if (pos_ >= size_) {
      if (eof_) break;
      if (bytes - done >= kChunk) {
        // Nothing buffered and a whole chunk wanted: straight into `out` (zlib reads a plain file there too).
        const std::size_t got = pull(dst + done, kChunk);
        if (got == 0U) {
          eof_ = true;
          break;
        }
        done += got;
        continue;
      }
      fill();
      continue;
    }
    const std::size_t take = std::min(bytes - done, size_ - pos_);
    std::memcpy(dst + done, buf_.get() + pos_, take);
    pos_ += take;
    scan_ = std::max(scan_, pos_);
    done += take;
  }
  return done;
}

}  // namespace driftwatch::io
