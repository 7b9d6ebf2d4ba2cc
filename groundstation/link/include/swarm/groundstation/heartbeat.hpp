// The ground station's heartbeat (topic swarm/heartbeat): while this object lives, a thread of its
// own writes one every 50 ms, so that a ground station busy planning or blocked on a slow call
// still counts as there, and one that dies (or is stopped) falls silent at once. Every Commander
// holds one: a swarm-gs that commands is what armed vehicles watch for (failsafe.link_hold_s).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "swarm/idl/dds.hpp"

namespace swarm::gs {

class HeartbeatPublisher {
 public:
  explicit HeartbeatPublisher(idl::Participant& participant);
  ~HeartbeatPublisher();
  HeartbeatPublisher(const HeartbeatPublisher&) = delete;
  HeartbeatPublisher& operator=(const HeartbeatPublisher&) = delete;

  std::uint32_t sent() const { return sent_.load(); }

 private:
  void run();

  idl::dds::DataWriter* writer_;
  std::uint64_t issuer_;
  std::atomic<std::uint32_t> sent_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace swarm::gs
