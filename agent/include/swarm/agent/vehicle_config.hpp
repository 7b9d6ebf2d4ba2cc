// A vehicle type from its YAML file (configs/vehicles/*.yaml): the flight core's configuration and
// the simulated plant and sensors that stand in for the real airframe.
#pragma once

#include <string>

#include "swarm/idl/config_reader.hpp"
#include "swarm/agent/plant.hpp"
#include "swarm/agent/sensors.hpp"
#include "swarm/firmware/flight_core.hpp"

namespace swarm::agent {

// What the vehicle accepts to fly, beyond the governor's speed limits (which live in the core).
struct FlightEnvelope {
  double acceleration_m_s2 = 0.5;  // per axis
  Vec3 volume_min_m{-20, -20, 0};  // world frame
  Vec3 volume_max_m{20, 20, 3.5};
};

// What the vehicle sends over an XBee radio (swarm-agent run --link xbee): the link is shared by
// the whole swarm, so each vehicle keeps to a budget; acknowledgements go first, then status, and
// telemetry takes what is left, up to its own rate.
struct RadioBudget {
  double budget_bps = 1000;        // API frames written to the module, framing included
  double telemetry_max_hz = 5;
  double status_interval_s = 5;    // a change (mode, health, plan) goes out at once
};

struct VehicleConfig {
  std::string name;
  std::string source;  // file it came from
  fw::CoreConfig core;
  FlightEnvelope envelope;
  RadioBudget radio;
  PlantConfig plant;
  SensorConfig sensors;
};

// Reads a vehicle file; throws idl::ConfigError naming file, line and key for anything wrong.
VehicleConfig load_vehicle(const std::string& path);
// Reads the vehicle keys from an already opened mapping (does not call finish()).
VehicleConfig read_vehicle(const idl::ConfigNode& root);

// The flight core tables for a vehicle; throws idl::ConfigError if the MPC cannot be built.
void build_tables(const VehicleConfig& vehicle, fw::CoreTables& tables);

}  // namespace swarm::agent
