#include "swarm/agent/fleet_link.hpp"

namespace swarm::agent {

DdsLink::DdsLink(idl::Participant& participant, const PeerWatch& peers)
    : peers_(peers),
      telemetry_(participant.writer(participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic),
                                    "telemetry_writer")),
      status_(participant.writer(participant.topic<msg::StatusPubSubType>(idl::kStatusTopic), "status_writer")),
      ack_(participant.writer(participant.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic),
                              "command_writer")),
      commands_(participant.reader(participant.topic<msg::CommandPubSubType>(idl::kCommandTopic), "command_reader")),
      trajectories_(participant.reader(participant.topic<msg::TrajectoryPubSubType>(idl::kTrajectoryTopic),
                                       "trajectory_reader")),
      heartbeats_(participant.reader(participant.topic<msg::HeartbeatPubSubType>(idl::kHeartbeatTopic),
                                     "telemetry_reader")),
      truth_(participant.writer(participant.topic<msg::SimTruthPubSubType>(idl::kSimTruthTopic),
                                "telemetry_writer")) {}

}  // namespace swarm::agent
