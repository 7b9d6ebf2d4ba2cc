#include "swarm/groundstation/mission.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "swarm/config/ids.hpp"

namespace swarm::gs {

namespace {

bool on_the_ground(msg::FlightMode m) {
  return m == msg::MODE_LANDED || m == msg::MODE_DISARMED || m == msg::MODE_ARMED;
}

bool settles(MissionStep::Action a) {
  return a == MissionStep::Action::kTakeoff || a == MissionStep::Action::kLand ||
         a == MissionStep::Action::kEmergency;
}

const char* settle_goal(MissionStep::Action a) {
  return a == MissionStep::Action::kTakeoff ? "hold" : "be on the ground";
}

}  // namespace

const char* to_string(StepProblem::Kind kind) {
  switch (kind) {
    case StepProblem::Kind::kRefused:
      return "refused";
    case StepProblem::Kind::kNoAnswer:
      return "no_answer";
    case StepProblem::Kind::kNotSettled:
      return "not_settled";
    case StepProblem::Kind::kNotFinished:
      return "not_finished";
  }
  return "?";
}

const char* to_string(StepRecord::Outcome outcome) {
  switch (outcome) {
    case StepRecord::Outcome::kPending:
      return "pending";
    case StepRecord::Outcome::kRunning:
      return "running";
    case StepRecord::Outcome::kDone:
      return "done";
    case StepRecord::Outcome::kFailed:
      return "failed";
  }
  return "?";
}

MissionRunner::MissionRunner(const std::vector<MissionStep>& steps,
                             const SeparationSpec& separation, Commander& commander,
                             PlanSender& sender, const SwarmView& view)
    : steps_(steps), separation_(separation), commander_(commander), sender_(sender), view_(view) {
  if (steps_.empty()) state_ = State::kDone;
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    records_.push_back(
        {k + 1, steps_[k].text, steps_[k].line, StepRecord::Outcome::kPending, -1, -1, "", {}});
  }
}

std::vector<std::string> MissionRunner::take_events() {
  std::vector<std::string> out;
  out.swap(events_);
  return out;
}

void MissionRunner::fail(const std::string& why, std::vector<StepProblem> problems) {
  state_ = State::kFailed;
  const MissionStep& s = steps_[index_];
  failure_ = fmt::format("mission step {}/{} '{}' (line {}) failed: {}", index_ + 1, steps_.size(),
                         s.text, s.line, why);
  StepRecord& r = records_[index_];
  r.outcome = StepRecord::Outcome::kFailed;
  r.ended_s = now_s_;
  r.failure = why;
  r.problems = std::move(problems);
}

void MissionRunner::next_step(double sim_s) {
  records_[index_].outcome = StepRecord::Outcome::kDone;
  records_[index_].ended_s = sim_s;
  events_.push_back(fmt::format("step {}/{} {}: done after {:.1f} s", index_ + 1, steps_.size(),
                                steps_[index_].text, sim_s - step_started_s_));
  ++index_;
  phase_ = Phase::kStart;
  if (index_ == steps_.size()) state_ = State::kDone;
}

std::string MissionRunner::describe(std::uint16_t id) const {
  const auto it = view_.vehicles().find(id);
  if (it == view_.vehicles().end()) return "never seen";
  return fmt::format("{}, {}", it->second.mode_name(), to_string(it->second.state()));
}

std::vector<std::uint16_t> MissionRunner::unsettled() const {
  const MissionStep& s = steps_[index_];
  std::vector<std::uint16_t> out;
  for (std::uint16_t id : s.agents) {
    const auto it = view_.vehicles().find(id);
    const auto mode = it == view_.vehicles().end() ? std::nullopt : it->second.mode();
    // The last mode of a vehicle that is not alive says nothing about where it is now.
    const bool alive = it != view_.vehicles().end() && it->second.state() == VehicleState::kOk;
    // The next step plans from the telemetry's position: it must be of the settled vehicle too, not
    // older (a radio vehicle's status can overtake telemetry the link lost).
    const auto& t = it == view_.vehicles().end() ? std::nullopt : it->second.telemetry;
    const bool there = alive && mode && t &&
                       (s.action == MissionStep::Action::kTakeoff
                            ? *mode == msg::MODE_HOLD && t->mode() == msg::MODE_HOLD
                            : on_the_ground(*mode) && on_the_ground(t->mode()));
    if (!there) out.push_back(id);
  }
  return out;
}

