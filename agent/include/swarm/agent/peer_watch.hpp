// Finds another vehicle process flying with the same id, from DDS participant discovery (which
// happens anyway, so it costs no traffic). Each vehicle's participant is named
// "swarm-agent <id> <start_ns>"; of two with one id, the one started later yields.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "swarm/idl/dds.hpp"

namespace swarm::agent {

class PeerWatch : public idl::dds::DomainParticipantListener {
 public:
  PeerWatch(std::uint16_t id, std::uint64_t start_ns) : id_(id), start_ns_(start_ns) {}
  // The name this vehicle's participant must carry.
  std::string participant_name() const;
  // True once an earlier process with this id has been seen.
  bool duplicate() const { return duplicate_.load(); }

  void on_participant_discovery(
      idl::dds::DomainParticipant* participant,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;

 private:
  std::uint16_t id_;
  std::uint64_t start_ns_;
  std::atomic<bool> duplicate_{false};
};

}  // namespace swarm::agent
