#include "swarm/groundstation/heartbeat.hpp"

#include <chrono>

namespace swarm::gs {

namespace {
// Four a second: the vehicles hold after 1 s without one, so three may be lost.
constexpr auto kInterval = std::chrono::milliseconds(250);
}  // namespace

HeartbeatPublisher::HeartbeatPublisher(idl::Participant& participant)
    : writer_(participant.writer(participant.topic<msg::HeartbeatPubSubType>(idl::kHeartbeatTopic),
                                 "telemetry_writer")),
      issuer_(idl::random_instance()),
      thread_([this] { run(); }) {}

HeartbeatPublisher::~HeartbeatPublisher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void HeartbeatPublisher::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  std::uint32_t sequence = 0;
  while (!stop_) {
    msg::Heartbeat h;
    h.issuer(issuer_);
    h.sequence_number(++sequence);
    h.stamp_ns(idl::wall_clock_ns());
    // Best effort: a lost heartbeat is replaced by the next one.
    if (writer_->write(&h)) ++sent_;
    wake_.wait_for(lock, kInterval, [this] { return stop_; });
  }
}

}  // namespace swarm::gs
