// The reliable exchange: the authenticated framing with session and sequence, and the packets that
// travel in it (command, its ack, trajectory chunk, session grant).
#include "radio_packets_codec.hpp"

namespace swarm::fw {

namespace {

constexpr std::uint8_t kAckFlagAccepted = 1u << 0;
constexpr std::uint8_t kAckFlagAnswerStep = 1u << 1;
constexpr std::uint8_t kAckReservedFlags =
    static_cast<std::uint8_t>(~(kAckFlagAccepted | kAckFlagAnswerStep));

}  // namespace

using namespace packet_codec;

// ---- Reliable framing --------------------------------------------------------------------------

MacSpan mac_span(const std::uint8_t* packet, std::size_t length) {
  if (packet == nullptr || length < kReliableOverheadBytes) return MacSpan{};
  return MacSpan{packet, length - kMacBytes};
}

bool write_tag(std::uint8_t* packet, std::size_t length, const MacTag& tag) {
  if (packet == nullptr || length < kReliableOverheadBytes) return false;
  for (int i = 0; i < kMacBytes; ++i) packet[length - kMacBytes + i] = tag.bytes[i];
  return true;
}

std::size_t encode_reliable(RadioPacketType type, const ReliableFields& link,
                            const std::uint8_t* body, std::size_t body_length, std::uint8_t* out,
                            std::size_t capacity) {
  if (!reliable_type(type) || link.vehicle_id == 0 || body_length > kMaxReliableBodyBytes ||
      (body == nullptr && body_length != 0)) {
    return 0;
  }
  const std::size_t total = kReliableOverheadBytes + body_length;
  if (out == nullptr || total > capacity) return 0;
  Writer w{out};
  write_header(w, type, link.vehicle_id);
  w.u32(link.session);
  w.u32(link.sequence);
  w.bytes(body, body_length);
  w.bytes(link.tag.bytes, kMacBytes);
  return w.pos;
}

PacketError decode_reliable(const std::uint8_t* bytes, std::size_t length, ReliableFrame& out) {
  if (bytes == nullptr || length < kRadioHeaderBytes) return PacketError::kTooShort;
  if (bytes[0] != kRadioProtocolVersion) return PacketError::kBadVersion;
  const auto type = static_cast<RadioPacketType>(bytes[1]);
  if (!reliable_type(type)) return PacketError::kWrongType;
  if (length < kReliableOverheadBytes) return PacketError::kTooShort;
  if (length > static_cast<std::size_t>(kMaxRfPayloadBytes)) return PacketError::kTooLong;
  Reader r{bytes, 2};
  ReliableFrame f;
  f.type = type;
  f.link.vehicle_id = r.u16();
  if (f.link.vehicle_id == 0) return PacketError::kOutOfRange;
  f.link.session = r.u32();
  f.link.sequence = r.u32();
  f.body = bytes + kReliablePrefixBytes;
  f.body_length = length - kReliableOverheadBytes;
  for (int i = 0; i < kMacBytes; ++i) f.link.tag.bytes[i] = bytes[length - kMacBytes + i];
  f.mac = MacSpan{bytes, length - kMacBytes};
  out = f;
  return PacketError::kOk;
}

// ---- Command -----------------------------------------------------------------------------------

std::size_t encode_body(const CommandBody& b, std::uint8_t* out, std::size_t capacity,
                        EncodeReport* report) {
  EncodeReport r;
  const std::int64_t altitude = quantise(kAltitudeQ, b.altitude_m, &r);
  finish_report(r, report);
  if (static_cast<int>(b.kind) >= kRadioCommandKindCount || r.saturated != 0 || r.not_finite != 0) {
    return 0;
  }
  std::uint8_t scratch[kCommandBodyBytes];
  Writer w{scratch};
  w.u8(static_cast<std::uint8_t>(b.kind));
  w.u16(static_cast<std::uint16_t>(altitude));
  return emit(scratch, w.pos, out, capacity);
}

PacketError decode_body(const std::uint8_t* bytes, std::size_t length, CommandBody& out) {
  if (bytes == nullptr) return PacketError::kTooShort;
  const PacketError e = check_exact(length, kCommandBodyBytes);
  if (e != PacketError::kOk) return e;
  Reader r{bytes};
  const std::uint8_t kind = r.u8();
  const std::int64_t altitude = r.u16();
  if (kind >= kRadioCommandKindCount || !code_ok(kAltitudeQ, altitude, false)) {
    return PacketError::kOutOfRange;
  }
  out.kind = static_cast<RadioCommandKind>(kind);
  out.altitude_m = dequantise(kAltitudeQ, altitude);
  return PacketError::kOk;
}

std::size_t encode(const CommandPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  return encode_reliable_typed(p, RadioPacketType::kCommand, out, capacity, report);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, CommandPacket& out) {
  return decode_reliable_typed(bytes, length, RadioPacketType::kCommand, out);
}

// ---- Session grant (its body: radio_session_packets.cpp) ----------------------------------------

std::size_t encode(const SessionGrantPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  return encode_reliable_typed(p, RadioPacketType::kSessionGrant, out, capacity, report);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, SessionGrantPacket& out) {
  return decode_reliable_typed(bytes, length, RadioPacketType::kSessionGrant, out);
}

// ---- Command ack -------------------------------------------------------------------------------

std::size_t encode_body(const AckBody& b, std::uint8_t* out, std::size_t capacity,
                        EncodeReport* report) {
  EncodeReport r;
  finish_report(r, report);
  if (!valid_mode(b.mode_after) || static_cast<int>(b.reason) >= kAckReasonCount) return 0;
  std::uint8_t scratch[kAckBodyFixedBytes + kMaxAckTextChars];
  Writer w{scratch};
  w.u8(static_cast<std::uint8_t>((b.accepted ? kAckFlagAccepted : 0u) |
                                 (b.has_answer_step ? kAckFlagAnswerStep : 0u)));
  w.u8(static_cast<std::uint8_t>(b.mode_after));
  w.u8(static_cast<std::uint8_t>(b.reason));
  w.u32(b.start_step);
  w.u16(b.has_answer_step ? b.answer_step : std::uint16_t{0});
  write_text(w, b.text, kMaxAckTextChars, r);
  finish_report(r, report);
  return emit(scratch, w.pos, out, capacity);
}

PacketError decode_body(const std::uint8_t* bytes, std::size_t length, AckBody& out) {
  if (bytes == nullptr) return PacketError::kTooShort;
  std::size_t n = 0;
  const PacketError e = check_text_tail(bytes, length, kAckBodyFixedBytes, kMaxAckTextChars, n);
  if (e != PacketError::kOk) return e;
  Reader r{bytes};
  AckBody b;
  const std::uint8_t flags = r.u8();
  const std::uint8_t mode = r.u8();
  const std::uint8_t reason = r.u8();
  if ((flags & kAckReservedFlags) != 0 || !valid_mode_code(mode) || reason >= kAckReasonCount) {
    return PacketError::kOutOfRange;
  }
  b.accepted = (flags & kAckFlagAccepted) != 0;
  b.mode_after = static_cast<FlightMode>(mode);
  b.reason = static_cast<AckReason>(reason);
  b.start_step = r.u32();
  b.has_answer_step = (flags & kAckFlagAnswerStep) != 0;
  b.answer_step = r.u16();
  if (!b.has_answer_step && b.answer_step != 0)
    return PacketError::kOutOfRange;  // one encoding each
  if (!read_text(r, n, b.text)) return PacketError::kOutOfRange;
  out = b;
  return PacketError::kOk;
}

std::size_t encode(const CommandAckPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  return encode_reliable_typed(p, RadioPacketType::kCommandAck, out, capacity, report);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, CommandAckPacket& out) {
  return decode_reliable_typed(bytes, length, RadioPacketType::kCommandAck, out);
}

// ---- Trajectory chunk --------------------------------------------------------------------------

namespace {

bool chunk_counts_ok(std::uint16_t handle, std::uint16_t index, std::uint16_t count,
                     std::size_t points, std::uint32_t start_step) {
  return handle != 0 && count >= 1 && count <= kMaxTrajectoryChunks && index < count &&
         points <= static_cast<std::size_t>(kTrajectoryPointsPerChunk) &&
         (points != 0 || start_step != 0);
}

std::size_t chunk_body_bytes(std::size_t points) {
  return kChunkBodyFixedBytes +
         (points == 0 ? 0 : kChunkFirstPointBytes + (points - 1) * kChunkPointBytes);
}

}  // namespace

std::size_t encode_body(const TrajectoryChunkBody& b, std::uint8_t* out, std::size_t capacity,
                        EncodeReport* report) {
  EncodeReport r;
  finish_report(r, report);
  if (!chunk_counts_ok(b.plan_handle, b.chunk_index, b.chunk_count, b.point_count, b.start_step)) {
    return 0;
  }
  std::uint8_t scratch[kMaxChunkBodyBytes];
  Writer w{scratch};
  w.u16(b.plan_handle);
  w.u16(b.chunk_index);
  w.u16(b.chunk_count);
  w.u32(b.start_step);
  const std::int64_t t0_ms =
      b.point_count == 0 ? 0 : quantise(kTrajectoryTimeQ, b.points[0].t_s, &r);
  w.u32(static_cast<std::uint32_t>(t0_ms < 0 ? 0 : t0_ms));
  w.u8(b.point_count);
  for (int i = 0; i < b.point_count; ++i) {
    const RadioTrajectoryPoint& pt = b.points[i];
    if (i > 0) {
      const std::int64_t t_ms = quantise(kTrajectoryTimeQ, pt.t_s, &r);
      const std::int64_t dt_ms = t_ms - t0_ms;
      const bool dt_ok = dt_ms >= 0 && dt_ms <= kMaxChunkPointOffsetMs;
      // A NaN time is already counted as not finite; anything else that does not fit is out of
      // range.
      if (!dt_ok && t_ms != kTrajectoryTimeQ.not_finite_code) ++r.saturated;
      w.u16(static_cast<std::uint16_t>(dt_ok ? dt_ms : 0));
    }
    vec3(w, kPositionQ, pt.position_m, r);
    w.i16(quantise(kYawQ, pt.yaw_rad, &r));
  }
  finish_report(r, report);
  // A vehicle must fly the plan it was given or none: nothing is clamped on the way up.
  if (r.saturated != 0 || r.not_finite != 0) return 0;
  return emit(scratch, w.pos, out, capacity);
}

PacketError decode_body(const std::uint8_t* bytes, std::size_t length, TrajectoryChunkBody& out) {
  if (bytes == nullptr || length < kChunkBodyFixedBytes) return PacketError::kTooShort;
  const std::size_t n = bytes[kChunkBodyFixedBytes - 1];
  if (n > static_cast<std::size_t>(kTrajectoryPointsPerChunk)) return PacketError::kOutOfRange;
  const PacketError e = check_exact(length, chunk_body_bytes(n));
  if (e != PacketError::kOk) return e;
  Reader r{bytes};
  TrajectoryChunkBody b;
  b.plan_handle = r.u16();
  b.chunk_index = r.u16();
  b.chunk_count = r.u16();
  b.start_step = r.u32();
  const std::int64_t t0_ms = r.u32();
  r.u8();  // the point count, read above
  if (!chunk_counts_ok(b.plan_handle, b.chunk_index, b.chunk_count, n, b.start_step) ||
      t0_ms > kMaxTrajectoryTimeMs || (n == 0 && t0_ms != 0)) {
    return PacketError::kOutOfRange;
  }
  b.point_count = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    RadioTrajectoryPoint& pt = b.points[i];
    const std::int64_t t_ms = t0_ms + (i == 0 ? 0 : static_cast<std::int64_t>(r.u16()));
    if (t_ms > kMaxTrajectoryTimeMs) return PacketError::kOutOfRange;
    pt.t_s = dequantise(kTrajectoryTimeQ, t_ms);
    for (int a = 0; a < kAxes; ++a) {
      const std::int64_t code = r.i16();
      if (!code_ok(kPositionQ, code, false)) return PacketError::kOutOfRange;
      pt.position_m[a] = dequantise(kPositionQ, code);
    }
    const std::int64_t yaw = r.i16();
    if (!code_ok(kYawQ, yaw, false)) return PacketError::kOutOfRange;
    pt.yaw_rad = dequantise(kYawQ, yaw);
  }
  out = b;
  return PacketError::kOk;
}

std::size_t encode(const TrajectoryChunkPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  return encode_reliable_typed(p, RadioPacketType::kTrajectoryChunk, out, capacity, report);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, TrajectoryChunkPacket& out) {
  return decode_reliable_typed(bytes, length, RadioPacketType::kTrajectoryChunk, out);
}

}  // namespace swarm::fw
