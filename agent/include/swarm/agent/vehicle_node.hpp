// One simulated vehicle on DDS: its SimVehicle, the commands it receives (each executed once and
// acknowledged), its telemetry and its status heartbeat. DDS stays here; the vehicle loop
// (SimVehicle) and the flight core know nothing of it.
#pragma once

#include <cstdint>
#include <set>
#include <utility>

#include "swarm/agent/peer_watch.hpp"
#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class VehicleNode {
 public:
  // peers must be the listener of `participant` (it reports a duplicate id).
  VehicleNode(idl::Participant& participant, const PeerWatch& peers, const VehicleConfig& config,
              const fw::CoreTables& tables, std::uint16_t id, const Vec3& start,
              std::uint64_t seed);

  // Executes the commands that arrived, then flies control steps until simulated time t_s.
  void advance_to(double t_s);
  // Stamped with the simulated time of its control step and the wall clock of publication.
  void publish_telemetry();
  // Also asserts the vehicle's liveliness: call it from the control loop, never from elsewhere.
  void publish_status(std::uint64_t stamp_ns);

  std::uint16_t id() const { return id_; }
  // Another process flies with this id and was there first: this vehicle refuses to fly.
  bool duplicate() const { return peers_.duplicate(); }
  const SimVehicle& vehicle() const { return sim_; }

 private:
  void execute(const msg::Command& c);

  std::uint16_t id_;
  const PeerWatch& peers_;
  const VehicleConfig& config_;
  SimVehicle sim_;
  fw::ReferenceWindow hold_;  // tracking is not commanded yet: the core flies its own references
  std::uint64_t instance_;
  idl::dds::DataWriter* telemetry_;
  idl::dds::DataWriter* status_;
  idl::dds::DataWriter* ack_;
  idl::dds::DataReader* commands_;
  std::set<std::pair<std::uint64_t, std::uint32_t>> executed_;  // (issuer, sequence)
  std::uint32_t commands_executed_ = 0;
  std::uint32_t commands_refused_ = 0;
  std::uint64_t steps_ = 0;
  bool duplicate_reported_ = false;
  const fw::CoreOutput* last_ = nullptr;
};

}  // namespace swarm::agent
