// Sends commands to vehicles and collects their acknowledgements: one command per target, each
// answered once (accepted, or refused with the vehicle's reason), or not at all within the timeout.
// A command in flight is polled, so a caller with other work (the launcher) never blocks on it;
// send() is the blocking form for one-shot tools. A commander publishes the ground station's
// heartbeat for as long as it lives (heartbeat.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "swarm/groundstation/heartbeat.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs {

struct CommandOutcome {
  enum class Result { kAccepted, kRefused, kNoAnswer };
  std::uint16_t id = 0;
  Result result = Result::kNoAnswer;
  std::string reason;
  msg::FlightMode mode_after = msg::MODE_DISARMED;
  double answer_s = -1;  // from the command's first write to its answer [s]; -1 if unanswered
};

class Commander {
 public:
  explicit Commander(idl::Participant& participant);

  // Starts a command to every target; a command still in flight is abandoned (its targets are
  // not answered). Sending waits until the vehicles' command readers and ack writers are matched.
  void begin(const std::vector<std::uint16_t>& targets, msg::CommandKind kind, float altitude_m,
             std::chrono::milliseconds timeout);
  // Takes acknowledgements, repeats unanswered commands. True once every target has answered or
  // the timeout has passed (then outcomes() is final).
  bool poll();
  // One per target, in the order begin() was given them.
  std::vector<CommandOutcome> outcomes() const;

  // begin() and poll() until done.
  std::vector<CommandOutcome> send(const std::vector<std::uint16_t>& targets, msg::CommandKind kind,
                                   float altitude_m, std::chrono::milliseconds timeout);

 private:
  using clock = std::chrono::steady_clock;
  bool matched() const;

  HeartbeatPublisher heartbeat_;
  idl::dds::DataWriter* commands_;
  const idl::Participant& participant_;
  idl::dds::DataReader* acks_;
  std::uint64_t issuer_;
  std::uint32_t sequence_ = 0;
  // The command in flight, by sequence number.
  std::map<std::uint32_t, msg::Command> sent_;
  std::map<std::uint32_t, CommandOutcome> pending_;
  std::size_t answered_ = 0;
  bool written_ = false;
  clock::time_point deadline_{};
  clock::time_point next_repeat_{};
  clock::time_point written_at_{};
};

}  // namespace swarm::gs
