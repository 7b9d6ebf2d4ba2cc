// What a vehicle reports over the radio, unreliably: telemetry (superseded by the next) and
// status (the radio's heartbeat, with the vehicle's limits and plan).
#include "radio_packets_codec.hpp"

namespace swarm::fw {

using namespace packet_codec;

// ---- Telemetry ---------------------------------------------------------------------------------

std::uint32_t extend_step(std::uint32_t low, int bits, std::uint32_t near_step) {
  const std::uint32_t mask = bits >= 32 ? 0xFFFFFFFFu : (1u << bits) - 1u;
  const std::uint32_t half = (mask >> 1) + 1u;
  // How far forward low is from near_step, modulo 2^bits; more than half way round means behind.
  const std::uint32_t ahead = (low - near_step) & mask;
  return ahead < half ? near_step + ahead : near_step + ahead - mask - 1u;
}

std::size_t encode(const TelemetryPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  EncodeReport r;
  finish_report(r, report);
  if (p.vehicle_id == 0 || !valid_mode(p.mode)) return 0;
  std::uint8_t scratch[kTelemetryBytes];
  Writer w{scratch};
  write_header(w, RadioPacketType::kTelemetry, p.vehicle_id);
  w.u32((p.control_step & kTelemetryStepMask) |
        (static_cast<std::uint32_t>(p.mode) << kTelemetryStepBits));
  w.u8(static_cast<std::uint8_t>(saturate(p.qp_iterations, kMaxTelemetryQpIterations, r)));
  vec3(w, kPositionQ, p.position_m, r);
  vec3(w, kVelocityQ, p.velocity_m_s, r);
  vec3(w, kPositionQ, p.reference_m, r);
  for (int a = 0; a < kAxes; ++a) w.i8(quantise(kDisturbanceQ, p.disturbance_m_s2[a], &r));
  w.i16(quantise(kYawQ, p.yaw_rad, &r));
  finish_report(r, report);
  return emit(scratch, w.pos, out, capacity);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, TelemetryPacket& out) {
  PacketError e = check_header(bytes, length, RadioPacketType::kTelemetry);
  if (e == PacketError::kOk) e = check_exact(length, kTelemetryBytes);
  if (e != PacketError::kOk) return e;
  Reader r{bytes, 2};
  TelemetryPacket p;
  p.vehicle_id = r.u16();
  const std::uint32_t word = r.u32();
  const std::uint32_t mode = word >> kTelemetryStepBits;
  if (p.vehicle_id == 0 || !valid_mode_code(mode)) return PacketError::kOutOfRange;
  p.control_step = word & kTelemetryStepMask;
  p.mode = static_cast<FlightMode>(mode);
  p.qp_iterations = r.u8();
  // Every i16 and i8 is a valid code or the NaN code, so nothing below can be out of range.
  for (int a = 0; a < kAxes; ++a) p.position_m[a] = dequantise(kPositionQ, r.i16());
  for (int a = 0; a < kAxes; ++a) p.velocity_m_s[a] = dequantise(kVelocityQ, r.i16());
  for (int a = 0; a < kAxes; ++a) p.reference_m[a] = dequantise(kPositionQ, r.i16());
  for (int a = 0; a < kAxes; ++a) p.disturbance_m_s2[a] = dequantise(kDisturbanceQ, r.i8());
  p.yaw_rad = dequantise(kYawQ, r.i16());
  out = p;
  return PacketError::kOk;
}

// ---- Status ------------------------------------------------------------------------------------

std::size_t encode(const StatusPacket& p, std::uint8_t* out, std::size_t capacity,
                   EncodeReport* report) {
  EncodeReport r;
  finish_report(r, report);
  if (p.vehicle_id == 0 || !valid_mode(p.mode)) return 0;
  const auto cause = static_cast<std::uint8_t>(p.failsafe_cause);
  const auto action = static_cast<std::uint8_t>(p.failsafe_action);
  if (cause >= kFailsafeCauseCount ||
      action > static_cast<std::uint8_t>(FailsafeAction::kEmergencyLand))
    return 0;
  std::uint8_t scratch[kMaxStatusBytes];
  Writer w{scratch};
  write_header(w, RadioPacketType::kStatus, p.vehicle_id);
  w.u32(p.control_steps);
  w.u8(static_cast<std::uint8_t>(p.mode));
  w.u8(static_cast<std::uint8_t>((p.failsafe ? kStatusFlagFailsafe : 0u) |
                                 (p.trajectory_completed ? kStatusFlagTrajectoryCompleted : 0u) |
                                 (cause << kStatusCauseShift) | (action << kStatusActionShift)));
  if (p.health > 0xFFFFu) ++r.saturated;
  w.u16(static_cast<std::uint16_t>(p.health & 0xFFFFu));
  w.u32(p.samples_accepted);
  w.u32(p.samples_rejected);
  w.u16(static_cast<std::uint16_t>(saturate(p.commands_executed, 0xFFFFu, r)));
  w.u16(static_cast<std::uint16_t>(saturate(p.commands_refused, 0xFFFFu, r)));
  w.u16(static_cast<std::uint16_t>(quantise(kLimitQ, p.limits.speed_m_s, &r)));
  w.u16(static_cast<std::uint16_t>(quantise(kLimitQ, p.limits.vertical_speed_m_s, &r)));
  w.u16(static_cast<std::uint16_t>(quantise(kLimitQ, p.limits.acceleration_m_s2, &r)));
  vec3(w, kPositionQ, p.limits.volume_min_m, r);
  vec3(w, kPositionQ, p.limits.volume_max_m, r);
  w.u16(static_cast<std::uint16_t>(quantise(kPeriodQ, p.limits.period_s, &r)));
  w.u16(p.trajectory_handle);
  w.u32(p.trajectory_started_step);
  write_text(w, p.vehicle_type, kMaxVehicleTypeChars, r);
  finish_report(r, report);
  return emit(scratch, w.pos, out, capacity);
}

PacketError decode(const std::uint8_t* bytes, std::size_t length, StatusPacket& out) {
  PacketError e = check_header(bytes, length, RadioPacketType::kStatus);
  if (e != PacketError::kOk) return e;
  std::size_t n = 0;
  e = check_text_tail(bytes, length, kStatusFixedBytes, kMaxVehicleTypeChars, n);
  if (e != PacketError::kOk) return e;
  Reader r{bytes, 2};
  StatusPacket p;
  p.vehicle_id = r.u16();
  p.control_steps = r.u32();
  const std::uint8_t mode = r.u8();
  const std::uint8_t flags = r.u8();
  const std::uint8_t cause = (flags >> kStatusCauseShift) & 7u;
  const std::uint8_t action = static_cast<std::uint8_t>(flags >> kStatusActionShift);
  if (p.vehicle_id == 0 || !valid_mode_code(mode) || cause >= kFailsafeCauseCount ||
      action > static_cast<std::uint8_t>(FailsafeAction::kEmergencyLand)) {
    return PacketError::kOutOfRange;
  }
  p.failsafe_cause = static_cast<FailsafeCause>(cause);
  p.failsafe_action = static_cast<FailsafeAction>(action);
  p.mode = static_cast<FlightMode>(mode);
  p.failsafe = (flags & kStatusFlagFailsafe) != 0;
  p.trajectory_completed = (flags & kStatusFlagTrajectoryCompleted) != 0;
  p.health = r.u16();
  p.samples_accepted = r.u32();
  p.samples_rejected = r.u32();
  p.commands_executed = r.u16();
  p.commands_refused = r.u16();
  // Every u16 is a valid limit code or the NaN code, every i16 a position code or NaN.
  p.limits.speed_m_s = dequantise(kLimitQ, r.u16());
  p.limits.vertical_speed_m_s = dequantise(kLimitQ, r.u16());
  p.limits.acceleration_m_s2 = dequantise(kLimitQ, r.u16());
  for (int a = 0; a < kAxes; ++a) p.limits.volume_min_m[a] = dequantise(kPositionQ, r.i16());
  for (int a = 0; a < kAxes; ++a) p.limits.volume_max_m[a] = dequantise(kPositionQ, r.i16());
  p.limits.period_s = dequantise(kPeriodQ, r.u16());
  p.trajectory_handle = r.u16();
  p.trajectory_started_step = r.u32();
  if (!read_text(r, n, p.vehicle_type)) return PacketError::kOutOfRange;
  out = p;
  return PacketError::kOk;
}
}  // namespace swarm::fw
