// Shared by the radio reliability tests: the key, vehicle and session they use, and commands framed
// and authenticated as the bridge would send them.
#pragma once

#include "swarm/firmware/radio_reliability.hpp"

#include <cstdint>

namespace swarm::fw::reliability_test {

inline constexpr std::uint16_t kVehicle = 7;
inline constexpr std::uint32_t kSession = 1700000000u;  // a Unix-seconds epoch, as the bridge uses

inline MacKey test_key(std::uint8_t salt = 0) {
  MacKey k;
  for (int i = 0; i < kMacKeyBytes; ++i) k.bytes[i] = static_cast<std::uint8_t>(0x40 + i + salt);
  return k;
}

// One command as the bridge would frame it.
struct Command {
  std::uint32_t session = kSession;
  std::uint32_t sequence = 0;
  std::uint8_t payload[kMaxCommandPayloadBytes] = {};
  std::size_t length = 0;
  MacTag tag;
};

inline Command make_command(std::uint32_t sequence, std::uint32_t session = kSession,
                            const MacKey& key = test_key(), std::uint16_t vehicle = kVehicle) {
  Command c;
  c.session = session;
  c.sequence = sequence;
  c.length = 3;
  c.payload[0] = 0xc0;
  c.payload[1] = static_cast<std::uint8_t>(sequence);
  c.payload[2] = static_cast<std::uint8_t>(sequence >> 8);
  c.tag = compute_tag(key, MacDomain::kCommand, vehicle, session, sequence, c.payload, c.length);
  return c;
}

inline CommandVerdict deliver(CommandGate& gate, const Command& c) {
  return gate.check(c.session, c.sequence, c.payload, c.length, c.tag);
}

inline CommandGate make_gate(std::uint32_t floor = 0) {
  CommandGate g;
  g.init(test_key(), kVehicle, floor);
  return g;
}

}  // namespace swarm::fw::reliability_test
