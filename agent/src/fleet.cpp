#include "swarm/agent/fleet.hpp"

#include <spdlog/spdlog.h>

#include "swarm/firmware/vehicle_report.hpp"
#include "swarm/idl/core_msgs.hpp"
#include "swarm/stamp/stamps.hpp"

#include <cmath>
#include <string>

namespace swarm::agent {

using idl::to_msg;
using idl::vec3;

Fleet::Plans::Plans(const fw::CoreConfig& config) : blocks(new fw::PlanBlock[fw::kHostPlanBlocks]) {
  store.init(blocks.get(), fw::kHostPlanBlocks);
  follower.init(&config, &store);
}

Fleet::Fleet(FleetLink& link, const VehicleConfig& config, const fw::CoreTables& tables,
             const std::vector<std::uint16_t>& ids, const std::vector<Vec3>& starts,
             std::uint64_t seed, Clock clock)
    : link_(link), clock_(clock), config_(config), instance_(stamp::random_instance()) {
  for (std::size_t k = 0; k < ids.size(); ++k) {
    Member m;
    m.id = ids[k];
    // Each vehicle its own noise: the seed and the id together.
    m.sim = std::make_unique<SimVehicle>(config, tables, starts[k], fw::FlightMode::kDisarmed,
                                         seed * 1000003ULL + ids[k]);
    const fw::Real here[3] = {fw::Real(starts[k][0]), fw::Real(starts[k][1]),
                              fw::Real(starts[k][2])};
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
    const double start_s =
        (static_cast<double>(t.start_stamp_ns()) - static_cast<double>(clock_.epoch_ns)) * 1e-9;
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

bool Fleet::answer_repeat(const idl::AckMemory& memory, std::uint16_t id, std::uint64_t issuer,
                          std::uint32_t sequence, std::uint64_t variant) {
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
  switch (m.plans->store.add_plan({t.issuer(), t.sequence_number()}, plan.data(), plan.size(), slot,
                                  &bad)) {
    case fw::PlanAdd::kComplete:
      break;
    case fw::PlanAdd::kNotFinite: {
      const fw::RadioTrajectoryPoint& p = plan[bad];
      const bool finite = std::isfinite(p.t_s) && std::isfinite(p.yaw_rad) &&
                          std::isfinite(p.position_m[0]) && std::isfinite(p.position_m[1]) &&
                          std::isfinite(p.position_m[2]);
      return "point " + std::to_string(bad) +
             (finite ? " is beyond what a plan holds (65.5 m from the origin, 1 h from its start)"
                     : " is not finite");
    }
    case fw::PlanAdd::kNoRoom:
      return "no room for the plan beside the one flown and the one pending";
    default:
      return "the plan cannot be stored";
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
    const fw::ModeTransition t =
        fw::execute_command(m.sim->core(), m.plans->follower, config_.core,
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
      const fw::ReferenceWindow& w =
          m.plans->follower.before_step(step_of(m), m.sim->core(), m.hold);
      m.last = &m.sim->step(w, Environment{});
      if (log_) log_->append(m.id, stamp_ns(step_s), *m.last, *m.sim);
    }
  }
}

std::vector<Fleet::CommandCounts> Fleet::command_counts() const {
  std::vector<CommandCounts> out;
  for (const Member& m : members_) {
    out.push_back({m.id, m.executed, m.refused, m.resends_answered, link_.duplicate(m.id)});
  }
  return out;
}

void Fleet::publish_telemetry() {
  const std::uint64_t wall_ns = stamp::wall_clock_ns();
  for (const Member& m : members_) {
    if (!m.last) continue;
    const fw::CoreOutput& o = *m.last;
    fw::TelemetryPacket report;
    fw::report_telemetry(o, report);
    report.vehicle_id = m.id;
    msg::Telemetry t;
    idl::fill_telemetry(report, t);
    t.sample_stamp_ns(stamp_ns(m.sim->time_s()));
    t.publish_stamp_ns(wall_ns);
    t.input(vec3(o.input[0], o.input[1], o.input[2]));
    float residual = 0;
    for (const fw::AxisReport& a : o.axis) residual = std::max(residual, a.qp.residual);
    t.qp_residual(residual);
    link_.send_telemetry(t);
    msg::SimTruth truth;
    truth.vehicle_id(m.id);
    truth.sample_stamp_ns(t.sample_stamp_ns());
    const PlantState& p = m.sim->truth();
    truth.position_m(vec3(p.position_m[0], p.position_m[1], p.position_m[2]));
    truth.velocity_m_s(vec3(p.velocity_m_s[0], p.velocity_m_s[1], p.velocity_m_s[2]));
    link_.send_truth(truth);
  }
}

void Fleet::publish_status() {
  for (const Member& m : members_) {
    const fw::FlightCore& core = m.sim->core();
    const fw::PlanFollower& f = m.plans->follower;
    fw::StatusPacket report;
    fw::report_status(core, f, config_.core, report);
    report.vehicle_id = m.id;
    const auto steps = static_cast<std::uint64_t>(m.sim->time_s() / m.sim->period_s() + 0.5);
    report.control_steps = static_cast<std::uint32_t>(steps);
    if (link_.duplicate(m.id)) report.health |= fw::kHealthDuplicateId;
    report.commands_executed = m.executed;
    report.commands_refused = m.refused;
    const std::string type = config_.name.substr(0, fw::kMaxVehicleTypeChars);
    type.copy(report.vehicle_type, type.size());
    msg::Status s;
    idl::fill_status(report, s);
    // 64 bits of steps on DDS (the radio carries 32).
    s.control_steps(steps);
    s.stamp_ns(stamp_ns(m.sim->time_s()));
    s.clock_rate(static_cast<float>(clock_.rate));
    s.wire_version(msg::kWireVersion);
    s.instance(instance_);
    s.link(link_.kind());
    s.failsafe_present(core.failsafe().present);
    s.trajectory_issuer(f.flown_key().issuer);
    s.trajectory_sequence(f.flown_key().sequence);
    s.trajectory_started_ns(
        f.started_step() < 0 ? 0
                             : stamp_ns(static_cast<double>(f.started_step()) * m.sim->period_s()));
    link_.send_status(s);
  }
}

}  // namespace swarm::agent
