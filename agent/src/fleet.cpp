#include "swarm/agent/fleet.hpp"

#include <spdlog/spdlog.h>

#include "swarm/firmware/vehicle_report.hpp"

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

static_assert(fw::kHealthEstimatorDegraded == msg::kHealthEstimatorDegraded &&
                  fw::kHealthQpNotConverged == msg::kHealthQpNotConverged &&
                  fw::kHealthDuplicateId == msg::kHealthDuplicateId &&
                  fw::kHealthLinkDegraded == msg::kHealthLinkDegraded && fw::kHealthQpRefused == msg::kHealthQpRefused &&
                  fw::kHealthSensorStale == msg::kHealthSensorStale &&
                  fw::kHealthSensorMalformed == msg::kHealthSensorMalformed &&
                  fw::kHealthRebootedAfterFault == msg::kHealthRebootedAfterFault &&
                  fw::kHealthRadioSessionPending == msg::kHealthRadioSessionPending,
              "the core's health bits are the IDL's (the bridge copies a radio vehicle's as they are)");
static_assert(static_cast<int>(fw::FailsafeCause::kPredictedBreach) == msg::FAILSAFE_PREDICTED_BREACH &&
                  static_cast<int>(fw::FailsafeCause::kLinkLost) == msg::FAILSAFE_LINK_LOST &&
                  static_cast<int>(fw::FailsafeAction::kEmergencyLand) == msg::FAILSAFE_ACTION_EMERGENCY_LAND &&
                  static_cast<int>(fw::FailsafeAction::kDescend) == msg::FAILSAFE_ACTION_DESCEND,
              "the core's failsafe causes and actions are numbered as the IDL's");

}  // namespace

Fleet::Plans::Plans(const fw::CoreConfig& config) : blocks(new fw::PlanBlock[fw::kHostPlanBlocks]) {
  store.init(blocks.get(), fw::kHostPlanBlocks);
  follower.init(&config, &store);
}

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
    m.plans = std::make_unique<Plans>(config.core);
    members_.push_back(std::move(m));
  }
}

void Fleet::take_trajectory(Member& m, const msg::Trajectory& t) {
  if (answer_repeat(m.plan_answers, m.id, t.issuer(), t.sequence_number(), t.start_stamp_ns())) {
    ++m.resends_answered;
    return;
  }
  msg::CommandAck ack;
  ack.vehicle_id(m.id);
  ack.issuer(t.issuer());
  ack.sequence_number(t.sequence_number());
  ack.trajectory_start_ns(t.start_stamp_ns());
  fw::PlanFollower& f = m.plans->follower;
  const fw::PlanKey plan{t.issuer(), t.sequence_number()};
  std::string why;
  if (link_.duplicate(m.id)) {
    why = "vehicle id " + std::to_string(m.id) + " is already in use by another vehicle";
  } else if (!f.has_pending() || !(f.pending_key() == plan)) {
    // New plan (a start for a plan never loaded here, e.g. after a restart, loads it first).
    why = load(m, t);
  }
  if (why.empty() && t.start_stamp_ns() != 0) {
    // The first control step at or after the start, within half a period: the grid every vehicle
    // of the launch shares.
    const double start_s = (static_cast<double>(t.start_stamp_ns()) - static_cast<double>(clock_.epoch_ns)) * 1e-9;
    const auto start_step = static_cast<std::int64_t>(std::ceil(start_s / m.sim->period_s() - 0.5));
    fw::Text reason;
    if (!f.schedule(plan, start_step, step_of(m), reason)) why = reason.c_str();
  }
  ack.accepted(why.empty());
  ack.reason(why.empty() ? (t.start_stamp_ns() ? "scheduled" : "loaded") : why.substr(0, 96));
  ack.accepted() ? ++m.executed : ++m.refused;
  ack.mode_after(to_msg(m.sim->core().mode()));
  ack.answer_stamp_ns(stamp_ns(m.sim->time_s()));
  link_.send_ack(ack);
  m.plan_answers.keep(t.issuer(), t.sequence_number(), t.start_stamp_ns(), ack);
}

bool Fleet::answer_repeat(const idl::AckMemory& memory, std::uint16_t id, std::uint64_t issuer, std::uint32_t sequence,
                          std::uint64_t variant) {
  msg::CommandAck ack;
  if (!idl::answer_for_repeat(memory, id, issuer, sequence, variant, ack)) return false;
  link_.send_ack(ack);  // delivered again: answer again, do nothing again
  return true;
}

std::string Fleet::load(Member& m, const msg::Trajectory& t) {
  const auto& points = t.points();
  if (points.size() > static_cast<std::size_t>(fw::kMaxTrajectoryPoints)) {
    return "more than " + std::to_string(fw::kMaxTrajectoryPoints) + " points";
  }
  if (points.size() < 2) return "a trajectory needs at least 2 points";
  std::vector<fw::RadioTrajectoryPoint> plan(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const msg::TrajectoryPoint& p = points[i];
    plan[i] = {p.t_s(), {p.position_m().x(), p.position_m().y(), p.position_m().z()}, p.yaw_rad()};
  }
  int slot = -1;
  std::size_t bad = 0;
  switch (m.plans->store.add_plan({t.issuer(), t.sequence_number()}, plan.data(), plan.size(), slot, &bad)) {
    case fw::PlanAdd::kComplete: break;
    case fw::PlanAdd::kNotFinite: {
      const fw::RadioTrajectoryPoint& p = plan[bad];
      const bool finite = std::isfinite(p.t_s) && std::isfinite(p.yaw_rad) && std::isfinite(p.position_m[0]) &&
                          std::isfinite(p.position_m[1]) && std::isfinite(p.position_m[2]);
      return "point " + std::to_string(bad) +
             (finite ? " is beyond what a plan holds (65.5 m from the origin, 1 h from its start)" : " is not finite");
    }
    case fw::PlanAdd::kNoRoom: return "no room for the plan beside the one flown and the one pending";
    default: return "the plan cannot be stored";
  }
  fw::Text why;
  return m.plans->follower.load(slot, m.sim->core(), why) ? "" : why.c_str();
}

