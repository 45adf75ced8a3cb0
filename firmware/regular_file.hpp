// Reading the daemon's input files (configuration, reference model, state) without surprises: only a regular
// file is read (a FIFO, a device, a directory or a socket is refused before any read could block or run
// forever), and at most `max_bytes` of it (a file that is or grows larger is refused, so /dev/zero or a huge
// file can never exhaust memory). Opened O_NONBLOCK, so not even the open blocks on a FIFO.
#pragma once

#include <cstddef>
#include <string>

namespace driftwatch::firmware {

// "" on success (`out` holds the bytes), else the reason without the path: "cannot open: <errno text>",
// "not a regular file (a FIFO)", "larger than 1048576 bytes". `missing` (optional) is set when the file does
// not exist (the reason is then "cannot open: No such file or directory"). `follow_symlinks` false refuses a
// symbolic link ("not a regular file (a symbolic link)").
std::string read_regular_file(const std::string& path, std::size_t max_bytes, std::string& out, bool* missing = nullptr,
                              bool follow_symlinks = true);

// Writes `n` bytes to `path` so that a reader sees the old content or the whole new one, never a part: into
// `path`.tmp (opened O_NOFOLLOW | O_NONBLOCK, so a symbolic link or a FIFO at that name fails at once instead of
// being followed or blocking; anything but a regular file is refused before a byte is written), fsync, rename
// onto `path`, fsync of the directory. "" on success, else the reason naming the file; on failure the
// temporary file is removed and `path` is left as it was.
std::string write_file_atomically(const std::string& path, const void* data, std::size_t n);

// "" if `path` does not exist or is a regular file (a file the daemon may replace), else the reason naming it
// ("<path>: a FIFO, not a regular file").
std::string check_replaceable(const std::string& path);

// "a FIFO", "a character device", ... for a st_mode that is not a regular file.
const char* file_kind(unsigned mode);

}  // namespace driftwatch::firmware
