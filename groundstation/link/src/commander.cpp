#include "swarm/groundstation/commander.hpp"
#include "swarm/stamp/stamps.hpp"

#include <thread>

namespace swarm::gs {

namespace {
// A vehicle that missed a command (it was not matched yet, or a sample was lost) gets it again.
constexpr auto kRepeat = std::chrono::milliseconds(300);
}  // namespace

Commander::Commander(idl::Participant& p)
    : heartbeat_(p), participant_(p), issuer_(stamp::random_instance()) {
  commands_ = p.writer(p.topic<msg::CommandPubSubType>(idl::kCommandTopic), "command_writer",
                       nullptr, {idl::kEveryVehicle});
  acks_ = p.reader(p.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic), "command_reader");
}

bool Commander::matched() const {
  idl::dds::PublicationMatchedStatus pub;
  idl::dds::SubscriptionMatchedStatus sub;
  commands_->get_publication_matched_status(pub);
  acks_->get_subscription_matched_status(sub);
  return pub.current_count > 0 && sub.current_count > 0;
}

void Commander::begin(const std::vector<std::uint16_t>& targets, msg::CommandKind kind,
                      float altitude_m, std::chrono::milliseconds timeout) {
  sent_.clear();
  pending_.clear();
  answered_ = 0;
  written_ = false;
  deadline_ = clock::now() + timeout;
  for (std::uint16_t id : targets) {
    msg::Command c;
    c.target_id(id);
    c.issuer(issuer_);
    c.sequence_number(++sequence_);
    c.kind(kind);
    c.altitude_m(altitude_m);
    CommandOutcome o;
    o.id = id;
    pending_[c.sequence_number()] = o;
    sent_[c.sequence_number()] = c;
  }
}

bool Commander::poll() {
  if (answered_ == pending_.size()) return true;
  // A reliable volatile writer delivers only to readers matched when it writes, and one vehicle
  // process may hold many targets: write once a first vehicle is matched, then repeat unanswered
  // commands until they are answered. Vehicles execute a repeated command once and repeat its
  // acknowledgement.
  if (!written_) {
    if (!matched()) return clock::now() >= deadline_;
    written_at_ = clock::now();
    for (auto& [seq, c] : sent_) commands_->write(&c);
    written_ = true;
    next_repeat_ = clock::now() + kRepeat;
  }
  msg::CommandAck ack;
  idl::dds::SampleInfo info;
  while (idl::take_next(acks_, ack, &info)) {
    if (ack.issuer() != issuer_ || !participant_.speaks_for(info, ack.vehicle_id())) continue;
    auto it = pending_.find(ack.sequence_number());
    if (it == pending_.end() || it->second.id != ack.vehicle_id() ||
        it->second.result != CommandOutcome::Result::kNoAnswer) {
      continue;
    }
    it->second.result =
        ack.accepted() ? CommandOutcome::Result::kAccepted : CommandOutcome::Result::kRefused;
    it->second.reason = ack.reason();
    it->second.mode_after = ack.mode_after();
    it->second.answer_s = std::chrono::duration<double>(clock::now() - written_at_).count();
    ++answered_;
  }
  if (answered_ == pending_.size()) return true;
  if (clock::now() >= next_repeat_) {
    for (auto& [seq, o] : pending_) {
      if (o.result == CommandOutcome::Result::kNoAnswer) commands_->write(&sent_[seq]);
    }
    next_repeat_ = clock::now() + kRepeat;
  }
  return clock::now() >= deadline_;
}

std::vector<CommandOutcome> Commander::outcomes() const {
  std::vector<CommandOutcome> out;
  for (const auto& [seq, o] : pending_) out.push_back(o);
  return out;
}

std::vector<CommandOutcome> Commander::send(const std::vector<std::uint16_t>& targets,
                                            msg::CommandKind kind, float altitude_m,
                                            std::chrono::milliseconds timeout) {
  begin(targets, kind, altitude_m, timeout);
  while (!poll()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return outcomes();
}

}  // namespace swarm::gs
