// A vehicle file as the firmware image compiles it in: the flight core's configuration, read on the
// host by the same reader as every simulated vehicle's, written as C++ (swarm-agent vehicle --header)
// in the order of fw::visit_fields, and the same values as JSON for the test that compares them with
// what the image prints at boot.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "swarm/agent/vehicle_config.hpp"

namespace swarm::agent {

// "section.key" for a scalar, "section.key[i]" for an array's entry (fw::visit_fields' names).
std::string field_name(const char* section, const char* key, int index);

// The core's configuration, every field by its field_name: numbers (booleans as true/false, the
// controller as "mpc"/"pid"); each float printed so that it reads back as the same float.
nlohmann::json core_config_json(const fw::CoreConfig& c);

// A header defining swarm::vehicle::kName and swarm::vehicle::kCore (a constexpr fw::CoreConfig
// loaded from the exact float values).
std::string core_config_header(const VehicleConfig& v);

// A header defining swarm::vehicle::kPlant, the simulated airframe (agent::PlantConfig), for the
// images that fly against a plant compiled into them (the MCU self-test).
std::string plant_config_header(const VehicleConfig& v);

}  // namespace swarm::agent
