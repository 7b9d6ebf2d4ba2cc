#include "swarm/idl/participant_ports.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace swarm::idl {

std::pair<long, long> participant_ports(const eprosima::fastrtps::rtps::PortParameters& p,
                                        int domain, int id) {
  const long base = static_cast<long>(p.portBase) + static_cast<long>(p.domainIDGain) * domain;
  const long step = static_cast<long>(p.participantIDGain) * id;
  return {base + p.offsetd1 + step, base + p.offsetd3 + step};
}

bool multicast_port(const eprosima::fastrtps::rtps::PortParameters& p, long port) {
  const long from_base = port - static_cast<long>(p.portBase);
  if (from_base < 0 || p.domainIDGain == 0) return false;
  const long within = from_base % static_cast<long>(p.domainIDGain);
  return within == static_cast<long>(p.offsetd0) || within == static_cast<long>(p.offsetd2);
}

std::optional<int> first_free_participant_id(const eprosima::fastrtps::rtps::PortParameters& p,
                                             int domain, const std::function<bool(long)>& free) {
  for (int id = 0; id < kParticipantIds; ++id) {
    const auto [discovery, user] = participant_ports(p, domain, id);
    if (discovery <= 0 || user <= 0 || discovery > 65535 || user > 65535) break;
    if (multicast_port(p, discovery) || multicast_port(p, user)) continue;
    if (free(discovery) && free(user)) return id;
  }
  return std::nullopt;
}

bool udp_port_free(long port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return true;  // no socket to ask with: let Fast DDS find out
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  const bool bound = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return bound;
}

}  // namespace swarm::idl
