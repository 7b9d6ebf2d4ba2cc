// radio_packets: every packet type, and every enum value it carries, round-trips within half a
// quantum.
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace swarm::fw {
namespace {

using namespace packets_test;

TEST(RadioPackets, TelemetryRoundTrip) {
  const TelemetryPacket in = typical_telemetry();
  TelemetryPacket out;
  ASSERT_EQ(dec(enc(in), out), PacketError::kOk);
  EXPECT_EQ(out.vehicle_id, in.vehicle_id);
  EXPECT_EQ(out.control_step, in.control_step);
  EXPECT_EQ(out.mode, in.mode);
  EXPECT_EQ(out.qp_iterations, in.qp_iterations);
  expect_vec_near(out.position_m, in.position_m, kPositionQ);
  expect_vec_near(out.velocity_m_s, in.velocity_m_s, kVelocityQ);
  expect_vec_near(out.reference_m, in.reference_m, kPositionQ);
  expect_vec_near(out.disturbance_m_s2, in.disturbance_m_s2, kDisturbanceQ);
  EXPECT_NEAR(out.yaw_rad, in.yaw_rad, tolerance(kYawQ, in.yaw_rad));
}

TEST(RadioPackets, EveryFailsafeCauseAndActionTravelsInTheStatus) {
  for (int c = 0; c < kFailsafeCauseCount; ++c) {
    for (int a = 0; a <= static_cast<int>(FailsafeAction::kEmergencyLand); ++a) {
      StatusPacket in = typical_status();
      in.failsafe = c != 0;
      in.failsafe_cause = static_cast<FailsafeCause>(c);
      in.failsafe_action = static_cast<FailsafeAction>(a);
      StatusPacket out;
      ASSERT_EQ(dec(enc(in), out), PacketError::kOk) << c << " " << a;
      EXPECT_EQ(out.failsafe_cause, in.failsafe_cause);
      EXPECT_EQ(out.failsafe_action, in.failsafe_action);
      EXPECT_EQ(out.trajectory_completed, in.trajectory_completed);
    }
  }
  StatusPacket bad = typical_status();
  bad.failsafe_cause = static_cast<FailsafeCause>(kFailsafeCauseCount);
  std::uint8_t buf[kMaxStatusBytes];
  EXPECT_EQ(encode(bad, buf, sizeof buf), 0u);
}

TEST(RadioPackets, StatusRoundTrip) {
  const StatusPacket in = typical_status();
  StatusPacket out;
  ASSERT_EQ(dec(enc(in), out), PacketError::kOk);
  EXPECT_EQ(out.vehicle_id, in.vehicle_id);
  EXPECT_EQ(out.control_steps, in.control_steps);
  EXPECT_EQ(out.mode, in.mode);
  EXPECT_EQ(out.health, in.health);
  EXPECT_EQ(out.failsafe, in.failsafe);
  EXPECT_EQ(out.failsafe_cause, in.failsafe_cause);
  EXPECT_EQ(out.failsafe_action, in.failsafe_action);
  EXPECT_EQ(out.samples_accepted, in.samples_accepted);
  EXPECT_EQ(out.samples_rejected, in.samples_rejected);
  EXPECT_EQ(out.commands_executed, in.commands_executed);
  EXPECT_EQ(out.commands_refused, in.commands_refused);
  EXPECT_NEAR(out.limits.speed_m_s, in.limits.speed_m_s, tolerance(kLimitQ, 1));
  EXPECT_NEAR(out.limits.vertical_speed_m_s, in.limits.vertical_speed_m_s, tolerance(kLimitQ, 1));
  EXPECT_NEAR(out.limits.acceleration_m_s2, in.limits.acceleration_m_s2, tolerance(kLimitQ, 2));
  expect_vec_near(out.limits.volume_min_m, in.limits.volume_min_m, kPositionQ);
  expect_vec_near(out.limits.volume_max_m, in.limits.volume_max_m, kPositionQ);
  EXPECT_NEAR(out.limits.period_s, in.limits.period_s, tolerance(kPeriodQ, in.limits.period_s));
  EXPECT_EQ(out.trajectory_handle, in.trajectory_handle);
  EXPECT_EQ(out.trajectory_started_step, in.trajectory_started_step);
  EXPECT_EQ(out.trajectory_completed, in.trajectory_completed);
  EXPECT_STREQ(out.vehicle_type, in.vehicle_type);

  StatusPacket empty_name = in;
  set_text(empty_name.vehicle_type, "");
  ASSERT_EQ(dec(enc(empty_name), out), PacketError::kOk);
  EXPECT_STREQ(out.vehicle_type, "");
  EXPECT_EQ(enc(empty_name).size(), kStatusFixedBytes);
}

TEST(RadioPackets, CommandRoundTripEveryKind) {
  for (int k = 0; k < kRadioCommandKindCount; ++k) {
    CommandPacket in = typical_command();
    in.body.kind = static_cast<RadioCommandKind>(k);
    CommandPacket out;
    ASSERT_EQ(dec(enc(in), out), PacketError::kOk) << k;
    EXPECT_EQ(out.body.kind, in.body.kind);
    EXPECT_NEAR(out.body.altitude_m, in.body.altitude_m, tolerance(kAltitudeQ, 1.5));
  }
}

TEST(RadioPackets, AckRoundTripEveryReasonAndMode) {
  for (int reason = 0; reason < kAckReasonCount; ++reason) {
    for (int mode = 0; mode < kFlightModeCount; ++mode) {
      CommandAckPacket in = typical_ack();
      in.body.accepted = (reason + mode) % 2 == 0;
      in.body.reason = static_cast<AckReason>(reason);
      in.body.mode_after = static_cast<FlightMode>(mode);
      in.body.start_step = 0xFEDCBA98u;
      in.body.answer_step = static_cast<std::uint16_t>(0xFFFF - reason * 97 - mode);
      set_text(in.body.text, "hold refused: vehicle is on the ground; take off first");
      CommandAckPacket out;
      ASSERT_EQ(dec(enc(in), out), PacketError::kOk);
      EXPECT_EQ(out.body.accepted, in.body.accepted);
      EXPECT_EQ(out.body.reason, in.body.reason);
      EXPECT_EQ(out.body.mode_after, in.body.mode_after);
      EXPECT_EQ(out.body.start_step, in.body.start_step);
      EXPECT_EQ(out.body.answer_step, in.body.answer_step);
      EXPECT_STREQ(out.body.text, in.body.text);
    }
    EXPECT_STRNE(to_string(static_cast<AckReason>(reason)), "unknown");
  }
  EXPECT_STREQ(to_string(static_cast<AckReason>(kAckReasonCount)), "unknown");
}

TEST(RadioPackets, ChunkRoundTrip) {
  const TrajectoryChunkPacket in = full_chunk();
  TrajectoryChunkPacket out;
  ASSERT_EQ(dec(enc(in), out), PacketError::kOk);
  EXPECT_EQ(out.body.plan_handle, in.body.plan_handle);
  EXPECT_EQ(out.body.chunk_index, in.body.chunk_index);
  EXPECT_EQ(out.body.chunk_count, in.body.chunk_count);
  EXPECT_EQ(out.body.start_step, in.body.start_step);
  ASSERT_EQ(out.body.point_count, in.body.point_count);
  for (int i = 0; i < in.body.point_count; ++i) {
    EXPECT_NEAR(out.body.points[i].t_s, in.body.points[i].t_s,
                tolerance(kTrajectoryTimeQ, in.body.points[i].t_s));
    expect_vec_near(out.body.points[i].position_m, in.body.points[i].position_m, kPositionQ);
    EXPECT_NEAR(out.body.points[i].yaw_rad, in.body.points[i].yaw_rad,
                tolerance(kYawQ, in.body.points[i].yaw_rad));
  }
  // Load-and-start: points and a start step together.
  TrajectoryChunkPacket both = in;
  both.body.start_step = 77;
  ASSERT_EQ(dec(enc(both), out), PacketError::kOk);
  EXPECT_EQ(out.body.start_step, 77u);
  EXPECT_EQ(out.body.point_count, kTrajectoryPointsPerChunk);
}

}  // namespace
}  // namespace swarm::fw
