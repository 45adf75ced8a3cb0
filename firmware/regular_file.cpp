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
