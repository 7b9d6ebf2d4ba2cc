// radio_packets: the documented packet sizes, and the wire layout pinned by golden byte vectors
// computed from the header's layout tables (not by the code under test).
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace swarm::fw {
namespace {

using namespace packets_test;

TEST(RadioPackets, SizesAreTheDocumentedOnes) {
  EXPECT_EQ(kTelemetryBytes, 32u);
  EXPECT_EQ(enc(typical_telemetry()).size(), 32u);
  EXPECT_EQ(kStatusFixedBytes, 51u);
  EXPECT_EQ(kMaxStatusBytes, 83u);
  EXPECT_EQ(kCommandBytes, 23u);
  EXPECT_EQ(kAckFixedBytes, 30u);
  EXPECT_EQ(kMaxAckBytes, 84u);
  EXPECT_EQ(kMaxChunkBytes, 83u);
  EXPECT_EQ(kSessionRequestBytes, 8u);
  EXPECT_EQ(kSessionGrantBytes, 32u);
  EXPECT_EQ(enc(start_chunk()).size(), 35u);
  EXPECT_EQ(enc(full_chunk()).size(), 83u);
  for (int n = 1; n <= kTrajectoryPointsPerChunk; ++n) {
    TrajectoryChunkPacket c = full_chunk();
    c.body.point_count = static_cast<std::uint8_t>(n);
    EXPECT_EQ(enc(c).size(), static_cast<std::size_t>(33 + 10 * n));
  }
  StatusPacket s = typical_status();
  set_text(s.vehicle_type, std::string(kMaxVehicleTypeChars, 'v'));
  EXPECT_EQ(enc(s).size(), kMaxStatusBytes);
  CommandAckPacket a = typical_ack();
  set_text(a.body.text, std::string(kMaxAckTextChars, 'r'));
  EXPECT_EQ(enc(a).size(), kMaxAckBytes);
}

// ---- Golden vectors ----------------------------------------------------------------------------

TEST(RadioPackets, SessionPacketsMatchTheirGoldenVectorsAndRefuseNonceZero) {
  SessionRequestPacket r;
  r.vehicle_id = kVehicle;
  r.nonce = 0x12345678;
  EXPECT_EQ(enc(r), kGoldenSessionRequest);
  SessionGrantPacket g;
  g.link = {kVehicle, kSession, 42, {}};
  for (int i = 0; i < kMacBytes; ++i) g.link.tag.bytes[i] = static_cast<std::uint8_t>(0xE0 + i);
  g.body.nonce = 0x12345678;
  g.body.spent = ~(std::uint64_t{1} << 2);
  EXPECT_EQ(enc(g), kGoldenSessionGrant);
  SessionGrantPacket back;
  ASSERT_EQ(dec(kGoldenSessionGrant, back), PacketError::kOk);
  EXPECT_EQ(back.link.session, kSession);
  EXPECT_EQ(back.link.sequence, 42u);
  EXPECT_EQ(back.body.spent, g.body.spent);
  EXPECT_EQ(back.mac.length, kSessionGrantBytes - kMacBytes);
  // Nonce 0 is what an unset field holds: neither side writes or takes it.
  r.nonce = 0;
  EXPECT_TRUE(enc(r).empty());
  g.body.nonce = 0;
  EXPECT_TRUE(enc(g).empty());
  Bytes b = kGoldenSessionRequest;
  std::fill(b.begin() + 4, b.end(), 0);
  EXPECT_EQ(dec(b, r), PacketError::kOutOfRange);
  b = kGoldenSessionGrant;
  std::fill(b.begin() + 12, b.begin() + 16, 0);
  EXPECT_EQ(dec(b, back), PacketError::kOutOfRange);
}

TEST(RadioPackets, GoldenTelemetry) {
  EncodeReport r;
  EXPECT_EQ(enc(typical_telemetry(), &r), kGoldenTelemetry);
  EXPECT_EQ(r.saturated, 0);
  EXPECT_EQ(r.not_finite, 0);
  TelemetryPacket p;
  ASSERT_EQ(dec(kGoldenTelemetry, p), PacketError::kOk);
  EXPECT_EQ(p.vehicle_id, kVehicle);
  EXPECT_EQ(p.control_step, 123456u);
  EXPECT_EQ(p.mode, FlightMode::kTracking);
  EXPECT_EQ(p.qp_iterations, 3);
  EXPECT_FLOAT_EQ(p.position_m[0], Real(1.234));
  EXPECT_FLOAT_EQ(p.velocity_m_s[1], Real(-0.25));
  EXPECT_FLOAT_EQ(p.reference_m[2], Real(1.0));
  EXPECT_FLOAT_EQ(p.disturbance_m_s2[1], Real(-0.2));
  EXPECT_FLOAT_EQ(p.yaw_rad, Real(0.5));
}

TEST(RadioPackets, GoldenStatus) {
  EXPECT_EQ(enc(typical_status()), kGoldenStatus);
  StatusPacket p;
  ASSERT_EQ(dec(kGoldenStatus, p), PacketError::kOk);
  EXPECT_EQ(p.control_steps, 100000u);
  EXPECT_EQ(p.mode, FlightMode::kHold);
  EXPECT_EQ(p.health, 0x9u);
  EXPECT_FALSE(p.failsafe);
  EXPECT_TRUE(p.trajectory_completed);
  EXPECT_EQ(p.trajectory_handle, 0xBEEF);
  EXPECT_EQ(p.trajectory_started_step, 99000u);
  EXPECT_FLOAT_EQ(p.limits.period_s, Real(0.0114));
  EXPECT_STREQ(p.vehicle_type, "tricopter-2015");
}

TEST(RadioPackets, GoldenCommand) {
  EXPECT_EQ(enc(typical_command()), kGoldenCommand);
  CommandPacket p;
  ASSERT_EQ(dec(kGoldenCommand, p), PacketError::kOk);
  EXPECT_EQ(p.link.vehicle_id, kVehicle);
  EXPECT_EQ(p.link.session, kSession);
  EXPECT_EQ(p.link.sequence, 42u);
  EXPECT_EQ(p.body.kind, RadioCommandKind::kTakeoff);
  EXPECT_FLOAT_EQ(p.body.altitude_m, Real(1.5));
  EXPECT_TRUE(tags_equal(p.link.tag, tag_from(0xA0)));
  ASSERT_EQ(p.mac.length, kGoldenCommand.size() - kMacBytes);
  EXPECT_EQ(Bytes(p.mac.bytes, p.mac.bytes + p.mac.length),
            Bytes(kGoldenCommand.begin(), kGoldenCommand.end() - kMacBytes));
}

TEST(RadioPackets, GoldenAck) {
  EXPECT_EQ(enc(typical_ack()), kGoldenAck);
  CommandAckPacket p;
  ASSERT_EQ(dec(kGoldenAck, p), PacketError::kOk);
  EXPECT_TRUE(p.body.accepted);
  EXPECT_EQ(p.body.mode_after, FlightMode::kTakeoff);
  EXPECT_EQ(p.body.reason, AckReason::kOk);
  EXPECT_EQ(p.body.start_step, 0u);
  EXPECT_TRUE(p.body.has_answer_step);
  EXPECT_EQ(p.body.answer_step, 0x1234u);
  EXPECT_STREQ(p.body.text, "ok");
  EXPECT_TRUE(tags_equal(p.link.tag, tag_from(0xB0)));
}

TEST(RadioPackets, GoldenTrajectoryChunks) {
  EXPECT_EQ(enc(typical_chunk()), kGoldenChunk);
  EXPECT_EQ(enc(start_chunk()), kGoldenStartChunk);
  TrajectoryChunkPacket p;
  ASSERT_EQ(dec(kGoldenChunk, p), PacketError::kOk);
  EXPECT_EQ(p.body.plan_handle, 0x1234);
  EXPECT_EQ(p.body.chunk_count, 2);
  ASSERT_EQ(p.body.point_count, 3);
  EXPECT_FLOAT_EQ(p.body.points[1].t_s, Real(0.5));
  EXPECT_FLOAT_EQ(p.body.points[2].t_s, Real(1.0));
  EXPECT_FLOAT_EQ(p.body.points[2].position_m[2], Real(1.2));
  EXPECT_FLOAT_EQ(p.body.points[2].yaw_rad, Real(0.1));
  ASSERT_EQ(dec(kGoldenStartChunk, p), PacketError::kOk);
  EXPECT_EQ(p.body.start_step, 200000u);
  EXPECT_EQ(p.body.point_count, 0);
}

}  // namespace
}  // namespace swarm::fw
