// One simulated vehicle: plant, sensors and the flight core, stepped one control period at a time.
// Ground truth (the plant) is kept beside the estimate (the core). Used lock-step by the experiment
// runner and in real time by the vehicle loop.
#pragma once

#include <cstdint>

#include "swarm/agent/faults.hpp"
#include "swarm/agent/plant.hpp"
#include "swarm/agent/sensors.hpp"
#include "swarm/agent/vehicle_config.hpp"
#include "swarm/firmware/flight_core.hpp"

namespace swarm::agent {

class SimVehicle {
 public:
  // tables must outlive the vehicle. An airborne initial mode starts it hovering at `start`.
  SimVehicle(const VehicleConfig& config, const fw::CoreTables& tables, const Vec3& start,
             fw::FlightMode initial, std::uint64_t seed);

  // Sensors sample the plant up to now, the core computes the command, the plant flies it for one
  // period under `env` (and the injected faults in effect).
  const fw::CoreOutput& step(const fw::ReferenceWindow& trajectory, const Environment& env);

  double time_s() const { return static_cast<double>(steps_) * period_s_; }
  const PlantState& truth() const { return plant_.state(); }
  // The truth at the time of the last step, when its samples were taken and its input began.
  const PlantState& truth_at_step() const { return truth_at_step_; }
  const Sensors& sensors() const { return sensors_; }
  Sensors& sensors() { return sensors_; }
  void set_faults(FaultSchedule faults) { faults_ = std::move(faults); }
  fw::FlightCore& core() { return core_; }
  const fw::FlightCore& core() const { return core_; }
  double period_s() const { return period_s_; }

 private:
  const VehicleConfig& config_;
  Plant plant_;
  Sensors sensors_;
  fw::FlightCore core_;
  double period_s_;
  std::uint64_t steps_ = 0;
  PlantState truth_at_step_;
  FaultSchedule faults_;
};

}  // namespace swarm::agent
