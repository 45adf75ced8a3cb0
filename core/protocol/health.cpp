#include "protocol/health.hpp"

#include "protocol/codec_common.hpp"

namespace driftwatch::protocol {

EncodeStatus encode(const HealthFlags& m, CanFrame& out) {
  if (m.axis >= kAxisCount || m.counter > 15 || !detail::level_ok(m.overall)) return EncodeStatus::kOutOfRange;
  std::uint64_t w = 0;
  for (std::size_t i = 0; i < kHealthCheckCount; ++i) {
    if (!detail::level_ok(m.check[i])) return EncodeStatus::kOutOfRange;
    w = bits::put(w, health_check_bit(i), 2, detail::from_level(m.check[i]));
  }
  w = bits::put(w, 20, 2, detail::from_level(m.overall));
  w = bits::put(w, 24, 24, m.sample_index);
  w = bits::put(w, 48, 4, m.counter);
  w = bits::put(w, 52, 4, 0xF);
  const std::uint32_t pgn = kPgnHealth + m.axis;
  detail::begin_frame(out, m.priority, pgn, m.source_address);
  detail::seal(out, pgn, w);
  return EncodeStatus::kOk;
}

DecodeStatus decode(const CanFrame& in, HealthFlags& m) {
  J1939Id h;
  const DecodeStatus s = detail::check_frame(in, kPgnHealth, kPgnHealth + kAxisCount - 1, h);
  if (s != DecodeStatus::kOk) return s;
  if (!detail::crc_ok(in, h.pgn)) return DecodeStatus::kBadCrc;
  const std::uint64_t w = bits::load_le64(in.data);
  HealthFlags r;
  r.axis = static_cast<std::uint8_t>(h.pgn - kPgnHealth);
  for (std::size_t i = 0; i < kHealthCheckCount; ++i) {
    r.check[i] = detail::to_level(bits::get(w, health_check_bit(i), 2));
  }
  r.overall = detail::to_level(bits::get(w, 20, 2));
  r.sample_index = static_cast<std::uint32_t>(bits::get(w, 24, 24));
  r.counter = static_cast<std::uint8_t>(bits::get(w, 48, 4));
  r.priority = h.priority;
  r.source_address = h.source_address;
  m = r;
  return DecodeStatus::kOk;
}

}  // namespace driftwatch::protocol
