// The two benchmark configurations (docs/benchmarks.md): bounded (N = 1..4, octave to 2^24, P = 16) and full
// overlap (N = 1..4, octave to m = 4096), one axis of rate counts.
#pragma once
#include <cstdint>
#include <cstring>
#include <memory>

#include "sf/estimator.hpp"
#include "sf/tau_ladder.hpp"

namespace driftwatch::bench {

struct Axis {
  std::uint32_t ladder[32]{};
  std::unique_ptr<unsigned char[]> raw;
  sf::Estimator est;
  std::size_t bytes = 0;

  bool init(bool bounded, unsigned max_order = 4) {
    sf::Config c;
    c.kind = sf::InputKind::kRateCounts;
    c.max_order = max_order;
    c.overlap_p = bounded ? 16U : 0U;
    c.m_list = ladder;
    c.m_count = sf::octave_ladder(bounded ? (1U << 24) : 4096U, ladder, 32);
    bytes = sf::Estimator::state_bytes(c);
    raw.reset(new unsigned char[bytes + 16]);
    auto* p = raw.get() + (16 - reinterpret_cast<std::uintptr_t>(raw.get()) % 16) % 16;
    return est.init(c, p, bytes) == sf::ConfigStatus::kOk;
  }
};

// Deterministic pseudo-random 16-bit rate counts (xorshift; cheap next to the estimator).
struct Counts {
  std::uint64_t s = 0x9E3779B97F4A7C15ULL;
  std::int64_t next() {
    s ^= s << 13U;
    s ^= s >> 7U;
    s ^= s << 17U;
    return static_cast<std::int64_t>(s & 0xFFFFU) - 32768;
  }
};

}  // namespace driftwatch::bench
