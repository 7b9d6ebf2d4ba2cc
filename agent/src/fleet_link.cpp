#include "swarm/agent/fleet_link.hpp"

#include <spdlog/spdlog.h>

namespace swarm::agent {

// What the vehicles publish, and the commands and plans they read, are in their own partitions:
// under DDS Security that is all their identity may do.
DdsLink::DdsLink(idl::Participant& participant, const PeerWatch& peers)
    : peers_(peers),
      own_(idl::vehicle_partitions(peers.ids())),
      telemetry_(
          participant.writer(participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic),
                             "telemetry_writer", nullptr, own_)),
      status_(participant.writer(participant.topic<msg::StatusPubSubType>(idl::kStatusTopic),
                                 "status_writer", nullptr, own_)),
      ack_(participant.writer(participant.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic),
                              "command_writer", nullptr, own_)),
      commands_(participant.reader(participant.topic<msg::CommandPubSubType>(idl::kCommandTopic),
                                   "command_reader", nullptr, own_)),
      trajectories_(
          participant.reader(participant.topic<msg::TrajectoryPubSubType>(idl::kTrajectoryTopic),
                             "trajectory_reader", nullptr, own_)),
      heartbeats_(participant.reader(
          participant.topic<msg::HeartbeatPubSubType>(idl::kHeartbeatTopic), "telemetry_reader")),
      truth_(participant.writer(participant.topic<msg::SimTruthPubSubType>(idl::kSimTruthTopic),
                                "telemetry_writer", nullptr, own_)) {
  if (participant.behind_server()) claim_ids(participant);
}

void DdsLink::send(idl::dds::DataWriter* writer, const void* sample, std::uint16_t vehicle) {
  const ReturnCode_t rc = writer->write(const_cast<void*>(sample), idl::dds::HANDLE_NIL);
  if (rc == ReturnCode_t::RETCODE_OK) return;
  const std::string topic = writer->get_topic()->get_name();
  if (failed_[topic]++ == 0) {
    spdlog::error(
        "{}: Fast DDS refused the sample of vehicle {} (return code {}{}); counting those that "
        "follow",
        topic, vehicle, rc(),
        rc == ReturnCode_t::RETCODE_TIMEOUT ? ": its history is full, or the topic holds its most "
                                              "instances (max_instances of the QoS profile)"
                                            : "");
  }
}

// Behind a Discovery Server a client hears only of participants that have a reader of a topic it
// writes, or a writer of one it reads; no topic has a vehicle on both sides, so two processes
// flying one id would never hear of each other. A topic per id, written and read by whoever flies
// it, makes the server introduce exactly those, and PeerWatch refuses as with simple discovery.
// Nothing is ever written on it: the endpoints alone do the work.
void DdsLink::claim_ids(idl::Participant& participant) {
  for (std::uint16_t id : peers_.ids()) {
    const std::vector<std::string> own{idl::vehicle_partition(id)};
    idl::dds::Topic* claim = participant.topic<msg::HeartbeatPubSubType>(idl::claim_topic(id));
    participant.writer(claim, "telemetry_writer", nullptr, own);
    participant.reader(claim, "telemetry_reader", nullptr, own);
  }
}

}  // namespace swarm::agent
