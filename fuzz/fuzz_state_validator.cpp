// libFuzzer target: sf::Estimator::check_state on damaged persisted states, then the estimator running on every
// state it accepts. Input: byte 0 picks the configuration (input kind, live window on or off, full or bounded
// overlap); byte 1 how many samples build the valid state first; then records of 3 bytes (16-bit offset into
// the state, a byte XORed there) damage it; what is left is the sample values pushed after an import.
// Properties (any violation aborts; the sanitizers catch undefined behaviour, e.g. a signed overflow in the
// unchecked difference table, which check_state must keep from ever being reached):
//   - import_state() takes exactly what check_state() passes, and leaves the estimator untouched otherwise;
//   - an accepted state streams on through push() and push_block() and reads out every (level, order).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "sf/estimator.hpp"

using namespace driftwatch;

namespace {

struct Aligned {
  std::vector<unsigned char> raw;
  unsigned char* p = nullptr;
  explicit Aligned(std::size_t n) : raw(n + sf::Estimator::kStorageAlign) {
    const auto mis = reinterpret_cast<std::uintptr_t>(raw.data()) % sf::Estimator::kStorageAlign;
    p = raw.data() + (mis == 0U ? 0U : sf::Estimator::kStorageAlign - mis);
  }
};

void check(bool ok) {
  if (!ok) std::abort();
}

std::int64_t value_of(const std::uint8_t* d, std::size_t i) {
  // Mostly small, sometimes near the int64 range (the re-basing and the checked paths).
  const std::uint8_t b = d[i];
  if ((b & 0xF0U) == 0xF0U) return (b & 1U) != 0U ? INT64_MAX - b : INT64_MIN + b;
  return static_cast<std::int64_t>(static_cast<std::int8_t>(b)) * 997;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t pick = data[0];
  static const std::uint32_t ms[] = {1, 2, 4, 8, 16, 32};
  sf::Config c;
  c.kind = static_cast<sf::InputKind>(pick % 3U);
  c.max_order = sf::kMaxOrder;
  c.m_list = ms;
  c.m_count = 6;
  c.overlap_p = (pick & 4U) != 0U ? 2U : 0U;
  c.live_window_points = (pick & 8U) != 0U ? 64U : 0U;
  const std::size_t bytes = sf::Estimator::state_bytes(c);
  Aligned a(bytes), b(bytes);
  sf::Estimator src, dst;
  check(src.init(c, a.p, bytes) == sf::ConfigStatus::kOk);
  check(dst.init(c, b.p, bytes) == sf::ConfigStatus::kOk);
  for (unsigned i = 0; i < 4U * data[1]; ++i)
    src.push(static_cast<std::int64_t>((i * 2654435761U) % 20001U) - 10000, i % 37U == 5U ? sf::SampleStatus::kMissing : sf::SampleStatus::kValid);
  std::vector<unsigned char> st(bytes);
  check(src.export_state(st.data(), st.size()) == bytes);
  check(src.check_state(st.data(), st.size()) == sf::StateStatus::kOk);

  std::size_t at = 2;
  const std::size_t records = (size - 2) / 3 < 8 ? (size - 2) / 3 : 8;
  for (std::size_t r = 0; r < records; ++r, at += 3) {
    const std::size_t off = (static_cast<std::size_t>(data[at]) | static_cast<std::size_t>(data[at + 1]) << 8) % bytes;
    st[off] = static_cast<unsigned char>(st[off] ^ data[at + 2]);
  }
  std::vector<unsigned char> before(bytes);
  check(dst.export_state(before.data(), before.size()) == bytes);
  const bool sound = dst.check_state(st.data(), st.size()) == sf::StateStatus::kOk;
  check(dst.import_state(st.data(), st.size()) == sound);
  if (!sound) {
    std::vector<unsigned char> after(bytes);
    check(dst.export_state(after.data(), after.size()) == bytes);
    check(std::memcmp(before.data(), after.data(), bytes) == 0);
    return 0;
  }
  std::vector<std::int64_t> block;
  for (std::size_t i = at; i < size; ++i) {
    const std::int64_t v = value_of(data, i);
    if ((data[i] & 3U) == 0U) {
      dst.push(v, (data[i] & 4U) != 0U ? sf::SampleStatus::kMissing : sf::SampleStatus::kValid);
    } else {
      block.push_back(v);
    }
  }
  if (!block.empty()) dst.push_block(block.data(), block.size());
  for (std::size_t l = 0; l < dst.level_count(); ++l) {
    for (unsigned n = 1; n <= dst.max_order(); ++n) {
      (void)dst.cumulative(l, n);
      (void)dst.live(l, n);
    }
  }
  // Streaming keeps the invariants: what the estimator exports it accepts again.
  std::vector<unsigned char> again(bytes);
  check(dst.export_state(again.data(), again.size()) == bytes);
  check(dst.check_state(again.data(), again.size()) == sf::StateStatus::kOk);
  return 0;
}
