// A vehicle's identity on the radio and where it stands, kept apart from the image: one image
// serves every vehicle of a type, and each board's programmer writes this record into the last
// flash sector (0x080E0000 on the STM32F405/415) beside it: `swarm-agent provision` writes it from
// configs/radios.yaml, and swarm-gs launch loads it into QEMU's flash the same way. The start is
// the origin of the vehicle's dead reckoning: a flow-only vehicle knows where it is only relative to
// where it was switched on, so the pad it stands on in the swarm's frame is part of its set-up.
//
// 48 bytes, little-endian:
//   [0..3]   magic "SWPR"   [4] layout version (1)   [5] XBee API mode (1 or 2)
//   [6..7]   radio vehicle id (1..65535)
//   [8..23]  the vehicle's MAC key (radio_auth.hpp)
//   [24..35] start position x, y, z (f32, m, world frame; finite, within +-65 m)
//   [36..43] reserved, zero
//   [44..47] CRC-32 of bytes 0..43
// Erased flash (all 0xFF) is "not provisioned"; anything else that does not check is "corrupt".
#pragma once

#include <cstddef>
#include <cstdint>

#include "swarm/firmware/radio_auth.hpp"
#include "swarm/firmware/types.hpp"
#include "swarm/firmware/xbee_frame.hpp"

namespace swarm::fw {

inline constexpr std::size_t kProvisioningBytes = 48;
inline constexpr std::uint8_t kProvisioningVersion = 1;

struct Provisioning {
  std::uint16_t vehicle_id = 0;
  XbeeApiMode api_mode = kDefaultApiMode;
  MacKey key;
  Real start_m[kAxes] = {0, 0, 0};
};

enum class ProvisioningError : std::uint8_t {
  kOk,
  kErased,  // every byte 0xFF: nobody wrote a record
  kBadMagic,
  kBadVersion,
  kBadChecksum,
  kOutOfRange,  // id 0, an API mode other than 1 or 2, a start not finite or too far, reserved set
};
// "ok", "not provisioned (erased)", "bad magic", "bad version", "bad checksum", "out of range".
const char* to_string(ProvisioningError e);

// 0 if p cannot be written (id 0, a start not finite or beyond 65 m) or capacity is short.
std::size_t encode(const Provisioning& p, std::uint8_t* out, std::size_t capacity);
ProvisioningError decode_provisioning(const std::uint8_t* bytes, std::size_t length,
                                      Provisioning& out);

}  // namespace swarm::fw
