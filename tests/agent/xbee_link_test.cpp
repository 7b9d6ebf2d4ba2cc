// The vehicle side of the radio link on a pseudo-terminal: plans arrive in chunks, side by side,
// by handle; a start names a plan loaded here, or comes inside the chunks (load and start).
#include "swarm/agent/xbee_link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#include "swarm/idl/serial_port.hpp"

namespace swarm::agent {
namespace {

constexpr double kPeriod = 0.0114;

class XbeeLinkTest : public ::testing::Test {
 protected:
  XbeeLinkTest()
      : radios_(idl::load_radios(std::string(SWARM_SOURCE_DIR) + "/configs/radios.yaml")),
        link_(pty_.path(), 115200, fw::XbeeApiMode::kEscaped, *radios_.find(1), RadioBudget{}, kPeriod, 0) {
    std::memcpy(key_.bytes, radios_.find(1)->key.data(), sizeof key_.bytes);
  }

  // A chunk of plan `handle` from the coordinator, as the bridge sends it.
  void chunk(std::uint16_t handle, std::uint16_t index, std::uint16_t count, float x, std::uint32_t start_step = 0,
             int points = 2) {
    fw::TrajectoryChunkBody b;
    b.plan_handle = handle;
    b.chunk_index = index;
    b.chunk_count = count;
    b.start_step = start_step;
    b.point_count = static_cast<std::uint8_t>(points);
    for (int i = 0; i < points; ++i) {
      b.points[i].t_s = static_cast<float>(index * points + i);
      b.points[i].position_m[0] = x;
      b.points[i].position_m[2] = 1;
    }
    std::uint8_t body[fw::kMaxReliableBodyBytes];
    const std::size_t bn = fw::encode_body(b, body, sizeof body);
    ASSERT_GT(bn, 0u);
    send(fw::RadioPacketType::kTrajectoryChunk, body, bn);
  }

  void send(fw::RadioPacketType type, const std::uint8_t* body, std::size_t n) {
    const std::uint32_t seq = ++sequence_;
    fw::XbeeReceivePacket rx;
    rx.source64 = radios_.coordinator;
    rx.rf_length = fw::encode_reliable(type, {1, kSession, seq, {}}, body, n, rx.rf_data, sizeof rx.rf_data);
    const fw::MacSpan span = fw::mac_span(rx.rf_data, rx.rf_length);
    fw::write_tag(rx.rf_data, rx.rf_length,
                  fw::compute_tag(key_, fw::MacDomain::kCommand, 1, kSession, seq, span.data, span.length));
    std::uint8_t data[fw::kXbeeMaxFrameData], wire[fw::kXbeeMaxEncodedFrame];
    const std::size_t dn = fw::xbee_build(rx, data, sizeof data);
    const std::size_t wn = fw::xbee_encode(fw::XbeeApiMode::kEscaped, data, dn, wire, sizeof wire);
    pty_.write(wire, wn);
    link_.poll();
  }

  // The last ack the vehicle sent.
  std::optional<fw::CommandAckPacket> last_ack() {
    std::uint8_t buf[4096];
    std::optional<fw::CommandAckPacket> last;
    for (std::size_t n; (n = pty_.read(buf, sizeof buf)) > 0;) {
      for (std::size_t i = 0; i < n; ++i) {
        if (decoder_.push(buf[i]) != fw::XbeePush::kFrame) continue;
        fw::XbeeTransmitRequest tx;
        fw::CommandAckPacket ack;
        if (fw::xbee_parse(decoder_.frame_data(), decoder_.frame_length(), tx) == fw::XbeeParseError::kOk &&
            fw::decode(tx.rf_data, tx.rf_length, ack) == fw::PacketError::kOk) {
          last = ack;
        }
      }
    }
    return last;
  }

