#include "swarm/agent/fleet.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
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

Fleet::Fleet(FleetLink& link, const VehicleConfig& config, const fw::CoreTables& tables,
             const std::vector<std::uint16_t>& ids, const std::vector<Vec3>& starts, std::uint64_t seed,
             Clock clock)
    : link_(link),
      clock_(clock),
      config_(config),
      instance_(idl::random_instance()) {
  for (std::size_t k = 0; k < ids.size(); ++k) {
    Member m;
    m.id = ids[k];
    // Each vehicle its own noise: the seed and the id together.
    m.sim = std::make_unique<SimVehicle>(config, tables, starts[k], fw::FlightMode::kDisarmed,
                                         seed * 1000003ULL + ids[k]);
    const fw::Real here[3] = {fw::Real(starts[k][0]), fw::Real(starts[k][1]), fw::Real(starts[k][2])};
    m.hold.fill_constant(here);
    m.follower = std::make_unique<TrajectoryFollower>(config);
    members_.push_back(std::move(m));
  }
}

void Fleet::take_trajectory(Member& m, const msg::Trajectory& t) {
  const auto key = std::make_tuple(m.id, t.issuer(), t.sequence_number(), t.start_stamp_ns());
  if (const auto done = trajectory_answers_.find(key); done != trajectory_answers_.end()) {
    link_.send_ack(done->second);  // delivered again: answer again, do nothing again
    return;
  }
  msg::CommandAck ack;
  ack.vehicle_id(m.id);
  ack.issuer(t.issuer());
  ack.sequence_number(t.sequence_number());
  ack.trajectory_start_ns(t.start_stamp_ns());
  TrajectoryFollower& f = *m.follower;
  std::string why;
  if (link_.duplicate(m.id)) {
    why = "vehicle id " + std::to_string(m.id) + " is already in use by another vehicle";
  } else if (f.pending_issuer() != t.issuer() || f.pending_sequence() != t.sequence_number()) {
    // New plan (a start for a plan never loaded here, e.g. after a restart, loads it first).
    std::vector<PlannedPoint> points;
    for (const msg::TrajectoryPoint& p : t.points()) {
      points.push_back({p.t_s(), {p.position_m().x(), p.position_m().y(), p.position_m().z()}, p.yaw_rad()});
    }
    why = f.load(t.issuer(), t.sequence_number(), std::move(points), m.sim->core());
  }
  if (why.empty() && t.start_stamp_ns() != 0) {
    const double start_s = (static_cast<double>(t.start_stamp_ns()) - static_cast<double>(clock_.epoch_ns)) * 1e-9;
    why = f.schedule(t.issuer(), t.sequence_number(), start_s, m.sim->time_s());
  }
  ack.accepted(why.empty());
  ack.reason(why.empty() ? (t.start_stamp_ns() ? "scheduled" : "loaded") : why.substr(0, 96));
  ack.accepted() ? ++m.executed : ++m.refused;
  ack.mode_after(to_msg(m.sim->core().mode()));
  ack.answer_stamp_ns(stamp_ns(m.sim->time_s()));
  link_.send_ack(ack);
  trajectory_answers_[key] = ack;
}

void Fleet::execute(Member& m, const msg::Command& c) {
  // A command repeated (by the ground station, or redelivered) is executed once; the repeat gets
  // the same acknowledgement again.
  const auto key = std::make_tuple(m.id, c.issuer(), c.sequence_number());
  if (const auto done = executed_.find(key); done != executed_.end()) {
    link_.send_ack(done->second);
    return;
  }
  msg::CommandAck ack;
  ack.vehicle_id(m.id);
  ack.issuer(c.issuer());
  ack.sequence_number(c.sequence_number());
  fw::ModeRequest request{};
  if (link_.duplicate(m.id) && c.kind() != msg::CMD_DISARM) {
    ack.accepted(false);
    ack.reason("vehicle id " + std::to_string(m.id) + " is already in use by another vehicle");
  } else if (!request_for(c.kind(), request)) {
    ack.accepted(false);
    ack.reason("unknown command kind");
  } else {
    if (c.kind() == msg::CMD_TAKEOFF) {
      const float altitude = c.altitude_m() > 0 ? c.altitude_m() : config_.core.takeoff_altitude_m;
      m.sim->core().set_takeoff_altitude(altitude);
    }
    // An operator's hold or landing also calls off a plan waiting for its start.
    if (c.kind() == msg::CMD_HOLD || c.kind() == msg::CMD_LAND || c.kind() == msg::CMD_EMERGENCY_LAND) {
      m.follower->cancel();
    }
    const fw::ModeTransition t = m.sim->core().request(request);
    ack.accepted(t.accepted);
    ack.reason(t.reason);
  }
  ack.accepted() ? ++m.executed : ++m.refused;
  ack.mode_after(to_msg(m.sim->core().mode()));
  ack.answer_stamp_ns(stamp_ns(m.sim->time_s()));
  link_.send_ack(ack);
  executed_[key] = ack;
}

