#include "io/output_file.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace driftwatch::io {

namespace {
std::string reason(int err) { return err != 0 ? std::strerror(err) : "write error"; }
}  // namespace

OutputFile::OutputFile(const std::string& path) : path_(path), name_(path == "-" ? "<stdout>" : path) {
  if (path == "-") {
    f_ = stdout;
    return;
  }
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) throw OutputError("cannot write " + name_ + ": it is a directory");
    f_ = std::fopen(path.c_str(), "wb");  // a device or FIFO: written in place
    if (f_ == nullptr) throw OutputError("cannot write " + name_ + ": " + reason(errno));
    return;
  }
  std::string tmpl = path + ".tmp-XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw OutputError("cannot write " + name_ + ": " + reason(errno));
  // mkstemp creates 0600; an output file gets the usual permissions (0666 minus the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  (void)::fchmod(fd, static_cast<mode_t>(0666) & ~mask);
  f_ = ::fdopen(fd, "wb");
  if (f_ == nullptr) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw OutputError("cannot write " + name_ + ": " + reason(err));
  }
  temp_ = tmpl;
}

OutputFile::~OutputFile() {
  if (committed_) return;
  if (f_ != nullptr && f_ != stdout) std::fclose(f_);
  if (!temp_.empty()) ::unlink(temp_.c_str());
}

void OutputFile::fail(const char* what, int err) {
  if (f_ != nullptr && f_ != stdout) std::fclose(f_);
  f_ = nullptr;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  committed_ = true;  // nothing left to clean up
  throw OutputError(name_ + ": " + what + " failed: " + reason(err));
}

void OutputFile::write(const void* data, std::size_t bytes) {
  if (f_ == nullptr) throw OutputError(name_ + ": write after close");
  errno = 0;
  if (bytes > 0U && std::fwrite(data, 1, bytes, f_) != bytes) fail("write", errno);
}

void OutputFile::commit() {
  if (f_ == nullptr) throw OutputError(name_ + ": commit after close");
  errno = 0;
  if (std::fflush(f_) != 0 || std::ferror(f_) != 0) fail("write", errno);
  if (f_ == stdout) {
    committed_ = true;
    f_ = nullptr;
    return;
  }
  if (!temp_.empty() && ::fsync(::fileno(f_)) != 0) fail("fsync", errno);
  const int rc = std::fclose(f_);
  f_ = nullptr;
  if (rc != 0) fail("close", errno);
  if (!temp_.empty() && std::rename(temp_.c_str(), path_.c_str()) != 0) fail("rename", errno);
  temp_.clear();
  committed_ = true;
}

void write_file(const std::string& path, const std::string& content) {
  OutputFile f(path);
  f.write(content);
  f.commit();
}

void finish_stdout() {
  errno = 0;
  const bool bad = std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  if (bad) {
    const int err = errno;
    std::clearerr(stdout);
    throw OutputError("<stdout>: write failed: " + reason(err));
  }
}

}  // namespace driftwatch::io
