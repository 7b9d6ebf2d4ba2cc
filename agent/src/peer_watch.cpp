#include "swarm/agent/peer_watch.hpp"

#include <sstream>

namespace swarm::agent {

std::string PeerWatch::participant_name() const {
  return "swarm-agent " + std::to_string(id_) + " " + std::to_string(start_ns_);
}

void PeerWatch::on_participant_discovery(
    idl::dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  if (info.status != Info::DISCOVERED_PARTICIPANT) return;
  std::istringstream name(info.info.m_participantName.to_string());
  std::string tool;
  unsigned id = 0;
  std::uint64_t start = 0;
  if (!(name >> tool >> id >> start) || tool != "swarm-agent" || id != id_) return;
  if (start < start_ns_) duplicate_ = true;
}

}  // namespace swarm::agent
