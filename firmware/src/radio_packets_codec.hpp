// What the radio packets' encoders and decoders share: the header checks and writing, text and
// counter narrowing, and the typed reliable encode and decode. Internal to the flight core
// (radio_packets.cpp, radio_report_packets.cpp, radio_reliable_packets.cpp).
#pragma once

#include "swarm/firmware/bytes.hpp"
#include "swarm/firmware/radio_packets.hpp"

namespace swarm::fw::packet_codec {

constexpr std::uint8_t kReplacementChar = '?';

using le::Reader;
using le::Writer;

inline bool valid_mode(FlightMode m) { return static_cast<int>(m) < kFlightModeCount; }
inline bool valid_mode_code(std::uint32_t code) {
  return code < static_cast<std::uint32_t>(kFlightModeCount);
}
inline bool printable(std::uint8_t c) { return c >= 0x20 && c <= 0x7E; }

inline bool reliable_type(RadioPacketType t) {
  return t == RadioPacketType::kCommand || t == RadioPacketType::kCommandAck ||
         t == RadioPacketType::kTrajectoryChunk || t == RadioPacketType::kHeartbeat ||
         t == RadioPacketType::kSessionGrant;
}

// A valid code of q, or its NaN code where that decodes (vehicle -> bridge packets).
inline bool code_ok(const Quantiser& q, std::int64_t code, bool nan_allowed) {
  if (code >= q.min_code && code <= q.max_code) return true;
  return nan_allowed && code == q.not_finite_code;
}

// Saturating narrowing of a counter, counted once.
inline std::uint32_t saturate(std::uint32_t v, std::uint32_t max, EncodeReport& r) {
  if (v <= max) return v;
  ++r.saturated;
  return max;
}

// Up to max_chars of a NUL-terminated field (text has max_chars + 1 elements, so reading stops
// there even without a NUL), with non-printables replaced. Returns the length written to dst.
inline std::size_t copy_text(const char* text, std::size_t max_chars, std::uint8_t* dst,
                             EncodeReport& r) {
  std::size_t n = 0;
  bool replaced = false;
  while (n < max_chars && text[n] != '\0') {
    const auto c = static_cast<std::uint8_t>(text[n]);
    replaced = replaced || !printable(c);
    dst[n] = printable(c) ? c : kReplacementChar;
    ++n;
  }
  if (replaced || (n == max_chars && text[n] != '\0')) ++r.saturated;
  return n;
}

// The checks every decoder makes first, in the order that tells the most: can the header be read,
// is it this protocol, is it the packet asked for.
inline PacketError check_header(const std::uint8_t* bytes, std::size_t length,
                                RadioPacketType type) {
  if (bytes == nullptr || length < kRadioHeaderBytes) return PacketError::kTooShort;
  if (bytes[0] != kRadioProtocolVersion) return PacketError::kBadVersion;
  if (bytes[1] != static_cast<std::uint8_t>(type)) return PacketError::kWrongType;
  return PacketError::kOk;
}

inline PacketError check_exact(std::size_t length, std::size_t expected) {
  if (length < expected) return PacketError::kTooShort;
  if (length > expected) return PacketError::kTooLong;
  return PacketError::kOk;
}

// A text field is its length in one byte, then that many printable characters: how the status
// carries the vehicle type and the ack its text. `w` has room for 1 + max_chars more bytes.
inline void write_text(Writer& w, const char* text, std::size_t max_chars, EncodeReport& r) {
  std::uint8_t& length = w.out[w.pos++];
  const std::size_t n = copy_text(text, max_chars, w.out + w.pos, r);
  length = static_cast<std::uint8_t>(n);
  w.pos += n;
}

// For bytes that end in a text field whose length byte is the last of the `fixed` ones: the length
// must be at most max_chars and the bytes exactly `fixed` plus that; `chars` is set to it.
inline PacketError check_text_tail(const std::uint8_t* bytes, std::size_t length, std::size_t fixed,
                                   std::size_t max_chars, std::size_t& chars) {
  if (length < fixed) return PacketError::kTooShort;
  chars = bytes[fixed - 1];
  if (chars > max_chars) return PacketError::kOutOfRange;
  return check_exact(length, fixed + chars);
}

// The text field check_text_tail measured, into `out` with its NUL; false if a character is not
// printable.
inline bool read_text(Reader& r, std::size_t chars, char* out) {
  r.u8();  // the length, already checked
  for (std::size_t i = 0; i < chars; ++i) {
    const std::uint8_t c = r.u8();
    if (!printable(c)) return false;
    out[i] = static_cast<char>(c);
  }
  out[chars] = '\0';
  return true;
}

inline void write_header(Writer& w, RadioPacketType type, std::uint16_t vehicle_id) {
  w.u8(kRadioProtocolVersion);
  w.u8(static_cast<std::uint8_t>(type));
  w.u16(vehicle_id);
}

// Copies a finished scratch packet out if it fits.
inline std::size_t emit(const std::uint8_t* scratch, std::size_t length, std::uint8_t* out,
                        std::size_t capacity) {
  if (out == nullptr || length > capacity) return 0;
  for (std::size_t i = 0; i < length; ++i) out[i] = scratch[i];
  return length;
}

inline void finish_report(const EncodeReport& r, EncodeReport* report) {
  if (report != nullptr) *report = r;
}

inline void vec3(Writer& w, const Quantiser& q, const Real v[kAxes], EncodeReport& r) {
  for (int a = 0; a < kAxes; ++a) w.i16(quantise(q, v[a], &r));
}

// Typed reliable decode: the type is checked before the framing so that a short packet of another
// type is reported as the wrong type.
template <typename Packet>
PacketError decode_reliable_typed(const std::uint8_t* bytes, std::size_t length,
                                  RadioPacketType type, Packet& out) {
  const PacketError header = check_header(bytes, length, type);
  if (header != PacketError::kOk) return header;
  ReliableFrame frame;
  const PacketError framing = decode_reliable(bytes, length, frame);
  if (framing != PacketError::kOk) return framing;
  decltype(out.body) body;
  const PacketError inner = decode_body(frame.body, frame.body_length, body);
  if (inner != PacketError::kOk) return inner;
  out.link = frame.link;
  out.body = body;
  for (std::size_t i = 0; i < frame.mac.length; ++i) out.mac.bytes[i] = frame.mac.data[i];
  out.mac.length = frame.mac.length;
  return PacketError::kOk;
}

template <typename Packet>
std::size_t encode_reliable_typed(const Packet& p, RadioPacketType type, std::uint8_t* out,
                                  std::size_t capacity, EncodeReport* report) {
  std::uint8_t body[kMaxReliableBodyBytes];
  const std::size_t n = encode_body(p.body, body, sizeof body, report);
  if (n == 0) return 0;
  return encode_reliable(type, p.link, body, n, out, capacity);
}

}  // namespace swarm::fw::packet_codec
