// Checked output for the host tools: a failed write, flush or close is an error naming the file, and a
// file that was not written completely never appears under its name.
//
// OutputFile writes a regular file (or a path that does not exist yet) to a temporary "PATH.tmp-XXXXXX"
// in the same directory, and commit() flushes, fsyncs, closes and renames it onto PATH; without commit()
// (an exception, a full disk) the temporary is removed and PATH is untouched. Anything else (a device
// such as /dev/null, a FIFO, "-" for standard output) is written in place: there is nothing to rename.
// finish_stdout() flushes standard output and reports what printf does not (`> /dev/full`).
// Host code: throws OutputError (a std::runtime_error), which the commands turn into one message and exit 1.
#pragma once

#include <cstddef>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace driftwatch::io {

class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& message) : std::runtime_error(message) {}
};

class OutputFile {
 public:
  // Opens PATH for writing ("-": standard output). Throws OutputError ("cannot write PATH: reason").
  explicit OutputFile(const std::string& path);
  ~OutputFile();  // removes the temporary unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(const void* data, std::size_t bytes);  // throws OutputError ("PATH: write failed: reason")
  void write(const std::string& s) { write(s.data(), s.size()); }
  // Flush, fsync and close (standard output: flush only), then rename onto PATH. Throws OutputError.
  void commit();

  const std::string& name() const { return name_; }  // the path, or "<stdout>"

 private:
  [[noreturn]] void fail(const char* what, int err);
  std::string path_;
  std::string name_;
  std::string temp_;  // empty: written in place
  std::FILE* f_ = nullptr;
  bool committed_ = false;
};

// The whole of `content` to PATH through an OutputFile. Throws OutputError.
void write_file(const std::string& path, const std::string& content);

// Flushes standard output; throws OutputError ("<stdout>: write failed: reason") when it or any earlier
// write to it failed.
void finish_stdout();

}  // namespace driftwatch::io
