// The unicast ports of the participants of one host and domain, planned instead of left to Fast
// DDS. Fast DDS 2.9 gives a participant id i the ports 7410 + 250 d + 2i (discovery) and one above
// (user data), and while they are taken tries the next id, 100 times: the 102nd participant of a
// host finds none, logs nothing and is never discovered. Every swarm participant takes the first
// id whose two ports are free, among kParticipantIds, skipping the ids whose ports are a domain's
// multicast discovery ports (7650 and 7651 are domain 1's, i = 120 of domain 0): a participant
// there would keep that domain from starting on the host.
#pragma once

#include <functional>
#include <optional>
#include <utility>

#include <fastdds/rtps/common/PortParameters.h>

namespace swarm::idl {

// How many participant ids a host and domain offer a swarm participant (one of them skipped).
inline constexpr int kParticipantIds = 241;

// The discovery (metatraffic) and user-data unicast ports of participant id `id` on `domain`.
std::pair<long, long> participant_ports(const eprosima::fastrtps::rtps::PortParameters& p,
                                        int domain, int id);

// Whether `port` is some domain's multicast discovery or user-data port.
bool multicast_port(const eprosima::fastrtps::rtps::PortParameters& p, long port);

// The first id in [0, kParticipantIds) whose two ports are valid, no domain's multicast ports, and
// free (as `free` says); nullopt if none is.
std::optional<int> first_free_participant_id(const eprosima::fastrtps::rtps::PortParameters& p,
                                             int domain, const std::function<bool(long)>& free);

// Whether a UDP socket could bind `port` on every address now (nobody holds it, shared or not).
bool udp_port_free(long port);

}  // namespace swarm::idl
