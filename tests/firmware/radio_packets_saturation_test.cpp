// radio_packets, vehicle -> bridge: every field saturates just past its range and the encode
// report says so; NaN becomes the documented code; counters and steps wrap or extend as documented.
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace swarm::fw {
namespace {

using namespace packets_test;

// ---- Field extremes: vehicle -> bridge saturates and reports -----------------------------------

struct RealField {
  std::string name;
  std::function<Real&(TelemetryPacket&)> at;
  const Quantiser* q;
};

std::vector<RealField> telemetry_fields() {
  std::vector<RealField> f;
  for (int a = 0; a < kAxes; ++a) {
    const std::string axis = std::to_string(a);
    f.push_back({"position" + axis, [a](TelemetryPacket& p) -> Real& { return p.position_m[a]; },
                 &kPositionQ});
    f.push_back({"velocity" + axis, [a](TelemetryPacket& p) -> Real& { return p.velocity_m_s[a]; },
                 &kVelocityQ});
    f.push_back({"reference" + axis, [a](TelemetryPacket& p) -> Real& { return p.reference_m[a]; },
                 &kPositionQ});
    f.push_back({"disturbance" + axis,
                 [a](TelemetryPacket& p) -> Real& { return p.disturbance_m_s2[a]; },
                 &kDisturbanceQ});
  }
  f.push_back({"yaw", [](TelemetryPacket& p) -> Real& { return p.yaw_rad; }, &kYawQ});
  return f;
}

TEST(RadioPackets, TelemetryEveryFieldAtAndBeyondItsRange) {
  for (const RealField& field : telemetry_fields()) {
    SCOPED_TRACE(field.name);
    const Quantiser& q = *field.q;
    struct Case {
      Real value;
      Real expected;
      int saturated;
    };
    const Case cases[] = {
        {max_value(q), max_value(q), 0},
        {min_value(q), min_value(q), 0},
        {max_value(q) + quantum(q), max_value(q), 1},
        {min_value(q) - quantum(q), min_value(q), 1},
        {kInf, max_value(q), 1},
        {-kInf, min_value(q), 1},
    };
    for (const Case& c : cases) {
      TelemetryPacket p = typical_telemetry();
      field.at(p) = c.value;
      EncodeReport r;
      const Bytes b = enc(p, &r);
      ASSERT_EQ(b.size(), kTelemetryBytes);
      EXPECT_EQ(r.saturated, c.saturated) << c.value;
      EXPECT_EQ(r.not_finite, 0);
      TelemetryPacket out;
      ASSERT_EQ(dec(b, out), PacketError::kOk);
      EXPECT_FLOAT_EQ(field.at(out), c.expected) << c.value;
    }
    TelemetryPacket p = typical_telemetry();
    field.at(p) = kNaN;
    EncodeReport r;
    const Bytes b = enc(p, &r);
    EXPECT_EQ(r.not_finite, 1);
    EXPECT_EQ(r.saturated, 0);
    TelemetryPacket out;
    ASSERT_EQ(dec(b, out), PacketError::kOk);
    EXPECT_TRUE(std::isnan(field.at(out)));
  }
}

TEST(RadioPackets, TelemetryNaNIsTheMostNegativeCode) {
  TelemetryPacket p = typical_telemetry();
  p.position_m[0] = kNaN;
  p.disturbance_m_s2[2] = kNaN;
  p.yaw_rad = kNaN;
  EncodeReport r;
  const Bytes b = enc(p, &r);
  EXPECT_EQ(r.not_finite, 3);
  EXPECT_EQ(b[9], 0x00);
  EXPECT_EQ(b[10], 0x80);  // i16 -32768
  EXPECT_EQ(b[29], 0x80);  // i8 -128
  EXPECT_EQ(b[30], 0x00);
  EXPECT_EQ(b[31], 0x80);
}

TEST(RadioPackets, TelemetryCountersAndStepWrap) {
  TelemetryPacket p = typical_telemetry();
  p.qp_iterations = kMaxTelemetryQpIterations;
  EncodeReport r;
  TelemetryPacket out;
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 0);
  EXPECT_EQ(out.qp_iterations, 255);
  p.qp_iterations = 256;
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_EQ(out.qp_iterations, 255);

  // The step travels mod 2^28, next to every mode; the wrap is the protocol, not a saturation.
  for (int mode = 0; mode < kFlightModeCount; ++mode) {
    p = typical_telemetry();
    p.mode = static_cast<FlightMode>(mode);
    p.control_step = 0xFFFFFFFFu;
    ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
    EXPECT_EQ(r.saturated, 0);
    EXPECT_EQ(out.mode, p.mode);
    EXPECT_EQ(out.control_step, kTelemetryStepMask);
    EXPECT_EQ(extend_telemetry_step(out.control_step, 0xFFFFFF00u), 0xFFFFFFFFu);
  }
}

TEST(RadioPackets, ExtendTelemetryStep) {
  EXPECT_EQ(extend_telemetry_step(5, 5), 5u);
  EXPECT_EQ(extend_telemetry_step(3, 5), 3u);                           // a little behind
  EXPECT_EQ(extend_telemetry_step(1, (1u << 28) - 1), (1u << 28) + 1);  // across a 28-bit wrap
  EXPECT_EQ(extend_telemetry_step(kTelemetryStepMask, (1u << 28) + 2), (1u << 28) - 1);
  EXPECT_EQ(extend_telemetry_step(0x0000010u, 0xFFFFFFF0u), 0x00000010u);  // across the u32 wrap
  std::mt19937 rng(99);
  for (int i = 0; i < 10000; ++i) {
    const std::uint32_t truth = static_cast<std::uint32_t>(rng());
    const std::int32_t offset = static_cast<std::int32_t>(rng() % (1u << 27)) - (1 << 26);
    const std::uint32_t near = truth + static_cast<std::uint32_t>(offset);
    ASSERT_EQ(extend_telemetry_step(truth & kTelemetryStepMask, near), truth);
  }
}

TEST(RadioPackets, AnAckWithoutAnAnswerStepHasItZero) {
  CommandAckPacket p = typical_ack();
  p.body.has_answer_step = false;  // what the radio layer answers itself
  CommandAckPacket out;
  Bytes b = enc(p);
  ASSERT_EQ(dec(b, out), PacketError::kOk);
  EXPECT_FALSE(out.body.has_answer_step);
  EXPECT_EQ(out.body.answer_step, 0u);
  EXPECT_EQ(b[12], 0x01);
  EXPECT_EQ(b[19], 0x00);
  b[19] = 0x01;  // a step without its flag has two encodings: refused
  EXPECT_EQ(dec(b, out), PacketError::kOutOfRange);
}

TEST(RadioPackets, ExtendAnAcksSixteenBitStep) {
  EXPECT_EQ(extend_step(0x1234, 16, 0x00051230u), 0x00051234u);
  EXPECT_EQ(extend_step(0xFFF0, 16, 0x00060010u), 0x0005FFF0u);  // a little behind, across a wrap
  EXPECT_EQ(extend_step(0x0010, 16, 0x0005FFF0u), 0x00060010u);  // a little ahead, across a wrap
  std::mt19937 rng(7);
  for (int i = 0; i < 10000; ++i) {
    const std::uint32_t truth = static_cast<std::uint32_t>(rng());
    const std::int32_t offset = static_cast<std::int32_t>(rng() % (1u << 15)) - (1 << 14);
    ASSERT_EQ(extend_step(truth & 0xFFFFu, 16, truth + static_cast<std::uint32_t>(offset)), truth);
  }
  // Near step 0 a step a little behind wraps below 0: the caller sees a step far in the future.
  EXPECT_EQ(extend_step(0xFFF0, 16, 5), 0xFFFFFFF0u);
}

TEST(RadioPackets, StatusEveryFieldAtAndBeyondItsRange) {
  struct Field {
    std::string name;
    std::function<Real&(StatusPacket&)> at;
    const Quantiser* q;
  };
  std::vector<Field> fields = {
      {"speed", [](StatusPacket& p) -> Real& { return p.limits.speed_m_s; }, &kLimitQ},
      {"vertical", [](StatusPacket& p) -> Real& { return p.limits.vertical_speed_m_s; }, &kLimitQ},
      {"accel", [](StatusPacket& p) -> Real& { return p.limits.acceleration_m_s2; }, &kLimitQ},
      {"period", [](StatusPacket& p) -> Real& { return p.limits.period_s; }, &kPeriodQ},
  };
  for (int a = 0; a < kAxes; ++a) {
    fields.push_back({"min" + std::to_string(a),
                      [a](StatusPacket& p) -> Real& { return p.limits.volume_min_m[a]; },
                      &kPositionQ});
    fields.push_back({"max" + std::to_string(a),
                      [a](StatusPacket& p) -> Real& { return p.limits.volume_max_m[a]; },
                      &kPositionQ});
  }
  for (const Field& field : fields) {
    SCOPED_TRACE(field.name);
    const Quantiser& q = *field.q;
    const Real values[] = {max_value(q), min_value(q), max_value(q) + quantum(q),
                           min_value(q) - quantum(q)};
    const Real expected[] = {max_value(q), min_value(q), max_value(q), min_value(q)};
    for (int i = 0; i < 4; ++i) {
      StatusPacket p = typical_status();
      field.at(p) = values[i];
      EncodeReport r;
      StatusPacket out;
      ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
      EXPECT_EQ(r.saturated, i < 2 ? 0 : 1) << values[i];
      EXPECT_FLOAT_EQ(field.at(out), expected[i]);
    }
    StatusPacket p = typical_status();
    field.at(p) = kNaN;
    EncodeReport r;
    StatusPacket out;
    ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
    EXPECT_EQ(r.not_finite, 1);
    EXPECT_TRUE(std::isnan(field.at(out)));
  }
}

TEST(RadioPackets, StatusCountersHealthAndNameSaturate) {
  StatusPacket p = typical_status();
  p.commands_executed = 65535;
  p.commands_refused = 65535;
  p.health = 0xFFFF;
  p.samples_accepted = 0xFFFFFFFFu;
  p.samples_rejected = 0xFFFFFFFFu;
  p.control_steps = 0xFFFFFFFFu;
  p.trajectory_started_step = 0xFFFFFFFFu;
  EncodeReport r;
  StatusPacket out;
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 0);
  EXPECT_EQ(out.commands_executed, 65535u);
  EXPECT_EQ(out.health, 0xFFFFu);
  EXPECT_EQ(out.samples_accepted, 0xFFFFFFFFu);
  EXPECT_EQ(out.control_steps, 0xFFFFFFFFu);

  p.commands_executed = 65536;
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_EQ(out.commands_executed, 65535u);
  p.commands_refused = 1000000;
  p.health = 0x10009;  // a bit that cannot travel
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 3);
  EXPECT_EQ(out.commands_refused, 65535u);
  EXPECT_EQ(out.health, 0x9u);

  p = typical_status();
  set_text(p.vehicle_type, std::string(kMaxVehicleTypeChars, 'x'));
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 0);
  EXPECT_EQ(std::string(out.vehicle_type), std::string(kMaxVehicleTypeChars, 'x'));
  // All kMaxVehicleTypeChars + 1 elements filled, no NUL: truncated, counted once.
  std::memset(p.vehicle_type, 'y', sizeof p.vehicle_type);
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_EQ(std::string(out.vehicle_type), std::string(kMaxVehicleTypeChars, 'y'));
  set_text(p.vehicle_type, "tri\ncopter\x7f");
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_STREQ(out.vehicle_type, "tri?copter?");
}

TEST(RadioPackets, AckTextSaturates) {
  CommandAckPacket p = typical_ack();
  set_text(p.body.text, std::string(kMaxAckTextChars + 10, 'r'));
  EncodeReport r;
  CommandAckPacket out;
  const Bytes b = enc(p, &r);
  EXPECT_EQ(b.size(), kMaxAckBytes);
  EXPECT_EQ(r.saturated, 1);
  ASSERT_EQ(dec(b, out), PacketError::kOk);
  EXPECT_EQ(std::string(out.body.text), std::string(kMaxAckTextChars, 'r'));
  set_text(p.body.text, "bad\tbyte");
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_STREQ(out.body.text, "bad?byte");
}

}  // namespace
}  // namespace swarm::fw
