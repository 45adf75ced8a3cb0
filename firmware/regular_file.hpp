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

// "a FIFO", "a character device", ... for a st_mode that is not a regular file.
const char* file_kind(unsigned mode);

}  // namespace driftwatch::firmware
