// Instruction-count driver: `sf_icount bounded|full ORDER SAMPLES` pushes SAMPLES rate counts through one
// axis; bench/icount.sh runs it under callgrind twice and divides the difference.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "sf_setup.hpp"

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5) {
    std::fprintf(stderr, "usage: sf_icount bounded|full ORDER SAMPLES [sample|block]\n");
    return 2;
  }
  const bool block = argc == 5 && std::strcmp(argv[4], "block") == 0;
  const bool bounded = std::strcmp(argv[1], "bounded") == 0;
  const unsigned order = static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10));
  const long samples = std::strtol(argv[3], nullptr, 10);
  driftwatch::bench::Axis axis;
  if (!axis.init(bounded, order)) {
    std::fprintf(stderr, "sf_icount: init failed\n");
    return 1;
  }
  // The samples are generated up front, always kPool of them, so that generating them is start-up (it
  // cancels in icount.sh's difference) and only the estimator scales with SAMPLES.
  constexpr long kPool = 1L << 20;
  if (samples < 0 || samples > kPool) {
    std::fprintf(stderr, "sf_icount: SAMPLES must be 0..%ld\n", kPool);
    return 2;
  }
  std::vector<std::int64_t> pool(static_cast<std::size_t>(kPool));
  driftwatch::bench::Counts counts;
  for (auto& v : pool) v = counts.next();
  if (block) {
    for (long done = 0; done < samples;) {
      const long n = samples - done < 4096 ? samples - done : 4096;
      axis.est.push_block(pool.data() + done, static_cast<std::size_t>(n));
      done += n;
    }
  } else {
    for (long i = 0; i < samples; ++i) axis.est.push(pool[static_cast<std::size_t>(i)]);
  }
  std::printf("state_bytes %zu count(m=%u,N=1) %llu\n", axis.bytes, axis.est.m_at(0),
              static_cast<unsigned long long>(axis.est.cumulative(0, 1).count));
  return 0;
}
