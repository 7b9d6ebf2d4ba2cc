// Waiting in a test for something another process does, without a fixed sleep.
#pragma once

#include <chrono>
#include <functional>
#include <thread>

namespace swarm::test {

// Polls pred every 20 ms until it holds or timeout_s passes; whether it held.
inline bool eventually(double timeout_s, const std::function<bool()>& pred) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

}  // namespace swarm::test
