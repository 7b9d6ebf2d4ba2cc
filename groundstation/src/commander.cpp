#include "swarm/groundstation/commander.hpp"

#include <map>
#include <thread>

namespace swarm::gs {

Commander::Commander(idl::Participant& p)
    : issuer_(idl::random_instance()) {
  commands_ = p.writer(p.topic<msg::CommandPubSubType>(idl::kCommandTopic), "command_writer");
  acks_ = p.reader(p.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic), "command_reader");
}

std::vector<CommandOutcome> Commander::send(const std::vector<std::uint16_t>& targets,
                                            msg::CommandKind kind, float altitude_m,
                                            std::chrono::milliseconds timeout) {
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + timeout;
  // A reliable volatile writer delivers only to readers matched when it writes, and one vehicle
  // process may hold many targets: wait for a first match, then repeat unanswered commands until
  // they are answered. Vehicles execute a repeated command once and repeat its acknowledgement.
  while (clock::now() < deadline) {
    idl::dds::PublicationMatchedStatus pub;
    idl::dds::SubscriptionMatchedStatus sub;
    commands_->get_publication_matched_status(pub);
    acks_->get_subscription_matched_status(sub);
    if (pub.current_count > 0 && sub.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::map<std::uint32_t, CommandOutcome> pending;  // by sequence number
  std::map<std::uint32_t, msg::Command> sent;
  for (std::uint16_t id : targets) {
    msg::Command c;
    c.target_id(id);
    c.issuer(issuer_);
    c.sequence_number(++sequence_);
    c.kind(kind);
    c.altitude_m(altitude_m);
    CommandOutcome o;
    o.id = id;
    pending[c.sequence_number()] = o;
    sent[c.sequence_number()] = c;
    commands_->write(&c);
  }
  constexpr auto kRepeat = std::chrono::milliseconds(300);
  auto next_repeat = clock::now() + kRepeat;
  std::size_t answered = 0;
  while (answered < pending.size() && clock::now() < deadline) {
    msg::CommandAck ack;
    while (idl::take_next(acks_, ack)) {
      if (ack.issuer() != issuer_) continue;
      auto it = pending.find(ack.sequence_number());
      if (it == pending.end() || it->second.id != ack.vehicle_id() ||
          it->second.result != CommandOutcome::Result::kNoAnswer) {
        continue;
      }
      it->second.result = ack.accepted() ? CommandOutcome::Result::kAccepted
                                         : CommandOutcome::Result::kRefused;
      it->second.reason = ack.reason();
      it->second.mode_after = ack.mode_after();
      ++answered;
    }
    if (clock::now() >= next_repeat) {
      for (auto& [seq, o] : pending) {
        if (o.result == CommandOutcome::Result::kNoAnswer) commands_->write(&sent[seq]);
      }
      next_repeat = clock::now() + kRepeat;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<CommandOutcome> out;
  for (auto& [seq, o] : pending) out.push_back(o);
  return out;
}

}  // namespace swarm::gs