PlanInputs plan_inputs(const SwarmView& view, const std::vector<std::uint16_t>& ids) {
  PlanInputs in;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto it = view.vehicles().find(ids[k]);
    if (it == view.vehicles().end() || !it->second.telemetry || !it->second.status) {
      throw PlanError(fmt::format("vehicle {}: no telemetry and status to plan from", ids[k]),
                      PlanError::Kind::kNoData);
    }
    const msg::Vec3& p = it->second.telemetry->position_m();
    in.from[ids[k]] = {p.x(), p.y(), p.z()};
    in.yaw_rad[ids[k]] = it->second.telemetry->yaw_rad();
    const VehicleLimits l = limits_of(*it->second.status);
    in.limits = k == 0 ? l : strictest(in.limits, l);
    in.clock_rate = std::max(0.01, static_cast<double>(it->second.status->clock_rate()));
  }
  return in;
}

namespace {

Plan plan_from(const MissionStep& s, const Positions& from, const PlanOptions& o) {
  if (s.action == MissionStep::Action::kFormation) {
    FormationSpec f = s.formation;
    if (!s.centre_given) f.centre_m = centroid(from);
    return plan_formation(from, f, o);
  }
  PathSpec path = s.path;
  const Point3 centre = centroid(from);
  if (path.kind == PathSpec::Kind::kRotate) {
    path.group_radius_m = 0;
    for (const auto& [id, p] : from)
      path.group_radius_m = std::max(path.group_radius_m, distance(p, centre));
  }
  try {
    return plan_group(from, make_path(path, centre, o), path.kind == PathSpec::Kind::kRotate, o);
  } catch (const PlanError& e) {
    if (s.path.kind != PathSpec::Kind::kFile) throw;
    throw e.in_file(s.path.file);  // its lines are named: name the file too
  }
}

}  // namespace

Plan plan_step(const MissionStep& s, const PlanInputs& in, const PlanOptions& o) {
  PlanOptions options = o;
  options.limits = in.limits;
  Plan plan = plan_from(s, in.from, options);
  for (auto& [id, path] : plan.paths) {
    for (PathPoint& p : path.points) p.yaw_rad += in.yaw_rad.at(id);
  }
  return plan;
}

SendOptions send_options(const MissionStep& s, const PlanInputs& in, const PlanOptions& o) {
  SendOptions so;
  so.lead_s = s.lead_s;
  so.clock_rate = in.clock_rate;
  so.ack_timeout_s = s.ack_timeout_s;
  so.allow_partial = s.allow_partial;
  so.required_separation_m = o.separation_m + o.margin_m;
  return so;
}

const char* to_string(PlanProgress p) {
  switch (p) {
    case PlanProgress::kFinished:
      return "finished";
    case PlanProgress::kNoStatus:
      return "no status";
    case PlanProgress::kOtherPlan:
      return "its status names another plan";
    case PlanProgress::kNotCompleted:
      return "the plan not completed";
    case PlanProgress::kNoPositionSince:
      return "no telemetry since its status";
  }
  return "?";
}

PlanProgress plan_progress(const VehicleView* vehicle, std::uint64_t issuer,
                           std::uint32_t sequence) {
  if (!vehicle || !vehicle->status) return PlanProgress::kNoStatus;
  const msg::Status& s = *vehicle->status;
  if (s.trajectory_issuer() != issuer || s.trajectory_sequence() != sequence)
    return PlanProgress::kOtherPlan;
  if (!s.trajectory_completed()) return PlanProgress::kNotCompleted;
  if (!vehicle->telemetry || vehicle->telemetry->sample_stamp_ns() < s.stamp_ns())
    return PlanProgress::kNoPositionSince;
  return PlanProgress::kFinished;
}

PlanProgress plan_progress(const SwarmView& view, const PlanSender& sender, std::uint16_t id) {
  const auto it = view.vehicles().find(id);
  return plan_progress(it == view.vehicles().end() ? nullptr : &it->second, sender.issuer(),
                       sender.sequence_of(id));
}

