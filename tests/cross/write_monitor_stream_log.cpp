// write_monitor_stream_log OUT: the golden monitor stream (monitor_scenario.hpp) as a candump -L log file.
#include <cstdio>

#include "monitor_stream_log.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_monitor_stream_log OUT\n");
    return 2;
  }
  const std::string log = driftwatch::golden_monitor::stream_log();
  std::FILE* f = std::fopen(argv[1], "wb");
  if (f == nullptr) {
    std::perror(argv[1]);
    return 1;
  }
  const bool ok = std::fwrite(log.data(), 1, log.size(), f) == log.size();
  if (std::fclose(f) != 0 || !ok) {
    std::fprintf(stderr, "write_monitor_stream_log: %s: write failed\n", argv[1]);
    return 1;
  }
  return 0;
}
