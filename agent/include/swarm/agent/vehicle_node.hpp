// One simulated vehicle on DDS: its SimVehicle, the commands it receives (each executed once and
// acknowledged), its telemetry and its status heartbeat. DDS stays here; the vehicle loop
// (SimVehicle) and the flight core know nothing of it.
#pragma once

#include <cstdint>
#include <set>
#include <utility>

#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class VehicleNode {
 public:
  VehicleNode(idl::Participant& participant, const VehicleConfig& config,
              const fw::CoreTables& tables, std::uint16_t id, const Vec3& start,
              std::uint64_t seed);

  // Executes the commands that arrived, then flies control steps until simulated time t_s.
  void advance_to(double t_s);
  void publish_telemetry(std::uint64_t stamp_ns);
  // Also asserts the vehicle's liveliness: call it from the control loop, never from elsewhere.
  void publish_status(std::uint64_t stamp_ns);

  std::uint16_t id() const { return id_; }
  // Another process flies with this id and was there first: this vehicle refuses to fly.
  bool duplicate() const { return duplicate_of_ != 0; }
  const SimVehicle& vehicle() const { return sim_; }

 private:
  void execute(const msg::Command& c);
  void check_duplicates();

  std::uint16_t id_;
  const VehicleConfig& config_;
  SimVehicle sim_;
  fw::ReferenceWindow hold_;  // tracking is not commanded yet: the core flies its own references
  std::uint64_t instance_;
  idl::dds::DataWriter* telemetry_;
  idl::dds::DataWriter* status_;
  idl::dds::DataWriter* ack_;
  idl::dds::DataReader* commands_;
  idl::dds::DataReader* peers_;  // status of every vehicle, to find another with this id
  std::uint64_t duplicate_of_ = 0;  // instance of the vehicle that holds this id
  std::set<std::pair<std::uint64_t, std::uint32_t>> executed_;  // (issuer, sequence)
  std::uint32_t commands_executed_ = 0;
  std::uint32_t commands_refused_ = 0;
  std::uint64_t steps_ = 0;
  const fw::CoreOutput* last_ = nullptr;
};

}  // namespace swarm::agent
