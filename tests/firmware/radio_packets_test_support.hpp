// Shared by the radio packet tests: golden byte vectors computed from the header's layout tables
// (not by the code under test), a typical packet of every type, and byte-vector encode/decode.
#pragma once

#include "swarm/firmware/radio_packets.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace swarm::fw::packets_test {

using Bytes = std::vector<std::uint8_t>;

inline constexpr std::uint16_t kVehicle = 7;
inline constexpr std::uint32_t kSession = 1700000000u;
inline constexpr Real kNaN = std::numeric_limits<Real>::quiet_NaN();
inline constexpr Real kInf = std::numeric_limits<Real>::infinity();

// ---- Golden vectors (from the layout tables, computed independently) ---------------------------

inline const Bytes kGoldenTelemetry = {
    0x02, 0x01, 0x07, 0x00, 0x40, 0xE2, 0x01, 0x40, 0x03, 0x69, 0x02, 0x1E, 0xFB, 0xC2, 0x01, 0xF4,
    0x01, 0x06, 0xFF, 0x0A, 0x00, 0x71, 0x02, 0x1E, 0xFB, 0xF4, 0x01, 0x04, 0xF8, 0x02, 0xF4, 0x01};
inline const Bytes kGoldenStatus = {
    0x02, 0x02, 0x07, 0x00, 0xA0, 0x86, 0x01, 0x00, 0x03, 0x02, 0x09, 0x00, 0x88,
    0x13, 0x00, 0x00, 0x0C, 0x00, 0x00, 0x00, 0x04, 0x00, 0x01, 0x00, 0xE8, 0x03,
    0xF4, 0x01, 0xD0, 0x07, 0xF0, 0xD8, 0xF0, 0xD8, 0x00, 0x00, 0x10, 0x27, 0x10,
    0x27, 0xC4, 0x09, 0x88, 0x2C, 0xEF, 0xBE, 0xB8, 0x82, 0x01, 0x00, 0x0E, 0x74,
    0x72, 0x69, 0x63, 0x6F, 0x70, 0x74, 0x65, 0x72, 0x2D, 0x32, 0x30, 0x31, 0x35};
inline const Bytes kGoldenCommand = {0x02, 0x03, 0x07, 0x00, 0x00, 0xF1, 0x53, 0x65,
                                     0x2A, 0x00, 0x00, 0x00, 0x02, 0xDC, 0x05, 0xA0,
                                     0xA1, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6, 0xA7};
inline const Bytes kGoldenAck = {0x02, 0x04, 0x07, 0x00, 0x00, 0xF1, 0x53, 0x65, 0x2A, 0x00, 0x00,
                                 0x00, 0x03, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x34, 0x12, 0x02,
                                 0x6F, 0x6B, 0xB0, 0xB1, 0xB2, 0xB3, 0xB4, 0xB5, 0xB6, 0xB7};
inline const Bytes kGoldenChunk = {
    0x02, 0x05, 0x07, 0x00, 0x00, 0xF1, 0x53, 0x65, 0x2B, 0x00, 0x00, 0x00, 0x34, 0x12, 0x00, 0x00,
    0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00, 0xF4,
    0x01, 0x00, 0x00, 0xF4, 0x01, 0x7D, 0x00, 0x00, 0x00, 0xF4, 0x01, 0x00, 0x00, 0xE8, 0x03, 0xFA,
    0x00, 0x32, 0x00, 0x58, 0x02, 0x64, 0x00, 0xC0, 0xC1, 0xC2, 0xC3, 0xC4, 0xC5, 0xC6, 0xC7};
inline const Bytes kGoldenStartChunk = {0x02, 0x05, 0x07, 0x00, 0x00, 0xF1, 0x53, 0x65, 0x2C,
                                        0x00, 0x00, 0x00, 0x34, 0x12, 0x00, 0x00, 0x02, 0x00,
                                        0x40, 0x0D, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                                        0xD0, 0xD1, 0xD2, 0xD3, 0xD4, 0xD5, 0xD6, 0xD7};

// Vehicle 7 asks with nonce 0x12345678; the grant of session 1700000000 up to sequence 42, with
// sequence 40 (bit 2) still in flight.
inline const Bytes kGoldenSessionRequest = {0x02, 0x07, 0x07, 0x00, 0x78, 0x56, 0x34, 0x12};
inline const Bytes kGoldenSessionGrant = {
    0x02, 0x08, 0x07, 0x00, 0x00, 0xF1, 0x53, 0x65, 0x2A, 0x00, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12,
    0xFB, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xE0, 0xE1, 0xE2, 0xE3, 0xE4, 0xE5, 0xE6, 0xE7};

