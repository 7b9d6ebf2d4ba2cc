#include "swarm/agent/vehicle_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <random>
#include <string>

namespace swarm::agent {

namespace {

msg::Vec3 vec(fw::Real x, fw::Real y, fw::Real z) {
  msg::Vec3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

msg::FlightMode to_msg(fw::FlightMode m) { return static_cast<msg::FlightMode>(m); }

// The flight-mode request a command stands for.
bool request_for(msg::CommandKind k, fw::ModeRequest& out) {
  switch (k) {
    case msg::CMD_ARM: out = fw::ModeRequest::kArm; return true;
    case msg::CMD_DISARM: out = fw::ModeRequest::kDisarm; return true;
    case msg::CMD_TAKEOFF: out = fw::ModeRequest::kTakeoff; return true;
    case msg::CMD_HOLD: out = fw::ModeRequest::kHold; return true;
    case msg::CMD_LAND: out = fw::ModeRequest::kLand; return true;
    case msg::CMD_EMERGENCY_LAND: out = fw::ModeRequest::kEmergencyLand; return true;
  }
  return false;
}

}  // namespace

VehicleNode::VehicleNode(idl::Participant& participant, const PeerWatch& peers,
                         const VehicleConfig& config, const fw::CoreTables& tables,
                         std::uint16_t id, const Vec3& start, std::uint64_t seed)
    : id_(id),
      peers_(peers),
      config_(config),
      sim_(config, tables, start, fw::FlightMode::kDisarmed, seed),
      instance_(std::random_device{}() * 0x100000001ULL ^ std::random_device{}()) {
  const fw::Real here[3] = {fw::Real(start[0]), fw::Real(start[1]), fw::Real(start[2])};
  hold_.fill_constant(here);
  telemetry_ = participant.writer(participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic),
                                  "telemetry_writer");
  status_ = participant.writer(participant.topic<msg::StatusPubSubType>(idl::kStatusTopic),
                               "status_writer");
  ack_ = participant.writer(participant.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic),
                            "command_writer");
  commands_ = participant.reader(participant.topic<msg::CommandPubSubType>(idl::kCommandTopic),
                                 "command_reader");
}

void VehicleNode::execute(const msg::Command& c) {
  if (c.target_id() != 0 && c.target_id() != id_) return;
  // Reliable delivery may repeat a sample after a reconnection: execute each command once.
  if (!executed_.insert({c.issuer(), c.sequence_number()}).second) return;
  msg::CommandAck ack;
  ack.vehicle_id(id_);
  ack.issuer(c.issuer());
  ack.sequence_number(c.sequence_number());
  fw::ModeRequest request{};
  if (peers_.duplicate() && c.kind() != msg::CMD_DISARM) {
    ack.accepted(false);
    ack.reason("vehicle id " + std::to_string(id_) + " is already in use by another vehicle");
  } else if (!request_for(c.kind(), request)) {
    ack.accepted(false);
    ack.reason("unknown command kind");
  } else {
    if (c.kind() == msg::CMD_TAKEOFF) {
      const float altitude = c.altitude_m() > 0 ? c.altitude_m() : config_.core.takeoff_altitude_m;
      sim_.core().set_takeoff_altitude(altitude);
    }
    const fw::ModeTransition t = sim_.core().request(request);
    ack.accepted(t.accepted);
    ack.reason(t.reason);
  }
  ack.accepted() ? ++commands_executed_ : ++commands_refused_;
  ack.mode_after(to_msg(sim_.core().mode()));
  ack_->write(&ack);
}

void VehicleNode::advance_to(double t_s) {
  if (peers_.duplicate() && !duplicate_reported_) {
    duplicate_reported_ = true;
    spdlog::error("vehicle id {} is already in use by another vehicle: refusing to fly", id_);
  }
  msg::Command c;
  while (idl::take_next(commands_, c)) execute(c);
  while (sim_.time_s() + 0.5 * sim_.period_s() < t_s) {
    last_ = &sim_.step(hold_, Environment{});
    ++steps_;
  }
}

void VehicleNode::publish_telemetry() {
  if (!last_) return;
  const fw::CoreOutput& o = *last_;
  msg::Telemetry t;
  t.vehicle_id(id_);
  t.sample_stamp_ns(static_cast<std::uint64_t>(sim_.time_s() * 1e9));
  t.publish_stamp_ns(static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::system_clock::now().time_since_epoch())
          .count()));
  t.mode(to_msg(o.mode));
  const auto state = [&](int i) {
    return vec(o.axis[0].estimate[i], o.axis[1].estimate[i], o.axis[2].estimate[i]);
  };
  t.position_m(state(fw::kPos));
  t.velocity_m_s(state(fw::kVel));
  t.disturbance_m_s2(state(fw::kAccDisturbance));
  t.reference_m(vec(o.axis[0].reference_m, o.axis[1].reference_m, o.axis[2].reference_m));
  t.input(vec(o.input[0], o.input[1], o.input[2]));
  t.yaw_rad(o.yaw_rad);
  std::uint16_t iterations = 0;
  float residual = 0;
  for (const fw::AxisReport& a : o.axis) {
    iterations = std::max(iterations, a.qp.iterations);
    residual = std::max(residual, a.qp.residual);
  }
  t.qp_iterations(iterations);
  t.qp_residual(residual);
  telemetry_->write(&t);
}

void VehicleNode::publish_status(std::uint64_t stamp_ns) {
  msg::Status s;
  s.vehicle_id(id_);
  s.stamp_ns(stamp_ns);
  s.wire_version(msg::kWireVersion);
  s.instance(instance_);
  s.mode(to_msg(sim_.core().mode()));
  s.link(msg::LINK_DDS);
  std::uint32_t accepted = 0, rejected = 0;
  for (int a = 0; a < fw::kAxes; ++a) {
    const fw::KalmanCounters& k = sim_.core().filter(a).counters();
    accepted += k.accepted;
    rejected += k.not_finite + k.out_of_range;
  }
  std::uint32_t health = peers_.duplicate() ? msg::kHealthDuplicateId : 0;
  if (last_) {
    for (const fw::AxisReport& a : last_->axis) {
      if (a.qp.iterations > 0 && !a.qp.converged) health |= msg::kHealthQpNotConverged;
    }
  }
  s.health(health);
  s.failsafe(sim_.core().mode() == fw::FlightMode::kEmergencyLand);
  s.control_steps(steps_);
  s.samples_accepted(accepted);
  s.samples_rejected(rejected);
  s.commands_executed(commands_executed_);
  s.commands_refused(commands_refused_);
  s.vehicle_type(config_.name.substr(0, 32));
  status_->write(&s);
}

}  // namespace swarm::agent
