#include "swarm/groundstation/commander.hpp"

#include <map>
#include <random>
#include <stdexcept>
#include <thread>

namespace swarm::gs {

Commander::Commander(idl::Participant& p)
    : issuer_(std::random_device{}() * 0x100000001ULL ^ std::random_device{}()) {
  commands_ = p.writer(p.topic<msg::CommandPubSubType>(idl::kCommandTopic), "command_writer");
  acks_ = p.reader(p.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic), "command_reader");
}

std::vector<CommandOutcome> Commander::send(const std::vector<std::uint16_t>& targets,
                                            msg::CommandKind kind, float altitude_m,
                                            std::chrono::milliseconds timeout) {
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + timeout;
  // A reliable volatile writer delivers only to readers matched when it writes.
  const auto wanted = static_cast<int>(targets.size());
  while (clock::now() < deadline) {
    idl::dds::PublicationMatchedStatus pub;
    idl::dds::SubscriptionMatchedStatus sub;
    commands_->get_publication_matched_status(pub);
    acks_->get_subscription_matched_status(sub);
    if (pub.current_count >= wanted && sub.current_count >= wanted) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::map<std::uint32_t, CommandOutcome> pending;  // by sequence number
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
    commands_->write(&c);
  }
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
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<CommandOutcome> out;
  for (auto& [seq, o] : pending) out.push_back(o);
  return out;
}

std::vector<std::uint16_t> parse_agents(const std::string& text) {
  if (text == "all") return {};
  std::vector<std::uint16_t> ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto number = [&](const std::string& s) {
      std::size_t used = 0;
      long v = -1;
      try {
        v = std::stol(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != s.size() || v < 1 || v > 65535) {
        throw std::invalid_argument("'" + part + "' is not a vehicle id or range (1-65535)");
      }
      return static_cast<std::uint16_t>(v);
    };
    const std::size_t dash = part.find('-');
    if (dash == std::string::npos) {
      ids.push_back(number(part));
    } else {
      const std::uint16_t lo = number(part.substr(0, dash)), hi = number(part.substr(dash + 1));
      if (hi < lo) throw std::invalid_argument("range '" + part + "' runs backwards");
      for (unsigned i = lo; i <= hi; ++i) ids.push_back(static_cast<std::uint16_t>(i));
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return ids;
}

}  // namespace swarm::gs
