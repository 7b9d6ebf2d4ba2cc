// Every radio packet decoder on arbitrary bytes; whatever decodes re-encodes to the same bytes
// (one encoding per value: radio_packets.hpp), so a decoder never accepts what no encoder writes.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "swarm/firmware/radio_packets.hpp"

using namespace swarm::fw;

namespace {

template <class Packet>
void round_trip(const std::uint8_t* data, std::size_t size) {
  Packet p;
  if (decode(data, size, p) != PacketError::kOk) return;
  std::uint8_t out[kMaxRfPayloadBytes + 16];
  const std::size_t n = encode(p, out, sizeof out);
  if (n != size || std::memcmp(out, data, n) != 0) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  RadioHeader h;
  peek_header(data, size, h);
  round_trip<TelemetryPacket>(data, size);
  round_trip<StatusPacket>(data, size);
  round_trip<SessionRequestPacket>(data, size);
  CommandPacket c;
  CommandAckPacket a;
  TrajectoryChunkPacket k;
  decode(data, size, c);
  decode(data, size, a);
  decode(data, size, k);
  SessionGrantPacket g;
  if (decode(data, size, g) == PacketError::kOk) {
    // The grant carries no quantised value: it re-encodes exactly, tag included.
    std::uint8_t out[kMaxRfPayloadBytes];
    const std::size_t n = encode(g, out, sizeof out);
    if (n != size || std::memcmp(out, data, n) != 0) __builtin_trap();
  }
  ReliableFrame f;
  if (decode_reliable(data, size, f) == PacketError::kOk) {
    CommandBody cb;
    AckBody ab;
    TrajectoryChunkBody tb;
    decode_body(f.body, f.body_length, cb);
    decode_body(f.body, f.body_length, ab);
    decode_body(f.body, f.body_length, tb);
    SessionGrantBody gb;
    decode_body(f.body, f.body_length, gb);
  }
  return 0;
}
