#include "regular_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace driftwatch::firmware {

const char* file_kind(unsigned mode) {
  switch (mode & S_IFMT) {
    case S_IFREG: return "a regular file";
    case S_IFDIR: return "a directory";
    case S_IFIFO: return "a FIFO";
    case S_IFCHR: return "a character device";
    case S_IFBLK: return "a block device";
    case S_IFSOCK: return "a socket";
    case S_IFLNK: return "a symbolic link";
    default: return "not a regular file";
  }
}

namespace {
std::string errno_text(const char* what, const std::string& path) {
  return std::string(what) + " " + path + ": " + std::strerror(errno);
}
}  // namespace

std::string write_file_atomically(const std::string& path, const void* data, std::size_t n) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const std::string tmp = path + ".tmp";
  // O_NOFOLLOW: a symbolic link at the temporary name is refused, not followed and truncated; O_NONBLOCK: a
  // FIFO there fails at once (ENXIO without a reader) instead of blocking; anything else but a regular file
  // is refused before a byte is written.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0600);
  if (fd < 0) return errno_text("cannot create", tmp);
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return tmp + ": " + file_kind(static_cast<unsigned>(st.st_mode)) + ", not a regular file";
  }
  if (::ftruncate(fd, 0) != 0) {
    const std::string e = errno_text("cannot truncate", tmp);
    ::close(fd);
    return e;
  }
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, bytes + done, n - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const std::string e = errno_text("cannot write", tmp);
      ::close(fd);
      ::unlink(tmp.c_str());
      return e;
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) {
    const std::string e = errno_text("cannot fsync", tmp);
    ::close(fd);
    ::unlink(tmp.c_str());
    return e;
  }
  if (::close(fd) != 0) {
    const std::string e = errno_text("cannot close", tmp);
    ::unlink(tmp.c_str());
    return e;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = errno_text("cannot rename onto", path);
    ::unlink(tmp.c_str());
    return e;
  }
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return "";
}

std::string check_replaceable(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return "";
    return errno_text("cannot stat", path);
  }
  if (!S_ISREG(st.st_mode)) return path + ": " + file_kind(static_cast<unsigned>(st.st_mode)) + ", not a regular file";
  return "";
}

std::string read_regular_file(const std::string& path, std::size_t max_bytes, std::string& out, bool* missing, bool follow_symlinks) {
  if (missing != nullptr) *missing = false;
  const int flags = O_RDONLY | O_NONBLOCK | O_CLOEXEC | (follow_symlinks ? 0 : O_NOFOLLOW);
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT && missing != nullptr) *missing = true;
    if (e == ELOOP && !follow_symlinks) return "not a regular file (a symbolic link)";
    return std::string("cannot open: ") + std::strerror(e);
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = std::string("cannot stat: ") + std::strerror(errno);
    ::close(fd);
    return why;
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return std::string("not a regular file (") + file_kind(static_cast<unsigned>(st.st_mode)) + ")";
  }
  const std::string too_large = "larger than " + std::to_string(max_bytes) + " bytes";
  if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
    ::close(fd);
    return too_large;
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t r = ::read(fd, buf, sizeof(buf));
    if (r < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::string("read error: ") + std::strerror(errno);
      ::close(fd);
      return why;
    }
    if (r == 0) break;
    if (text.size() + static_cast<std::size_t>(r) > max_bytes) {  // grew while read
      ::close(fd);
      return too_large;
    }
    text.append(buf, static_cast<std::size_t>(r));
  }
  ::close(fd);
  out.swap(text);
  return "";
}

}  // namespace driftwatch::firmware
