// Flies a scenario's mission: its steps one after the other, each a command to its targets (which
// must all accept it) and, for takeoff and landing, the wait until every target has got there; or
// a wait on the swarm clock. The runner is ticked by its owner's loop and never blocks, so the
// owner keeps watching the swarm, its processes and its signals while a step is in progress.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/plan_sender.hpp"
#include "swarm/groundstation/scenario.hpp"
#include "swarm/groundstation/swarm_view.hpp"

namespace swarm::gs {

// What a plan starts from: where the targets are and which way they face (their estimates), the
// strictest of their limits, and the swarm clock's rate.
struct PlanInputs {
  Positions from;
  std::map<std::uint16_t, double> yaw_rad;
  VehicleLimits limits;
  double clock_rate = 1.0;
};
// From the view; throws PlanError naming a target that has sent no telemetry or status.
PlanInputs plan_inputs(const SwarmView& view, const std::vector<std::uint16_t>& ids);
// The plan of a formation, trajectory or goto step. Headings in the plan are relative to where
// each vehicle faces now. Throws PlanError, FormationError (a shape that cannot be laid out) or
// PathFileError (a bad trajectory file).
Plan plan_step(const MissionStep& step, const PlanInputs& in, const PlanOptions& options);
// How a plan step's plan is sent: its lead, timeout and partial start, at the targets' clock rate,
// keeping what the plan keeps.
SendOptions send_options(const MissionStep& step, const PlanInputs& in, const PlanOptions& options);
// How far a vehicle has flown a started plan, as its status says: to its end (with a position from
// after that status, for the next step to plan from), or why not.
enum class PlanProgress { kFinished, kNoStatus, kOtherPlan, kNotCompleted, kNoPositionSince };
const char* to_string(PlanProgress p);
// For a vehicle (null: never heard) and plan `sequence` of `issuer`.
PlanProgress plan_progress(const VehicleView* vehicle, std::uint64_t issuer,
                           std::uint32_t sequence);
// For vehicle `id` of the sender's started plan.
PlanProgress plan_progress(const SwarmView& view, const PlanSender& sender, std::uint16_t id);
// The vehicles of a started plan that have not yet flown it to its end.
std::vector<std::uint16_t> unfinished(const SwarmView& view, const PlanSender& sender);

// A vehicle that kept a step from completing, and how.
struct StepProblem {
  enum class Kind { kRefused, kNoAnswer, kNotSettled, kNotFinished };
  Kind kind;
  std::uint16_t vehicle = 0;
  std::string reason;  // the vehicle's reason (refused), or its mode and state
};
const char* to_string(StepProblem::Kind kind);

// What became of one mission step.
struct StepRecord {
  enum class Outcome { kPending, kRunning, kDone, kFailed };
  std::size_t number = 0;  // 1-based, of steps().size()
  std::string text;        // "takeoff 1.2 m (1-3)"
  int line = 0;            // in the scenario file
  Outcome outcome = Outcome::kPending;
  double started_s = -1;  // swarm clock from the launch; -1: not started
  double ended_s = -1;
  std::string failure;                // why it failed, in words ("" unless kFailed)
  std::vector<StepProblem> problems;  // the vehicles it failed on (empty for a plan that failed)
};
const char* to_string(StepRecord::Outcome outcome);

class MissionRunner {
 public:
  enum class State { kRunning, kDone, kFailed };

  // steps, commander, sender and view must outlive the runner.
  MissionRunner(const std::vector<MissionStep>& steps, const SeparationSpec& separation,
                Commander& commander, PlanSender& sender, const SwarmView& view);

  // Advances the mission; sim_s is the swarm clock in seconds from the launch, swarm_now_ns the
  // same as a stamp. Each step's start and end is noted as an event (see take_events).
  State tick(double sim_s, std::uint64_t swarm_now_ns);
  State state() const { return state_; }
  // What is happening now, for a status line: "2/5 takeoff 1.2 m (1-3): waiting for 2,3 to hold".
  std::string progress() const;
  // Why the mission failed: the step and each vehicle that refused, did not answer, or did not
  // get where it was sent.
  const std::string& failure() const { return failure_; }
  // Lines describing finished steps, taken by the caller to show or log.
  std::vector<std::string> take_events();
  // Every step, as far as the mission has come.
  const std::vector<StepRecord>& records() const { return records_; }

 private:
  enum class Phase { kStart, kAcks, kSettle, kWait, kSend, kFly };
  void fail(const std::string& why, std::vector<StepProblem> problems = {});
  void next_step(double sim_s);
  // The targets of the current step that are not yet where it sends them (or not alive).
  std::vector<std::uint16_t> unsettled() const;
  // "hold, OK", "takeoff, LOST", "never seen": for messages.
  std::string describe(std::uint16_t id) const;
  // formation, trajectory, goto: the plan from where the targets are; false (and failed) if none.
  bool make_plan(const MissionStep& s);
  // The phases of tick(). Starts the current step: false if it failed at once (no plan).
  bool start_step(const MissionStep& s, double sim_s);
  void poll_send(const MissionStep& s, double sim_s, std::uint64_t swarm_now_ns);
  void poll_fly(double sim_s);
  // True when every target accepted a step that settles: the settle phase begins.
  bool poll_acks(const MissionStep& s, double sim_s);
  void poll_settle(const MissionStep& s, double sim_s);
  // The vehicles of `left` as problems of `kind`, and "id: mode, state" of each in `modes`.
  std::vector<StepProblem> left_behind(const std::vector<std::uint16_t>& left,
                                       StepProblem::Kind kind, std::string& modes) const;

  const std::vector<MissionStep>& steps_;
  SeparationSpec separation_;
  Commander& commander_;
  PlanSender& sender_;
  Plan plan_;
  const SwarmView& view_;
  std::size_t index_ = 0;
  Phase phase_ = Phase::kStart;
  State state_ = State::kRunning;
  double step_started_s_ = 0;
  double deadline_s_ = 0;
  double now_s_ = 0;  // the latest tick's swarm clock
  std::string failure_;
  std::vector<std::string> events_;
  std::vector<StepRecord> records_;
};

}  // namespace swarm::gs
