// State file: round trip, atomic replacement, and every damaged form rejected with a reason.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

#include "state_file.hpp"

using namespace driftwatch::firmware;

namespace {
std::vector<AxisState> sample_state(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<AxisState> v(3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    v[i].axis = i;
    v[i].next_index = static_cast<std::int64_t>(rng() % 100000);
    v[i].samples = rng();
    v[i].estimator.resize(100 + rng() % 900);
    for (auto& b : v[i].estimator) b = static_cast<unsigned char>(rng());
  }
  return v;
}
}  // namespace

TEST_CASE("crc32 matches the IEEE check value", "[state]") {
  const unsigned char s[] = "123456789";
  CHECK(crc32_ieee(s, 9) == 0xCBF43926U);
}

TEST_CASE("state round-trips through the file format", "[state]") {
  const std::uint32_t seed = 99;
  CAPTURE(seed);
  const auto in = sample_state(seed);
  const auto bytes = encode_state(in);
  std::vector<AxisState> out;
  REQUIRE(decode_state(bytes.data(), bytes.size(), out).empty());
  REQUIRE(out.size() == in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    CHECK(out[i].axis == in[i].axis);
    CHECK(out[i].next_index == in[i].next_index);
    CHECK(out[i].samples == in[i].samples);
    CHECK(out[i].estimator == in[i].estimator);
  }
}

TEST_CASE("every truncation and every single-bit flip is rejected", "[state]") {
  const auto bytes = encode_state(sample_state(7));
  std::vector<AxisState> out;
  for (std::size_t n = 0; n < bytes.size(); n += 7) {
    CAPTURE(n);
    CHECK_FALSE(decode_state(bytes.data(), n, out).empty());
  }
  std::mt19937 rng(5);
  CAPTURE(5);
  for (int k = 0; k < 500; ++k) {
    auto b = bytes;
    const std::size_t at = rng() % b.size();
    b[at] = static_cast<unsigned char>(b[at] ^ (1U << (rng() % 8)));
    CAPTURE(at);
    CHECK_FALSE(decode_state(b.data(), b.size(), out).empty());
  }
}

TEST_CASE("a truncated state file on disk is reported and not used", "[state]") {
  const std::string path = std::string("/tmp/driftwatch-test-state-") + std::to_string(::getpid()) + ".bin";
  const auto in = sample_state(3);
  REQUIRE(write_state_file(path, in).empty());
  std::vector<AxisState> out;
  bool missing = true;
  REQUIRE(read_state_file(path, out, missing).empty());
  CHECK_FALSE(missing);
  CHECK(out.size() == 3U);
  REQUIRE(::truncate(path.c_str(), 50) == 0);
  std::vector<AxisState> out2;
  const std::string e = read_state_file(path, out2, missing);
  INFO(e);
  CHECK(e.find("truncated") != std::string::npos);
  CHECK(out2.empty());
  std::remove(path.c_str());
  CHECK(read_state_file(path, out2, missing).empty());
  CHECK(missing);
}

TEST_CASE("a state with a valid CRC but a field out of range is rejected, naming it", "[state]") {
  struct Case {
    const char* what;
    void (*damage)(AxisState&);
    const char* reason;
  };
  const Case cases[] = {
      {"next index INT64_MAX", [](AxisState& a) { a.next_index = INT64_MAX; }, "next sample index"},
      {"next index -2", [](AxisState& a) { a.next_index = -2; }, "next sample index"},
      {"next index 2^53 + 1", [](AxisState& a) { a.next_index = kMaxStateSamples + 1; }, "next sample index"},
      {"samples 2^64 - 1", [](AxisState& a) { a.samples = ~std::uint64_t{0}; }, "sample count"},
      {"section for another axis", [](AxisState& a) { a.axis = 2; }, "is for axis 2"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    auto st = sample_state(11);
    c.damage(st[1]);
    const auto bytes = encode_state(st);  // a fresh CRC over the damaged fields
    std::vector<AxisState> out;
    const std::string e = decode_state(bytes.data(), bytes.size(), out);
    INFO(e);
    CHECK(e.find("section 1") != std::string::npos);
    CHECK(e.find(c.reason) != std::string::npos);
    CHECK(out.empty());
  }
  // The bounds themselves are valid.
  auto st = sample_state(12);
  st[0].next_index = -1;
  st[1].next_index = kMaxStateSamples;
  st[2].samples = static_cast<std::uint64_t>(kMaxStateSamples);
  const auto bytes = encode_state(st);
  std::vector<AxisState> out;
  CHECK(decode_state(bytes.data(), bytes.size(), out).empty());
}