// ---- Helpers -----------------------------------------------------------------------------------

inline void set3(Real v[kAxes], Real x, Real y, Real z) {
  v[0] = x;
  v[1] = y;
  v[2] = z;
}

template <std::size_t N>
void set_text(char (&dst)[N], const std::string& s) {
  std::memset(dst, 0, N);
  std::memcpy(dst, s.data(), s.size() < N ? s.size() : N);
}

inline MacTag tag_from(std::uint8_t first) {
  MacTag t;
  for (int i = 0; i < kMacBytes; ++i) t.bytes[i] = static_cast<std::uint8_t>(first + i);
  return t;
}

inline ReliableFields link(std::uint32_t sequence, std::uint8_t tag_first) {
  ReliableFields l;
  l.vehicle_id = kVehicle;
  l.session = kSession;
  l.sequence = sequence;
  l.tag = tag_from(tag_first);
  return l;
}

inline TelemetryPacket typical_telemetry() {
  TelemetryPacket p;
  p.vehicle_id = kVehicle;
  p.control_step = 123456;
  p.mode = FlightMode::kTracking;
  p.qp_iterations = 3;
  set3(p.position_m, Real(1.234), Real(-2.5), Real(0.9));
  set3(p.velocity_m_s, Real(0.5), Real(-0.25), Real(0.01));
  set3(p.reference_m, Real(1.25), Real(-2.5), Real(1.0));
  set3(p.disturbance_m_s2, Real(0.1), Real(-0.2), Real(0.05));
  p.yaw_rad = Real(0.5);
  return p;
}

inline StatusPacket typical_status() {
  StatusPacket p;
  p.vehicle_id = kVehicle;
  p.control_steps = 100000;
  p.mode = FlightMode::kHold;
  p.health = 0x9;
  p.failsafe = false;
  p.samples_accepted = 5000;
  p.samples_rejected = 12;
  p.commands_executed = 4;
  p.commands_refused = 1;
  p.limits.speed_m_s = 1;
  p.limits.vertical_speed_m_s = Real(0.5);
  p.limits.acceleration_m_s2 = 2;
  set3(p.limits.volume_min_m, -20, -20, 0);
  set3(p.limits.volume_max_m, 20, 20, 5);
  p.limits.period_s = Real(0.0114);
  p.trajectory_handle = 0xBEEF;
  p.trajectory_started_step = 99000;
  p.trajectory_completed = true;
  set_text(p.vehicle_type, "tricopter-2015");
  return p;
}

inline CommandPacket typical_command() {
  CommandPacket p;
  p.link = link(42, 0xA0);
  p.body.kind = RadioCommandKind::kTakeoff;
  p.body.altitude_m = Real(1.5);
  return p;
}

inline CommandAckPacket typical_ack() {
  CommandAckPacket p;
  p.link = link(42, 0xB0);
  p.body.accepted = true;
  p.body.mode_after = FlightMode::kTakeoff;
  p.body.reason = AckReason::kOk;
  p.body.start_step = 0;
  p.body.has_answer_step = true;
  p.body.answer_step = 0x1234;
  set_text(p.body.text, "ok");
  return p;
}

inline TrajectoryChunkPacket typical_chunk() {
  TrajectoryChunkPacket p;
  p.link = link(43, 0xC0);
  p.body.plan_handle = 0x1234;
  p.body.chunk_index = 0;
  p.body.chunk_count = 2;
  p.body.start_step = 0;
  p.body.point_count = 3;
  const Real t[3] = {0, Real(0.5), Real(1.0)};
  const Real pos[3][3] = {{0, 0, 1}, {Real(0.25), 0, 1}, {Real(0.5), Real(0.1), Real(1.2)}};
  const Real yaw[3] = {0, 0, Real(0.1)};
  for (int i = 0; i < 3; ++i) {
    p.body.points[i].t_s = t[i];
    set3(p.body.points[i].position_m, pos[i][0], pos[i][1], pos[i][2]);
    p.body.points[i].yaw_rad = yaw[i];
  }
  return p;
}

// The chunk that carries only the plan's start step: no points.
inline TrajectoryChunkPacket start_chunk() {
  TrajectoryChunkPacket p = typical_chunk();
  p.link = link(44, 0xD0);
  p.body.start_step = 200000;
  p.body.point_count = 0;
  return p;
}

