// Sends commands to vehicles and collects their acknowledgements: one command per target, each
// answered once (accepted, or refused with the vehicle's reason), or not at all within the timeout.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "swarm/idl/dds.hpp"

namespace swarm::gs {

struct CommandOutcome {
  enum class Result { kAccepted, kRefused, kNoAnswer };
  std::uint16_t id = 0;
  Result result = Result::kNoAnswer;
  std::string reason;
  msg::FlightMode mode_after = msg::MODE_DISARMED;
};

class Commander {
 public:
  explicit Commander(idl::Participant& participant);
  // Waits (up to timeout) until the vehicles' command readers and ack writers are matched, sends
  // the command to every target and waits for all acknowledgements.
  std::vector<CommandOutcome> send(const std::vector<std::uint16_t>& targets, msg::CommandKind kind,
                                   float altitude_m, std::chrono::milliseconds timeout);

 private:
  idl::dds::DataWriter* commands_;
  idl::dds::DataReader* acks_;
  std::uint64_t issuer_;
  std::uint32_t sequence_ = 0;
};

}  // namespace swarm::gs
