// radio_packets: the reliable framing and the MAC helpers, exercised with the real radio_auth and
// radio_reliability code.
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>

#include "swarm/firmware/radio_auth.hpp"
#include "swarm/firmware/radio_reliability.hpp"

namespace swarm::fw {
namespace {

using namespace packets_test;

MacKey test_key() {
  MacKey k;
  for (int i = 0; i < kMacKeyBytes; ++i) k.bytes[i] = static_cast<std::uint8_t>(0x40 + i);
  return k;
}

// Bridge side: the tag over the packet as it will be sent.
void seal(Bytes& packet, MacDomain domain) {
  const MacSpan s = mac_span(packet.data(), packet.size());
  ASSERT_NE(s.data, nullptr);
  ReliableFrame f;
  ASSERT_EQ(decode_reliable(packet.data(), packet.size(), f), PacketError::kOk);
  const MacTag tag = compute_tag(test_key(), domain, f.link.vehicle_id, f.link.session,
                                 f.link.sequence, s.data, s.length);
  ASSERT_TRUE(write_tag(packet.data(), packet.size(), tag));
}

TEST(RadioPackets, MacSpanIsEverythingBeforeTheTag) {
  const MacSpan s = mac_span(kGoldenCommand.data(), kGoldenCommand.size());
  EXPECT_EQ(s.data, kGoldenCommand.data());
  EXPECT_EQ(s.length, kGoldenCommand.size() - kMacBytes);
  EXPECT_EQ(mac_span(kGoldenCommand.data(), kReliableOverheadBytes - 1).data, nullptr);
  EXPECT_EQ(mac_span(nullptr, 30).length, 0u);
  std::uint8_t small[kReliableOverheadBytes - 1] = {};
  EXPECT_FALSE(write_tag(small, sizeof small, MacTag{}));

  ReliableFrame f;
  ASSERT_EQ(decode_reliable(kGoldenAck.data(), kGoldenAck.size(), f), PacketError::kOk);
  EXPECT_EQ(f.type, RadioPacketType::kCommandAck);
  EXPECT_EQ(f.link.sequence, 42u);
  EXPECT_EQ(f.body, kGoldenAck.data() + kReliablePrefixBytes);
  EXPECT_EQ(f.body_length, kGoldenAck.size() - kReliableOverheadBytes);
  EXPECT_EQ(f.mac.length, kGoldenAck.size() - kMacBytes);
  Bytes too_long(kMaxRfPayloadBytes + 1, 0);
  too_long[0] = kRadioProtocolVersion;
  too_long[1] = static_cast<std::uint8_t>(RadioPacketType::kCommand);
  too_long[2] = 1;
  EXPECT_EQ(decode_reliable(too_long.data(), too_long.size(), f), PacketError::kTooLong);
  too_long.pop_back();
  EXPECT_EQ(decode_reliable(too_long.data(), too_long.size(), f), PacketError::kOk);
}

TEST(RadioPackets, EncodeReliableRefusesWhatCannotTravel) {
  std::uint8_t out[128];
  std::uint8_t body[kMaxReliableBodyBytes + 1] = {};
  const ReliableFields l = link(1, 0);
  EXPECT_EQ(
      encode_reliable(RadioPacketType::kCommand, l, body, kMaxReliableBodyBytes, out, sizeof out),
      static_cast<std::size_t>(kMaxRfPayloadBytes));
  EXPECT_EQ(encode_reliable(RadioPacketType::kCommand, l, body, kMaxReliableBodyBytes + 1, out,
                            sizeof out),
            0u);
  EXPECT_EQ(encode_reliable(RadioPacketType::kTelemetry, l, body, 3, out, sizeof out), 0u);
  EXPECT_EQ(encode_reliable(RadioPacketType::kStatus, l, body, 3, out, sizeof out), 0u);
  EXPECT_EQ(encode_reliable(RadioPacketType::kCommand, l, nullptr, 3, out, sizeof out), 0u);
  EXPECT_EQ(encode_reliable(RadioPacketType::kCommand, l, body, 3, out, 22), 0u);
  ReliableFields zero = l;
  zero.vehicle_id = 0;
  EXPECT_EQ(encode_reliable(RadioPacketType::kCommand, zero, body, 3, out, sizeof out), 0u);
}

// The whole path: RetryQueue on the bridge, CommandGate on the vehicle, ack authenticated back.
TEST(RadioPackets, CommandTravelsThroughReliabilityAndTheAckIsAuthentic) {
  const RetryConfig config;
  RetryQueue queue;
  queue.init(&config);
  CommandGate gate;
  gate.init(test_key(), kVehicle);

  CommandBody body;
  body.kind = RadioCommandKind::kTakeoff;
  body.altitude_m = Real(1.2);
  std::uint8_t payload[kMaxReliableBodyBytes];
  const std::size_t payload_length = encode_body(body, payload, sizeof payload);
  ASSERT_EQ(payload_length, kCommandBodyBytes);
  std::uint32_t sequence = 0;
  ASSERT_EQ(queue.push(payload, payload_length, &sequence), PushResult::kQueued);

  const RetryAction action = queue.due(0);
  ASSERT_EQ(action.event, RetryEvent::kSend);
  ReliableFields l;
  l.vehicle_id = kVehicle;
  l.session = kSession;
  l.sequence = action.sequence;
  std::uint8_t wire[kMaxRfPayloadBytes];
  const std::size_t n = encode_reliable(RadioPacketType::kCommand, l, action.payload,
                                        action.payload_length, wire, sizeof wire);
  ASSERT_EQ(n, kCommandBytes);
  Bytes packet(wire, wire + n);
  seal(packet, MacDomain::kCommand);

  // Vehicle: framing, MAC, then the body.
  CommandPacket cmd;
  ASSERT_EQ(dec(packet, cmd), PacketError::kOk);
  EXPECT_EQ(
      gate.check(cmd.link.session, cmd.link.sequence, cmd.mac.bytes, cmd.mac.length, cmd.link.tag),
      CommandVerdict::kExecute);
  EXPECT_EQ(cmd.body.kind, RadioCommandKind::kTakeoff);
  EXPECT_NEAR(cmd.body.altitude_m, Real(1.2), tolerance(kAltitudeQ, 1.2f));

  // Re-typed as a trajectory chunk (or a different version), the same tag no longer verifies.
  for (std::size_t offset : {std::size_t{0}, std::size_t{1}}) {
    Bytes retyped = packet;
    retyped[offset] = offset == 1 ? static_cast<std::uint8_t>(RadioPacketType::kTrajectoryChunk)
                                  : std::uint8_t{3};
    const MacSpan s = mac_span(retyped.data(), retyped.size());
    EXPECT_FALSE(verify_tag(test_key(), MacDomain::kCommand, kVehicle, kSession, sequence, s.data,
                            s.length, cmd.link.tag));
  }

  // Vehicle answers; the ack's tag covers its verdict.
  CommandAckPacket ack;
  ack.link = cmd.link;
  ack.body.accepted = true;
  ack.body.mode_after = FlightMode::kTakeoff;
  ack.body.reason = AckReason::kOk;
  Bytes ack_bytes = enc(ack);
  ASSERT_FALSE(ack_bytes.empty());
  seal(ack_bytes, MacDomain::kAck);

  // Bridge: authenticate, then complete the command.
  CommandAckPacket got;
  ASSERT_EQ(dec(ack_bytes, got), PacketError::kOk);
  EXPECT_TRUE(verify_tag(test_key(), MacDomain::kAck, got.link.vehicle_id, got.link.session,
                         got.link.sequence, got.mac.bytes, got.mac.length, got.link.tag));
  EXPECT_TRUE(queue.ack(got.link.sequence));
  EXPECT_TRUE(queue.empty());

  // A flipped verdict does not verify: the gate's empty-payload ack tag would not have caught it.
  Bytes flipped = ack_bytes;
  flipped[12] ^= 0x01;
  CommandAckPacket forged;
  ASSERT_EQ(dec(flipped, forged), PacketError::kOk);
  EXPECT_FALSE(forged.body.accepted);
  EXPECT_FALSE(verify_tag(test_key(), MacDomain::kAck, forged.link.vehicle_id, forged.link.session,
                          forged.link.sequence, forged.mac.bytes, forged.mac.length,
                          forged.link.tag));
}

// An authentic frame whose body a vehicle does not understand is still authentic: framing and
// MAC first, so it can be answered kMalformed instead of being resent until the bridge gives up.
TEST(RadioPackets, AuthenticButMalformedBodyIsDistinguishable) {
  CommandGate gate;
  gate.init(test_key(), kVehicle);
  const std::uint8_t body[] = {0x2A, 0x00, 0x00};  // a command kind this vehicle does not know
  std::uint8_t wire[kMaxRfPayloadBytes];
  const std::size_t n =
      encode_reliable(RadioPacketType::kCommand, link(9, 0), body, sizeof body, wire, sizeof wire);
  Bytes packet(wire, wire + n);
  seal(packet, MacDomain::kCommand);
  CommandPacket cmd;
  EXPECT_EQ(dec(packet, cmd), PacketError::kOutOfRange);
  ReliableFrame f;
  ASSERT_EQ(decode_reliable(packet.data(), packet.size(), f), PacketError::kOk);
  EXPECT_EQ(gate.check(f.link.session, f.link.sequence, f.mac.data, f.mac.length, f.link.tag),
            CommandVerdict::kExecute);
  CommandBody b;
  EXPECT_EQ(decode_body(f.body, f.body_length, b), PacketError::kOutOfRange);
}

}  // namespace
}  // namespace swarm::fw