// A chunk of kTrajectoryPointsPerChunk points, the largest packet of its type.
inline TrajectoryChunkPacket full_chunk() {
  TrajectoryChunkPacket p = typical_chunk();
  p.body.point_count = kTrajectoryPointsPerChunk;
  for (int i = 0; i < kTrajectoryPointsPerChunk; ++i) {
    p.body.points[i].t_s = Real(10) + Real(0.25) * Real(i);
    set3(p.body.points[i].position_m, Real(i), Real(-i), Real(1.5));
    p.body.points[i].yaw_rad = Real(0.01) * Real(i);
  }
  return p;
}

template <typename Packet>
Bytes enc(const Packet& p, EncodeReport* report = nullptr) {
  std::uint8_t out[128];
  const std::size_t n = encode(p, out, sizeof out, report);
  return Bytes(out, out + n);
}

template <typename Body>
Bytes enc_body(const Body& b, EncodeReport* report = nullptr) {
  std::uint8_t out[128];
  const std::size_t n = encode_body(b, out, sizeof out, report);
  return Bytes(out, out + n);
}

template <typename Packet>
PacketError dec(const Bytes& b, Packet& out) {
  return decode(b.data(), b.size(), out);
}

// Tolerance of one round trip: half a quantum plus float rounding of the scaled value.
inline Real tolerance(const Quantiser& q, Real value) {
  return Real(0.5) / q.codes_per_unit + std::fabs(value) * Real(4e-7) + Real(1e-9);
}

inline void expect_vec_near(const Real a[kAxes], const Real b[kAxes], const Quantiser& q) {
  for (int i = 0; i < kAxes; ++i) EXPECT_NEAR(a[i], b[i], tolerance(q, b[i])) << "axis " << i;
}

inline Real max_value(const Quantiser& q) {
  return static_cast<Real>(q.max_code) / q.codes_per_unit;
}
inline Real min_value(const Quantiser& q) {
  return static_cast<Real>(q.min_code) / q.codes_per_unit;
}
inline Real quantum(const Quantiser& q) { return Real(1) / q.codes_per_unit; }

struct Golden {
  std::string name;
  Bytes bytes;
};

inline std::vector<Golden> all_packets() {
  StatusPacket long_status = typical_status();
  set_text(long_status.vehicle_type, std::string(kMaxVehicleTypeChars, 'n'));
  CommandAckPacket long_ack = typical_ack();
  set_text(long_ack.body.text, std::string(kMaxAckTextChars, 't'));
  CommandAckPacket empty_ack = typical_ack();
  set_text(empty_ack.body.text, "");
  return {
      {"telemetry", kGoldenTelemetry},
      {"status", kGoldenStatus},
      {"status max", enc(long_status)},
      {"command", kGoldenCommand},
      {"ack", kGoldenAck},
      {"ack max", enc(long_ack)},
      {"ack no text", enc(empty_ack)},
      {"chunk", kGoldenChunk},
      {"chunk max", enc(full_chunk())},
      {"chunk start", kGoldenStartChunk},
      {"session request", kGoldenSessionRequest},
      {"session grant", kGoldenSessionGrant},
  };
}

// Every type that has a packet struct, in type order (a heartbeat has none: radio_endpoint_test).
inline constexpr RadioPacketType kPacketTypes[] = {
    RadioPacketType::kTelemetry,       RadioPacketType::kStatus,
    RadioPacketType::kCommand,         RadioPacketType::kCommandAck,
    RadioPacketType::kTrajectoryChunk, RadioPacketType::kSessionRequest,
    RadioPacketType::kSessionGrant};

template <class Packet, class F>
bool call_with(F& f) {
  Packet p;
  f(p);
  return true;
}

// Calls f with a default packet of `type`, for the checks that hold for every type alike; false,
// without calling it, for a type that has no packet struct.
template <class F>
bool with_packet_of_type(RadioPacketType type, F&& f) {
  switch (type) {
    case RadioPacketType::kTelemetry:
      return call_with<TelemetryPacket>(f);
    case RadioPacketType::kStatus:
      return call_with<StatusPacket>(f);
    case RadioPacketType::kCommand:
      return call_with<CommandPacket>(f);
    case RadioPacketType::kCommandAck:
      return call_with<CommandAckPacket>(f);
    case RadioPacketType::kTrajectoryChunk:
      return call_with<TrajectoryChunkPacket>(f);
    case RadioPacketType::kHeartbeat:
      return false;
    case RadioPacketType::kSessionRequest:
      return call_with<SessionRequestPacket>(f);
    case RadioPacketType::kSessionGrant:
      return call_with<SessionGrantPacket>(f);
  }
  return false;
}

}  // namespace swarm::fw::packets_test
