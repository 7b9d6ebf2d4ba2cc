// The QP corpus in the binary form the MCU self-test reads over semihosting (written on the host by
// bench/qp_corpus_pack from tests/firmware/data/qp_corpus.txt). Little-endian, float32:
//   u32 magic kMagic, u32 n (= kBlocks), u32 kinds, u32 instances
//   per kind:     f32 H[n*n] (row-major), f32 lo[n], f32 hi[n]
//   per instance: u32 kind, f32 c[n], f32 warm[n]
#pragma once

#include <cstdint>

namespace swarm::mcu::qp_image {

inline constexpr std::uint32_t kMagic = 0x50515753;  // "SWQP"
inline constexpr std::uint32_t kMaxKinds = 4;

}  // namespace swarm::mcu::qp_image
