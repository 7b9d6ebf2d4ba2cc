#include "swarm/agent/peer_watch.hpp"

#include <algorithm>
#include <sstream>
#include "swarm/config/ids.hpp"

namespace swarm::agent {

PeerWatch::PeerWatch(std::vector<std::uint16_t> ids, std::uint64_t start_ns)
    : ids_([&] {
        std::sort(ids.begin(), ids.end());
        return ids;
      }()),
      start_ns_(start_ns) {}

std::string PeerWatch::participant_name() const {
  return "swarm-agent " + config::format_ids(ids_) + " " + std::to_string(start_ns_);
}

bool PeerWatch::duplicate(std::uint16_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return taken_.count(id) > 0;
}

void PeerWatch::on_participant_discovery(
    idl::dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  if (info.status != Info::DISCOVERED_PARTICIPANT) return;
  std::istringstream name(info.info.m_participantName.to_string());
  std::string tool, ids;
  std::uint64_t start = 0;
  if (!(name >> tool >> ids >> start) || tool != "swarm-agent" || start >= start_ns_) return;
  std::vector<std::uint16_t> theirs;
  try {
    theirs = config::parse_ids(ids);
  } catch (const std::invalid_argument&) {
    return;  // not a vehicle process of ours
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::uint16_t id : theirs) {
    if (std::binary_search(ids_.begin(), ids_.end(), id)) taken_.insert(id);
  }
}

}  // namespace swarm::agent
