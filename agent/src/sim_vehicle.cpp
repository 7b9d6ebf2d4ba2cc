#include "swarm/agent/sim_vehicle.hpp"

namespace swarm::agent {

namespace {
PlantState initial_state(const PlantConfig& plant, const Vec3& start, fw::FlightMode mode) {
  if (fw::FlightModeMachine(mode).airborne()) return Plant::hovering(plant, start);
  PlantState s;
  s.position_m = start;
  return s;
}
}  // namespace

SimVehicle::SimVehicle(const VehicleConfig& config, const fw::CoreTables& tables, const Vec3& start,
                       fw::FlightMode initial, std::uint64_t seed)
    : config_(config),
      plant_(config.plant, initial_state(config.plant, start, initial)),
      sensors_(config.sensors, seed),
      period_s_(config.core.period_s) {
  const fw::Real position[fw::kAxes] = {static_cast<fw::Real>(start[0]),
                                        static_cast<fw::Real>(start[1]),
                                        static_cast<fw::Real>(start[2])};
  core_.init(&config_.core, &tables, position, initial);
  truth_at_step_ = plant_.state();
}

const fw::CoreOutput& SimVehicle::step(const fw::ReferenceWindow& trajectory,
                                       const Environment& env) {
  if (!faults_.empty()) sensors_.set_faults(faults_.sensors_at(time_s()));
  sensors_.observe(time_s(), plant_.state());
  const fw::CoreOutput& out = core_.step(sensors_.collect(time_s()), trajectory);
  PlantInput input;
  input.x_input = out.input[0];
  input.y_input = out.input[1];
  input.thrust_input = out.input[2];
  input.yaw_rate_rad_s = out.yaw_rate_rad_s;
  truth_at_step_ = plant_.state();
  plant_.step(input, faults_.empty() ? env : faults_.environment_at(time_s(), env), period_s_);
  ++steps_;
  return out;
}

}  // namespace swarm::agent
