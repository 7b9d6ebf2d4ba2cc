// What the MCAP writer and reader share: the record opcodes and magic of the format (spec
// "Records"), and the CRC-32 it uses. Internal to the swarm_mcap library.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "swarm/firmware/crc32.hpp"

namespace swarm::mcap::format {

constexpr std::uint8_t kHeader = 0x01;
constexpr std::uint8_t kFooter = 0x02;
constexpr std::uint8_t kSchema = 0x03;
constexpr std::uint8_t kChannel = 0x04;
constexpr std::uint8_t kMessage = 0x05;
constexpr std::uint8_t kChunk = 0x06;
constexpr std::uint8_t kMessageIndex = 0x07;
constexpr std::uint8_t kChunkIndex = 0x08;
constexpr std::uint8_t kStatistics = 0x0B;
constexpr std::uint8_t kSummaryOffset = 0x0E;
constexpr std::uint8_t kDataEnd = 0x0F;

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

// CRC-32 as the format has it (zlib's): the core's, the one implementation of it.
using fw::crc32_update;

}  // namespace swarm::mcap::format
