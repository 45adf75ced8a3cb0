#include "protocol/native.hpp"

#include "protocol/codec_common.hpp"

namespace driftwatch::protocol {

EncodeStatus encode(const NativeSample& m, CanFrame& out) {
  if (m.axis >= kAxisCount) return EncodeStatus::kOutOfRange;
  std::uint64_t w = 0;
  std::uint32_t pgn = 0;
  switch (m.kind) {
    case NativeKind::kRate:
      if (m.rate_counts < kNativeRateMin || m.rate_counts > kNativeRateMax) return EncodeStatus::kOutOfRange;
      w = bits::put(w, 0, 24, static_cast<std::uint64_t>(static_cast<std::uint32_t>(m.rate_counts)));
      pgn = kPgnNativeRate + m.axis;
      break;
    case NativeKind::kAngle:
      w = bits::put(w, 0, 24, m.angle_counts);
      pgn = kPgnNativeAngle + m.axis;
      break;
    default: return EncodeStatus::kOutOfRange;
  }
  w = bits::put(w, 24, 24, m.sequence);
  w = bits::put(w, 48, 1, m.saturated ? 1u : 0u);
  w = bits::put(w, 49, 1, m.invalid ? 1u : 0u);
  w = bits::put(w, 50, 1, m.initialising ? 1u : 0u);
  w = bits::put(w, 51, 5, 0x1F);  // reserved
  detail::begin_frame(out, m.priority, pgn, m.source_address);
  detail::seal(out, pgn, w);
  return EncodeStatus::kOk;
}

EncodeStatus encode(const NativeSensorInfo& m, CanFrame& out) {
  if (m.counter > 15 || !detail::level_ok(m.state)) return EncodeStatus::kOutOfRange;
  std::uint64_t w = 0;
  w = bits::put(w, 0, 16, static_cast<std::uint16_t>(m.temperature));
  w = bits::put(w, 16, 24, m.sequence);
  w = bits::put(w, 40, 2, detail::from_level(m.state));
  w = bits::put(w, 42, 6, 0x3F);
  w = bits::put(w, 48, 4, m.counter);
  w = bits::put(w, 52, 4, 0xF);
  detail::begin_frame(out, m.priority, kPgnNativeSensorInfo, m.source_address);
  detail::seal(out, kPgnNativeSensorInfo, w);
  return EncodeStatus::kOk;
}

DecodeStatus decode(const CanFrame& in, NativeSensorInfo& m) {
  J1939Id h;
  const DecodeStatus s = detail::check_frame(in, kPgnNativeSensorInfo, kPgnNativeSensorInfo, h);
  if (s != DecodeStatus::kOk) return s;
  if (!detail::crc_ok(in, h.pgn)) return DecodeStatus::kBadCrc;
  const std::uint64_t w = bits::load_le64(in.data);
  NativeSensorInfo r;
  r.temperature = static_cast<std::int16_t>(bits::sign_extend(bits::get(w, 0, 16), 16));
  r.sequence = static_cast<std::uint32_t>(bits::get(w, 16, 24));
  r.state = detail::to_level(bits::get(w, 40, 2));
  r.counter = static_cast<std::uint8_t>(bits::get(w, 48, 4));
  r.priority = h.priority;
  r.source_address = h.source_address;
  m = r;
  return DecodeStatus::kOk;
}

}  // namespace driftwatch::protocol
