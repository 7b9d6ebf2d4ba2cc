// The simulated vehicles of one process on DDS: each a SimVehicle of its own, all sharing the
// process's participant and its writers (telemetry, status, acknowledgements are keyed by vehicle
// id) and one command reader that dispatches by target. Each command is executed once and
// acknowledged. DDS stays here; the vehicle loop and the flight core know nothing of it.
#pragma once

#include <cstdint>
#include <memory>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

#include "swarm/agent/peer_watch.hpp"
#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class Fleet {
 public:
  // peers must be the listener of `participant` (it reports ids flown elsewhere). Vehicle k flies
  // ids[k] from starts[k].
  Fleet(idl::Participant& participant, const PeerWatch& peers, const VehicleConfig& config,
        const fw::CoreTables& tables, const std::vector<std::uint16_t>& ids,
        const std::vector<Vec3>& starts, std::uint64_t seed);

  // Executes the commands that arrived, then flies every vehicle until simulated time t_s.
  void advance_to(double t_s);
  // Stamped with the simulated time of the last control step and the wall clock of publication.
  void publish_telemetry();
  // Also asserts liveliness: call it from the control loop, never from elsewhere.
  void publish_status(std::uint64_t stamp_ns);

  std::size_t size() const { return members_.size(); }

 private:
  struct Member {
    std::uint16_t id;
    std::unique_ptr<SimVehicle> sim;
    fw::ReferenceWindow hold;  // tracking is not commanded yet: the core flies its own references
    const fw::CoreOutput* last = nullptr;
    std::uint32_t executed = 0;
    std::uint32_t refused = 0;
    bool duplicate_reported = false;
  };
  void execute(Member& m, const msg::Command& c);

  const PeerWatch& peers_;
  const VehicleConfig& config_;
  std::vector<Member> members_;
  std::uint64_t instance_;
  idl::dds::DataWriter* telemetry_;
  idl::dds::DataWriter* status_;
  idl::dds::DataWriter* ack_;
  idl::dds::DataReader* commands_;
  // Acknowledgement of every command executed, by (id, issuer, sequence): a repeated command is
  // not executed again, its acknowledgement is sent again.
  std::map<std::tuple<std::uint16_t, std::uint64_t, std::uint32_t>, msg::CommandAck> executed_;
};

}  // namespace swarm::agent
