// The simulated vehicles of one process: each a SimVehicle of its own, all sharing the process's
// link to the swarm (its DDS participant, or its XBee radio: fleet_link.hpp), whose messages are
// keyed by vehicle id; commands are dispatched by target. Each command is executed once and
// acknowledged. The vehicle loop and the flight core know nothing of the link.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "swarm/agent/fleet_link.hpp"
#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/agent/vehicle_log.hpp"
#include "swarm/firmware/plan_follower.hpp"
#include "swarm/firmware/plan_store.hpp"
#include "swarm/idl/answer_memory.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class Fleet {
 public:
  // The swarm clock: simulated time t (from 0, what advance_to() takes) is the stamp
  // epoch_ns + t * 1e9, running clock_rate times faster than the wall clock (a launch's --speed).
  struct Clock {
    std::uint64_t epoch_ns = 0;
    double rate = 1.0;
  };

  // link must outlive the fleet. Vehicle k flies ids[k] from starts[k].
  Fleet(FleetLink& link, const VehicleConfig& config, const fw::CoreTables& tables,
        const std::vector<std::uint16_t>& ids, const std::vector<Vec3>& starts, std::uint64_t seed,
        Clock clock);

  // Executes the commands and takes the trajectories that arrived, then flies every vehicle until
  // simulated time t_s.
  void advance_to(double t_s);
  // Telemetry and simulated truth, stamped with the simulated time of the last control step and
  // (telemetry) the wall clock of publication.
  void publish_telemetry();
  // Also asserts liveliness: call it from the control loop, never from elsewhere.
  void publish_status();

  std::size_t size() const { return members_.size(); }
  // What each vehicle did with the commands and plans it was sent.
  struct CommandCounts {
    std::uint16_t id;
    std::uint32_t executed;          // commands executed and plan answers accepted
    std::uint32_t refused;           // ... refused
    std::uint32_t resends_answered;  // repeats answered again from memory, not executed again
    bool duplicate_id;               // an earlier process flies this id: this one refused to fly it
  };
  std::vector<CommandCounts> command_counts() const;
  // Every control step from now on also goes into this log (nullptr: none); it must outlive the
  // fleet or be unset first.
  void set_log(VehicleLogWriter* log) { log_ = log; }
  // Faults injected into every vehicle of the fleet (faults.hpp).
  void set_faults(const FaultSchedule& faults) {
    for (Member& m : members_) m.sim->set_faults(faults);
  }

 private:
  // A vehicle's plans, in the core's store and follower as on every vehicle; not moved once made
  // (the follower points to the store, the store to the blocks).
  struct Plans {
    explicit Plans(const fw::CoreConfig& config);
    std::unique_ptr<fw::PlanBlock[]> blocks;
    fw::PlanStore store;
    fw::PlanFollower follower;
  };
  struct Member {
    std::uint16_t id;
    std::unique_ptr<SimVehicle> sim;
    fw::ReferenceWindow hold;  // outside a trajectory the core flies its own references
    std::unique_ptr<Plans> plans;
    const fw::CoreOutput* last = nullptr;
    std::uint32_t executed = 0;
    std::uint32_t refused = 0;
    std::uint32_t resends_answered = 0;
    bool duplicate_reported = false;
    // Every command executed and every plan answered (by its start stamp: loading and starting one
    // are two answers), for their repeats: answered again, never executed again (bounded).
    idl::AckMemory command_answers;
    idl::AckMemory plan_answers;
  };
  // Answers a repeat from memory; true if `ack` was sent (answered before, or too old to tell).
  bool answer_repeat(const idl::AckMemory& memory, std::uint16_t id, std::uint64_t issuer,
                     std::uint32_t sequence, std::uint64_t variant);
  void execute(Member& m, const msg::Command& c);
  void take_trajectory(Member& m, const msg::Trajectory& t);
  // Stores and loads a plan the follower does not have pending: "" or why not.
  std::string load(Member& m, const msg::Trajectory& t);
  std::uint32_t step_of(const Member& m) const {
    return static_cast<std::uint32_t>(std::llround(m.sim->time_s() / m.sim->period_s()));
  }

  std::uint64_t stamp_ns(double t_s) const {
    return clock_.epoch_ns + static_cast<std::uint64_t>(std::llround(std::max(t_s, 0.0) * 1e9));
  }

  FleetLink& link_;
  Clock clock_;
  VehicleLogWriter* log_ = nullptr;
  const VehicleConfig& config_;
  std::vector<Member> members_;
  std::uint64_t instance_;
};

}  // namespace swarm::agent
