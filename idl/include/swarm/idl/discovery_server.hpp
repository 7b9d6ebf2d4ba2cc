// A Fast DDS Discovery Server run inside a swarm process (`swarm-gs launch` with `discovery:
// server`): a participant in SERVER mode with the GUID prefix and port that its clients expect,
// on the swarm's transport. It is Fast DDS's own server, the one `fastdds discovery` runs; it only
// lives as long as the object.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <vector>

#include "swarm/idl/discovery.hpp"

namespace swarm::idl {

class DiscoveryServerParticipant {
 public:
  // Listens on `listen` (an address of this host) and, if `peers` are given, also connects to those
  // servers (so that two redundant servers share what they know). Throws DdsError naming the
  // server and its address when Fast DDS cannot start it (the port taken, the address not this
  // host's). listener (optional, must outlive the server) hears of its clients.
  DiscoveryServerParticipant(int domain, const DiscoveryServerAddress& listen,
                             const std::vector<DiscoveryServerAddress>& peers = {},
                             eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~DiscoveryServerParticipant();
  DiscoveryServerParticipant(const DiscoveryServerParticipant&) = delete;
  DiscoveryServerParticipant& operator=(const DiscoveryServerParticipant&) = delete;

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
};

}  // namespace swarm::idl