void Fleet::execute(Member& m, const msg::Command& c) {
  // A command repeated (by the ground station, or redelivered) is executed once; the repeat gets
  // the same acknowledgement again.
  if (answer_repeat(m.command_answers, m.id, c.issuer(), c.sequence_number(), 0)) {
    ++m.resends_answered;
    return;
  }
  msg::CommandAck ack;
  ack.vehicle_id(m.id);
  ack.issuer(c.issuer());
  ack.sequence_number(c.sequence_number());
  if (link_.duplicate(m.id) && c.kind() != msg::CMD_DISARM) {
    ack.accepted(false);
    ack.reason("vehicle id " + std::to_string(m.id) + " is already in use by another vehicle");
  } else {
    // The DDS kinds are numbered as the radio's; anything past them is refused by the core.
    const fw::ModeTransition t = fw::execute_command(m.sim->core(), m.plans->follower, config_.core,
                                                     static_cast<fw::RadioCommandKind>(c.kind()), c.altitude_m());
    ack.accepted(t.accepted);
    ack.reason(t.reason);
  }
  ack.accepted() ? ++m.executed : ++m.refused;
  ack.mode_after(to_msg(m.sim->core().mode()));
  ack.answer_stamp_ns(stamp_ns(m.sim->time_s()));
  link_.send_ack(ack);
  m.command_answers.keep(c.issuer(), c.sequence_number(), 0, ack);
}

void Fleet::advance_to(double t_s) {
  // A heartbeat, a command or a plan (repeats included) shows the ground station is there.
  if (link_.take_heartbeat()) {
    for (Member& m : members_) m.sim->core().link_heard();
  }
  msg::Command c;
  while (link_.take_command(c)) {
    for (Member& m : members_) {
      if (c.target_id() == 0 || c.target_id() == m.id) {
        m.sim->core().link_heard();
        execute(m, c);
      }
    }
  }
  msg::Trajectory traj;
  while (link_.take_trajectory(traj)) {
    for (Member& m : members_) {
      if (traj.vehicle_id() == m.id) {
        m.sim->core().link_heard();
        take_trajectory(m, traj);
      }
    }
  }
  for (Member& m : members_) {
    if (link_.duplicate(m.id) && !m.duplicate_reported) {
      m.duplicate_reported = true;
      spdlog::error("vehicle id {} is already in use by another vehicle: refusing to fly", m.id);
    }
    while (m.sim->time_s() + 0.5 * m.sim->period_s() < t_s) {
      const double step_s = m.sim->time_s();
      const fw::ReferenceWindow& w = m.plans->follower.before_step(step_of(m), m.sim->core(), m.hold);
      m.last = &m.sim->step(w, Environment{});
      if (log_) log_->append(m.id, stamp_ns(step_s), *m.last, *m.sim);
    }
  }
}

std::vector<Fleet::CommandCounts> Fleet::command_counts() const {
  std::vector<CommandCounts> out;
  for (const Member& m : members_) out.push_back({m.id, m.executed, m.refused, m.resends_answered});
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
    const fw::SampleCounts samples = fw::sample_counts(core);
    std::uint32_t health = link_.duplicate(m.id) ? msg::kHealthDuplicateId : 0;
    if (m.last) health |= fw::core_health(*m.last);
    s.health(health);
    const fw::FailsafeState& fs = core.failsafe();
    s.failsafe(fs.cause != fw::FailsafeCause::kNone);
    s.failsafe_cause(static_cast<msg::FailsafeCause>(fs.cause));
    s.failsafe_action(static_cast<msg::FailsafeAction>(fs.action));
    s.failsafe_present(fs.present);
    s.control_steps(static_cast<std::uint64_t>(m.sim->time_s() / m.sim->period_s() + 0.5));
    s.samples_accepted(samples.accepted);
    s.samples_rejected(samples.rejected);
    s.commands_executed(m.executed);
    s.commands_refused(m.refused);
    s.vehicle_type(config_.name.substr(0, 32));
    msg::VehicleLimits limits;
    limits.speed_m_s(config_.core.governor.speed_limit_m_s[0]);
    limits.vertical_speed_m_s(config_.core.governor.speed_limit_m_s[2]);
    limits.acceleration_m_s2(config_.core.max_acceleration_m_s2);
    const fw::FlightVolume& volume = config_.core.volume;
    limits.volume_min_m(vec(volume.min_m[0], volume.min_m[1], volume.min_m[2]));
    limits.volume_max_m(vec(volume.max_m[0], volume.max_m[1], volume.max_m[2]));
    limits.period_s(config_.core.period_s);
    s.limits(limits);
    const fw::PlanFollower& f = m.plans->follower;
    s.trajectory_issuer(f.flown_key().issuer);
    s.trajectory_sequence(f.flown_key().sequence);
    s.trajectory_started_ns(f.started_step() < 0 ? 0 : stamp_ns(static_cast<double>(f.started_step()) * m.sim->period_s()));
    s.trajectory_completed(f.completed());
    link_.send_status(s);
  }
}

}  // namespace swarm::agent