std::vector<std::uint16_t> unfinished(const SwarmView& view, const PlanSender& sender) {
  std::vector<std::uint16_t> out;
  for (std::uint16_t id : sender.flying()) {
    if (plan_progress(view, sender, id) != PlanProgress::kFinished) out.push_back(id);
  }
  return out;
}

bool MissionRunner::make_plan(const MissionStep& s) {
  PlanOptions o;
  o.separation_m = separation_.separation_m;
  o.margin_m = separation_.margin_m;
  o.governed = s.governed;
  PlanInputs in;
  try {
    in = plan_inputs(view_, s.agents);
    plan_ = plan_step(s, in, o);
  } catch (const std::exception& e) {  // PlanError, FormationError, PathFileError
    fail(e.what());
    return false;
  }
  for (const std::string& n : plan_.notes) events_.push_back("  " + n);
  events_.push_back(
      fmt::format("  plan: {:.1f} s, peak speed {:.2f} m/s, closest {:.2f} m (vehicles {} and {} "
                  "at {:.1f} s)",
                  plan_.duration_s, plan_.peak_speed_m_s, plan_.closest.min_m, plan_.closest.a,
                  plan_.closest.b, plan_.closest.at_s));
  sender_.begin(plan_, send_options(s, in, o));
  return true;
}

MissionRunner::State MissionRunner::tick(double sim_s, std::uint64_t swarm_now_ns) {
  if (state_ != State::kRunning) return state_;
  now_s_ = sim_s;
  const MissionStep& s = steps_[index_];
  switch (phase_) {
    case Phase::kStart:
      if (!start_step(s, sim_s)) return state_;
      return tick(sim_s, swarm_now_ns);
    case Phase::kSend:
      poll_send(s, sim_s, swarm_now_ns);
      return state_;
    case Phase::kFly:
      poll_fly(sim_s);
      return state_;
    case Phase::kWait:
      if (sim_s >= deadline_s_) next_step(sim_s);
      return state_;
    case Phase::kAcks:
      // A step that settles is looked at at once: its targets may already be there.
      if (!poll_acks(s, sim_s)) return state_;
      return tick(sim_s, swarm_now_ns);
    case Phase::kSettle:
      poll_settle(s, sim_s);
      return state_;
  }
  return state_;
}

bool MissionRunner::start_step(const MissionStep& s, double sim_s) {
  step_started_s_ = sim_s;
  records_[index_].outcome = StepRecord::Outcome::kRunning;
  records_[index_].started_s = sim_s;
  events_.push_back(fmt::format("step {}/{} {}", index_ + 1, steps_.size(), s.text));
  if (s.action == MissionStep::Action::kWait) {
    deadline_s_ = sim_s + s.seconds;
    phase_ = Phase::kWait;
  } else if (s.action == MissionStep::Action::kFormation ||
             s.action == MissionStep::Action::kTrajectory ||
             s.action == MissionStep::Action::kGoto) {
    if (!make_plan(s)) return false;
    phase_ = Phase::kSend;
  } else {
    commander_.begin(s.agents, command_kind(s.action), s.altitude_m,
                     std::chrono::milliseconds(static_cast<long>(s.ack_timeout_s * 1000)));
    phase_ = Phase::kAcks;
  }
  return true;
}

void MissionRunner::poll_send(const MissionStep& s, double sim_s, std::uint64_t swarm_now_ns) {
  const PlanSender::State st = sender_.poll(swarm_now_ns);
  if (st == PlanSender::State::kFailed) {
    fail(sender_.failure());
  } else if (st == PlanSender::State::kStarted) {
    for (const std::string& w : sender_.warnings()) events_.push_back("  " + w);
    events_.push_back(
        fmt::format("  {} vehicles start together in {:.1f} s", sender_.flying().size(), s.lead_s));
    deadline_s_ = sim_s + s.lead_s + plan_.duration_s + s.settle_timeout_s;
    phase_ = Phase::kFly;
  }
}