void Fleet::advance_to(double t_s) {
  msg::Command c;
  while (link_.take_command(c)) {
    for (Member& m : members_) {
      if (c.target_id() == 0 || c.target_id() == m.id) execute(m, c);
    }
  }
  msg::Trajectory traj;
  while (link_.take_trajectory(traj)) {
    for (Member& m : members_) {
      if (traj.vehicle_id() == m.id) take_trajectory(m, traj);
    }
  }
  for (Member& m : members_) {
    if (link_.duplicate(m.id) && !m.duplicate_reported) {
      m.duplicate_reported = true;
      spdlog::error("vehicle id {} is already in use by another vehicle: refusing to fly", m.id);
    }
    while (m.sim->time_s() + 0.5 * m.sim->period_s() < t_s) {
      const double step_s = m.sim->time_s();
      const fw::ReferenceWindow& w = m.follower->before_step(step_s, m.sim->core(), m.hold);
      m.last = &m.sim->step(w, Environment{});
      if (log_) log_->append(m.id, stamp_ns(step_s), *m.last, *m.sim);
    }
  }
}

std::vector<std::string> Fleet::counts() const {
  std::vector<std::string> out;
  for (const Member& m : members_) {
    out.push_back("vehicle " + std::to_string(m.id) + ": " + std::to_string(m.executed) + " commands executed, " +
                  std::to_string(m.refused) + " refused");
  }
  return out;
}

void Fleet::publish_telemetry() {
  const std::uint64_t wall_ns = idl::wall_clock_ns();
  for (const Member& m : members_) {
    if (!m.last) continue;
    const fw::CoreOutput& o = *m.last;
    msg::Telemetry t;
    t.vehicle_id(m.id);
    t.sample_stamp_ns(stamp_ns(m.sim->time_s()));
    t.publish_stamp_ns(wall_ns);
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
    link_.send_telemetry(t);
    msg::SimTruth truth;
    truth.vehicle_id(m.id);
    truth.sample_stamp_ns(t.sample_stamp_ns());
    const PlantState& p = m.sim->truth();
    truth.position_m(vec(fw::Real(p.position_m[0]), fw::Real(p.position_m[1]), fw::Real(p.position_m[2])));
    truth.velocity_m_s(vec(fw::Real(p.velocity_m_s[0]), fw::Real(p.velocity_m_s[1]), fw::Real(p.velocity_m_s[2])));
    link_.send_truth(truth);
  }
}

void Fleet::publish_status() {
  for (const Member& m : members_) {
    const fw::FlightCore& core = m.sim->core();
    msg::Status s;
    s.vehicle_id(m.id);
    s.stamp_ns(stamp_ns(m.sim->time_s()));
    s.clock_rate(static_cast<float>(clock_.rate));
    s.wire_version(msg::kWireVersion);
    s.instance(instance_);
    s.mode(to_msg(core.mode()));
    s.link(link_.kind());
    std::uint32_t accepted = 0, rejected = 0;
    for (int a = 0; a < fw::kAxes; ++a) {
      const fw::KalmanCounters& k = core.filter(a).counters();
      accepted += k.accepted;
      rejected += k.not_finite + k.out_of_range;
    }
    std::uint32_t health = link_.duplicate(m.id) ? msg::kHealthDuplicateId : 0;
    if (m.last) {
      if (m.last->qp_not_certified) health |= msg::kHealthQpNotConverged;
      if (m.last->qp_refused) health |= msg::kHealthQpRefused;
    }
    s.health(health);
    s.failsafe(core.mode() == fw::FlightMode::kEmergencyLand);
    s.control_steps(static_cast<std::uint64_t>(m.sim->time_s() / m.sim->period_s() + 0.5));
    s.samples_accepted(accepted);
    s.samples_rejected(rejected);
    s.commands_executed(m.executed);
    s.commands_refused(m.refused);
    s.vehicle_type(config_.name.substr(0, 32));
    msg::VehicleLimits limits;
    limits.speed_m_s(config_.core.governor.speed_limit_m_s[0]);
    limits.vertical_speed_m_s(config_.core.governor.speed_limit_m_s[2]);
    limits.acceleration_m_s2(static_cast<float>(config_.envelope.acceleration_m_s2));
    const Vec3& lo = config_.envelope.volume_min_m;
    const Vec3& hi = config_.envelope.volume_max_m;
    limits.volume_min_m(vec(fw::Real(lo[0]), fw::Real(lo[1]), fw::Real(lo[2])));
    limits.volume_max_m(vec(fw::Real(hi[0]), fw::Real(hi[1]), fw::Real(hi[2])));
    limits.period_s(config_.core.period_s);
    s.limits(limits);
    s.trajectory_issuer(m.follower->issuer());
    s.trajectory_sequence(m.follower->sequence());
    s.trajectory_started_ns(m.follower->started_s() < 0 ? 0 : stamp_ns(m.follower->started_s()));
    s.trajectory_completed(m.follower->completed());
    link_.send_status(s);
  }
}

}  // namespace swarm::agent