  static constexpr std::uint32_t kSession = 77;
  idl::Pty pty_;
  idl::RadiosConfig radios_;
  XbeeLink link_;
  fw::MacKey key_;
  std::uint32_t sequence_ = 0;
  fw::XbeeDecoder decoder_{fw::XbeeApiMode::kEscaped};
};

TEST_F(XbeeLinkTest, PlansAreAssembledSideBySide) {
  chunk(100, 0, 2, 1.0f);  // plan 100, first half
  chunk(200, 0, 2, 2.0f);  // plan 200 arrives meanwhile
  chunk(200, 1, 2, 2.0f);
  msg::Trajectory t;
  ASSERT_TRUE(link_.take_trajectory(t));
  EXPECT_EQ(t.issuer(), 200u);
  EXPECT_EQ(t.points().size(), 4u);
  EXPECT_EQ(t.start_stamp_ns(), 0u);
  EXPECT_FALSE(link_.take_trajectory(t));
  chunk(100, 1, 2, 1.0f);  // plan 100 was not lost
  ASSERT_TRUE(link_.take_trajectory(t));
  EXPECT_EQ(t.issuer(), 100u);
  ASSERT_EQ(t.points().size(), 4u);
  EXPECT_FLOAT_EQ(t.points()[3].position_m().x(), 1.0f);
}

TEST_F(XbeeLinkTest, AStartNamesAnyPlanLoadedHereAndAnUnknownOneIsSaidSo) {
  chunk(100, 0, 1, 1.0f);
  chunk(200, 0, 1, 2.0f);
  msg::Trajectory t;
  while (link_.take_trajectory(t)) {
  }
  chunk(100, 0, 1, 0.0f, 500, 0);  // a start for the earlier plan
  ASSERT_TRUE(link_.take_trajectory(t));
  EXPECT_EQ(t.issuer(), 100u);
  EXPECT_EQ(t.start_stamp_ns(), static_cast<std::uint64_t>(std::llround(500 * kPeriod * 1e9)));
  ASSERT_EQ(t.points().size(), 2u);
  EXPECT_FLOAT_EQ(t.points()[0].position_m().x(), 1.0f);
  chunk(300, 0, 1, 0.0f, 500, 0);  // never loaded here
  EXPECT_FALSE(link_.take_trajectory(t));
  const auto ack = last_ack();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->body.reason, fw::AckReason::kPlanUnknown);
}

TEST_F(XbeeLinkTest, APlanCanBeLoadedAndStartedAtOnce) {
  chunk(400, 0, 2, 3.0f, 900);
  chunk(400, 1, 2, 3.0f, 900);
  msg::Trajectory t;
  ASSERT_TRUE(link_.take_trajectory(t));
  EXPECT_EQ(t.issuer(), 400u);
  EXPECT_EQ(t.points().size(), 4u);
  EXPECT_EQ(t.start_stamp_ns(), static_cast<std::uint64_t>(std::llround(900 * kPeriod * 1e9)));
}

TEST_F(XbeeLinkTest, EachCompletionIsAnsweredOnItsOwnPacketWithTheVehiclesTime) {
  // The same plan completed twice before the fleet answers (the bridge sent it again): both packets
  // get an answer, each on its own sequence.
  chunk(500, 0, 1, 1.0f);
  const std::uint32_t first = sequence_;
  chunk(500, 0, 1, 1.0f);
  const std::uint32_t second = sequence_;
  msg::Trajectory t;
  ASSERT_TRUE(link_.take_trajectory(t));
  msg::CommandAck a;
  a.vehicle_id(1);
  a.issuer(t.issuer());
  a.sequence_number(t.sequence_number());
  a.accepted(true);
  a.mode_after(msg::MODE_HOLD);
  a.reason("loaded");
  a.answer_stamp_ns(static_cast<std::uint64_t>(std::llround(70000 * kPeriod * 1e9)));  // step 70000
  last_ack();
  link_.send_ack(a);
  auto ack = last_ack();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->link.sequence, first);
  EXPECT_EQ(ack->body.reason, fw::AckReason::kPlanLoaded);
  EXPECT_TRUE(ack->body.has_answer_step);
  EXPECT_EQ(ack->body.answer_step, 70000u & 0xFFFFu);
  link_.send_ack(a);
  ack = last_ack();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->link.sequence, second);
  // A third answer has no packet waiting for it: nothing is sent (nor kept in another's place).
  link_.send_ack(a);
  EXPECT_FALSE(last_ack());
  // What the radio layer answers itself carries no step.
  chunk(600, 0, 1, 0.0f, 500, 0);
  ack = last_ack();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->body.reason, fw::AckReason::kPlanUnknown);
  EXPECT_FALSE(ack->body.has_answer_step);
}

TEST_F(XbeeLinkTest, AnAuthenticPacketOfAnotherKindIsAnsweredMalformed) {
  const std::uint8_t body[fw::kAckBodyFixedBytes] = {};
  send(fw::RadioPacketType::kCommandAck, body, sizeof body);
  const auto ack = last_ack();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->link.sequence, sequence_);
  EXPECT_EQ(ack->body.reason, fw::AckReason::kMalformed);
  // Its resend gets the same answer, not silence.
  --sequence_;
  send(fw::RadioPacketType::kCommandAck, body, sizeof body);
  const auto again = last_ack();
  ASSERT_TRUE(again);
  EXPECT_EQ(again->body.reason, fw::AckReason::kMalformed);
}

}  // namespace
}  // namespace swarm::agent
