// Shared by the XBee frame tests: Digi's published example frames, a small reference encoder
// written from the reference text (/work/shared/reference/xbee-api-frames.md) rather than by the
// code under test, and byte-vector wrappers around the codec and the streaming decoder.
#pragma once

#include "swarm/firmware/xbee_frame.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace swarm::fw::xbee_test {

using Bytes = std::vector<std::uint8_t>;

inline constexpr XbeeApiMode kAp1 = XbeeApiMode::kUnescaped;
inline constexpr XbeeApiMode kAp2 = XbeeApiMode::kEscaped;
inline constexpr std::uint8_t kReserved[] = {0x7E, 0x7D, 0x11, 0x13};

// Published example frames (AP=1 unless named otherwise).
inline const Bytes kTxRequest = {0x7E, 0x00, 0x16, 0x10, 0x01, 0x00, 0x13, 0xA2, 0x00,
                                 0x40, 0x0A, 0x01, 0x27, 0xFF, 0xFE, 0x00, 0x00, 0x54,
                                 0x78, 0x44, 0x61, 0x74, 0x61, 0x30, 0x41, 0x13};
inline const Bytes kRxPacket = {0x7E, 0x00, 0x12, 0x90, 0x00, 0x13, 0xA2, 0x00, 0x40, 0x52, 0x2B,
                                0xAA, 0x7D, 0x84, 0x01, 0x52, 0x78, 0x44, 0x61, 0x74, 0x61, 0x0D};
inline const Bytes kAtResponse = {0x7E, 0x00, 0x05, 0x88, 0x01, 0x42, 0x44, 0x00, 0xF0};
inline const Bytes kTxStatus = {0x7E, 0x00, 0x07, 0x8B, 0x01, 0x7D, 0x84, 0x00, 0x00, 0x01, 0x71};
inline const Bytes kTxStatusAp2 = {0x7E, 0x00, 0x07, 0x8B, 0x01, 0x7D,
                                   0x5D, 0x84, 0x00, 0x00, 0x01, 0x71};

// Frame data of an AP=1 wire frame: between the length and the checksum.
inline Bytes data_of(const Bytes& ap1_wire) {
  return Bytes(ap1_wire.begin() + 3, ap1_wire.end() - 1);
}

inline Bytes prefix(const Bytes& bytes, std::size_t count) {
  return Bytes(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(count));
}

inline Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Reference encoder from the reference text; the length field and checksum can be overridden to
// build malformed frames.
inline Bytes reference_wire(XbeeApiMode mode, const Bytes& data,
                            std::optional<unsigned> length = {},
                            std::optional<std::uint8_t> checksum = {}) {
  unsigned sum = 0;
  for (std::uint8_t b : data) sum += b;
  const unsigned len = length.value_or(static_cast<unsigned>(data.size()));
  Bytes unescaped = {static_cast<std::uint8_t>(len >> 8), static_cast<std::uint8_t>(len & 0xFF)};
  unescaped.insert(unescaped.end(), data.begin(), data.end());
  unescaped.push_back(checksum.value_or(static_cast<std::uint8_t>(0xFF - (sum & 0xFF))));
  Bytes out = {0x7E};
  for (std::uint8_t b : unescaped) {
    if (mode == kAp2 && (b == 0x7E || b == 0x7D || b == 0x11 || b == 0x13)) {
      out.push_back(0x7D);
      out.push_back(static_cast<std::uint8_t>(b ^ 0x20));
    } else {
      out.push_back(b);
    }
  }
  return out;
}

inline Bytes encode(XbeeApiMode mode, const Bytes& data) {
  std::uint8_t out[kXbeeMaxEncodedFrame];
  const std::size_t n = xbee_encode(mode, data.data(), data.size(), out, sizeof out);
  return Bytes(out, out + n);
}

template <typename Frame>
inline Bytes build(const Frame& frame) {
  std::uint8_t out[kXbeeMaxFrameData];
  const std::size_t n = xbee_build(frame, out, sizeof out);
  return Bytes(out, out + n);
}

inline std::vector<Bytes> feed(XbeeDecoder& decoder, const Bytes& wire) {
  std::vector<Bytes> frames;
  for (std::uint8_t b : wire) {
    if (decoder.push(b) == XbeePush::kFrame) {
      EXPECT_GT(decoder.frame_length(), 0u);
      EXPECT_LE(decoder.frame_length(), kXbeeMaxFrameData);
      frames.emplace_back(decoder.frame_data(), decoder.frame_data() + decoder.frame_length());
    } else {
      EXPECT_EQ(decoder.frame_length(), 0u);
      EXPECT_EQ(decoder.frame_data(), nullptr);
    }
  }
  return frames;
}

inline Bytes current_frame(const XbeeDecoder& decoder) {
  return Bytes(decoder.frame_data(), decoder.frame_data() + decoder.frame_length());
}

// For frames that must come out on their last byte and not before.
inline void push_all_but_last(XbeeDecoder& decoder, const Bytes& wire) {
  for (std::size_t i = 0; i + 1 < wire.size(); ++i) {
    EXPECT_EQ(decoder.push(wire[i]), XbeePush::kNeedMore) << "byte " << i;
  }
}

inline std::vector<Bytes> decode(XbeeApiMode mode, const Bytes& wire,
                                 XbeeDecoderCounters* counters) {
  XbeeDecoder decoder(mode);
  std::vector<Bytes> frames = feed(decoder, wire);
  if (counters != nullptr) *counters = decoder.counters();
  return frames;
}

// Compared as text so that a failure shows every counter at once.
inline std::string describe(const XbeeDecoderCounters& c) {
  return "garbage=" + std::to_string(c.garbage_bytes) +
         " bad_checksum=" + std::to_string(c.bad_checksum) +
         " oversize=" + std::to_string(c.oversize) + " empty=" + std::to_string(c.empty) +
         " truncated=" + std::to_string(c.truncated) +
         " bad_escape=" + std::to_string(c.bad_escape) + " good=" + std::to_string(c.frames_good);
}

#define EXPECT_COUNTERS(actual, ...) \
  EXPECT_EQ(describe(actual), describe(XbeeDecoderCounters{__VA_ARGS__}))

inline std::uint8_t random_byte(std::mt19937& rng) {
  return static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, 255)(rng));
}

// style 0: uniform bytes; 1: only bytes that need escaping; 2: half of them reserved.
inline Bytes random_bytes(std::mt19937& rng, std::size_t length, int style) {
  Bytes out(length);
  for (std::uint8_t& b : out) {
    const bool reserved =
        style == 1 || (style == 2 && std::uniform_int_distribution<int>(0, 1)(rng) == 1);
    b = reserved ? kReserved[std::uniform_int_distribution<int>(0, 3)(rng)] : random_byte(rng);
  }
  return out;
}

inline Bytes random_frame_data(std::mt19937& rng, int style) {
  const auto length =
      static_cast<std::size_t>(std::uniform_int_distribution<int>(1, int{kXbeeMaxFrameData})(rng));
  return random_bytes(rng, length, style);
}

}  // namespace swarm::fw::xbee_test
