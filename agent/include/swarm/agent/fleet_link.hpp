// How a fleet's vehicles reach the swarm: a DDS participant of their own (DdsLink). The fleet
// speaks the swarm's messages (idl/swarm_msgs.idl); a link only carries them. (A vehicle on an
// XBee radio runs the MCU's on-board code instead: radio_flight.hpp.)
#pragma once

#include <cstdint>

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
  void send_ack(const msg::CommandAck& a) override {
    ack_->write(const_cast<msg::CommandAck*>(&a));
  }
  void send_telemetry(const msg::Telemetry& t) override {
    telemetry_->write(const_cast<msg::Telemetry*>(&t));
  }
  void send_status(const msg::Status& s) override { status_->write(const_cast<msg::Status*>(&s)); }
  void send_truth(const msg::SimTruth& t) override {
    truth_->write(const_cast<msg::SimTruth*>(&t));
  }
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
};

}  // namespace swarm::agent
