// How a fleet's vehicles reach the swarm: a DDS participant of their own (DdsLink). The fleet
// speaks the swarm's messages (idl/swarm_msgs.idl); a link only carries them. (A vehicle on an
// XBee radio runs the MCU's on-board code instead: radio_flight.hpp.)
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "swarm/agent/peer_watch.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class FleetLink {
 public:
  virtual ~FleetLink() = default;
  // Next command or trajectory that arrived for any vehicle of the fleet; false: none.
  virtual bool take_command(msg::Command& c) = 0;
  virtual bool take_trajectory(msg::Trajectory& t) = 0;
  // A ground station's heartbeat arrived (false: none since the last call).
  virtual bool take_heartbeat() = 0;
  virtual void send_ack(const msg::CommandAck& a) = 0;
  virtual void send_telemetry(const msg::Telemetry& t) = 0;
  virtual void send_status(const msg::Status& s) = 0;
  // Simulated truth is for tests and reports on the ground; a radio link does not carry it.
  virtual void send_truth(const msg::SimTruth& t) = 0;
  // Another vehicle flies this id.
  virtual bool duplicate(std::uint16_t id) const = 0;
  virtual msg::LinkKind kind() const = 0;
  // Samples the link could not send, by topic ("status": 3): nothing is dropped unsaid.
  virtual std::map<std::string, std::uint64_t> failed_writes() const { return {}; }
};

// The vehicles' own DDS participant. peers must be the participant's listener.
class DdsLink : public FleetLink {
 public:
  DdsLink(idl::Participant& participant, const PeerWatch& peers);
  bool take_command(msg::Command& c) override { return idl::take_next(commands_, c); }
  bool take_trajectory(msg::Trajectory& t) override { return idl::take_next(trajectories_, t); }
  bool take_heartbeat() override {
    msg::Heartbeat h;
    bool any = false;
    while (idl::take_next(heartbeats_, h)) any = true;
    return any;
  }
  void send_ack(const msg::CommandAck& a) override { send(ack_, &a, a.vehicle_id()); }
  void send_telemetry(const msg::Telemetry& t) override { send(telemetry_, &t, t.vehicle_id()); }
  void send_status(const msg::Status& s) override { send(status_, &s, s.vehicle_id()); }
  void send_truth(const msg::SimTruth& t) override { send(truth_, &t, t.vehicle_id()); }
  std::map<std::string, std::uint64_t> failed_writes() const override { return failed_; }
  bool duplicate(std::uint16_t id) const override { return peers_.duplicate(id); }
  msg::LinkKind kind() const override { return msg::LINK_DDS; }

 private:
  const PeerWatch& peers_;
  const std::vector<std::string> own_;  // the vehicles' partitions
  idl::dds::DataWriter* telemetry_;
  idl::dds::DataWriter* status_;
  idl::dds::DataWriter* ack_;
  idl::dds::DataReader* commands_;
  idl::dds::DataReader* trajectories_;
  idl::dds::DataReader* heartbeats_;
  idl::dds::DataWriter* truth_;
  void claim_ids(idl::Participant& participant);
  // Writes; a sample Fast DDS refuses (the instance limit, a full history) is counted under its
  // topic, and the first of each topic logged with the vehicle and the return code.
  void send(idl::dds::DataWriter* writer, const void* sample, std::uint16_t vehicle);
  std::map<std::string, std::uint64_t> failed_;
};

}  // namespace swarm::agent