void MissionRunner::poll_fly(double sim_s) {
  const std::vector<std::uint16_t> left = unfinished(view_, sender_);
  if (left.empty()) {
    std::uint64_t first = ~0ULL, last = 0;
    for (std::uint16_t id : sender_.flying()) {
      const std::uint64_t t = view_.vehicles().at(id).status->trajectory_started_ns();
      first = std::min(first, t);
      last = std::max(last, t);
    }
    events_.push_back(fmt::format("  every vehicle began within {:.1f} ms of the others",
                                  static_cast<double>(last - first) * 1e-6));
    next_step(sim_s);
  } else if (sim_s >= deadline_s_) {
    std::string modes;
    std::vector<StepProblem> problems;
    for (std::uint16_t id : left) {
      problems.push_back({StepProblem::Kind::kNotFinished, id,
                          describe(id) + ", " + to_string(plan_progress(view_, sender_, id))});
      modes += fmt::format("{}{}: {}", modes.empty() ? "" : "; ", id, problems.back().reason);
    }
    fail(fmt::format("vehicles {} did not finish the plan in time ({})", config::format_ids(left),
                     modes),
         std::move(problems));
  }
}

bool MissionRunner::poll_acks(const MissionStep& s, double sim_s) {
  if (!commander_.poll()) return false;
  std::string problems;
  std::vector<StepProblem> who;
  for (const CommandOutcome& o : commander_.outcomes()) {
    if (o.result == CommandOutcome::Result::kRefused) {
      problems +=
          fmt::format("{}vehicle {} refused: {}", problems.empty() ? "" : "; ", o.id, o.reason);
      who.push_back({StepProblem::Kind::kRefused, o.id, o.reason});
    } else if (o.result == CommandOutcome::Result::kNoAnswer) {
      problems += fmt::format("{}vehicle {} did not answer within {} s ({})",
                              problems.empty() ? "" : "; ", o.id, s.ack_timeout_s, describe(o.id));
      who.push_back({StepProblem::Kind::kNoAnswer, o.id, describe(o.id)});
    }
  }
  if (!problems.empty()) {
    fail(problems, std::move(who));
    return false;
  }
  if (!settles(s.action)) {
    next_step(sim_s);
    return false;
  }
  deadline_s_ = sim_s + s.settle_timeout_s;
  phase_ = Phase::kSettle;
  return true;
}

void MissionRunner::poll_settle(const MissionStep& s, double sim_s) {
  const std::vector<std::uint16_t> left = unsettled();
  if (left.empty()) {
    next_step(sim_s);
    return;
  }
  if (sim_s >= deadline_s_) {
    std::string modes;
    std::vector<StepProblem> problems = left_behind(left, StepProblem::Kind::kNotSettled, modes);
    fail(fmt::format("vehicles {} did not {} within {} s (modes: {})", config::format_ids(left),
                     settle_goal(s.action), s.settle_timeout_s, modes),
         std::move(problems));
  }
}

std::vector<StepProblem> MissionRunner::left_behind(const std::vector<std::uint16_t>& left,
                                                    StepProblem::Kind kind,
                                                    std::string& modes) const {
  std::vector<StepProblem> problems;
  for (std::uint16_t id : left) {
    modes += fmt::format("{}{}: {}", modes.empty() ? "" : "; ", id, describe(id));
    problems.push_back({kind, id, describe(id)});
  }
  return problems;
}

std::string MissionRunner::progress() const {
  if (state_ == State::kDone) return "mission complete";
  if (state_ == State::kFailed) return "mission failed";
  const MissionStep& s = steps_[index_];
  std::string what = fmt::format("step {}/{} {}", index_ + 1, steps_.size(), s.text);
  switch (phase_) {
    case Phase::kAcks:
      return what + ": waiting for acknowledgements";
    case Phase::kSettle:
      return what + fmt::format(": waiting for {} to {}", config::format_ids(unsettled()),
                                settle_goal(s.action));
    case Phase::kWait:
      return what;
    case Phase::kSend:
      return what + ": waiting for every vehicle to be ready";
    case Phase::kFly:
      return what + ": flying (" + config::format_ids(unfinished(view_, sender_)) + ")";
    case Phase::kStart:
      break;
  }
  return what;
}

}  // namespace swarm::gs
