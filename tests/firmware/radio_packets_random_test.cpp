// radio_packets: random and mutated bytes never crash a decoder, and whatever decodes re-encodes to
// the same bytes (one encoding per value).
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace swarm::fw {
namespace {

using namespace packets_test;

// Every decoder on the bytes; whatever decodes must re-encode to exactly the same bytes.
int decode_everything(const Bytes& b) {
  int ok = 0;
  RadioHeader h;
  (void)peek_header(b.data(), b.size(), h);
  ReliableFrame f;
  if (decode_reliable(b.data(), b.size(), f) == PacketError::kOk) {
    EXPECT_EQ(f.body_length + kReliableOverheadBytes, b.size());
  }
  for (const RadioPacketType type : kPacketTypes) {
    with_packet_of_type(type, [&](auto& p) {
      if (dec(b, p) != PacketError::kOk) return;
      ++ok;
      EXPECT_EQ(enc(p), b);
      // What a MAC covers is everything before the tag.
      if constexpr (requires { p.mac.length; }) {
        EXPECT_EQ(p.mac.length, b.size() - kMacBytes);
      }
    });
  }
  // The body decoders on the raw bytes too (they see arbitrary lengths from decode_reliable).
  const auto body_decodes_canonically = [&b](auto body) {
    if (decode_body(b.data(), b.size(), body) == PacketError::kOk) {
      EXPECT_EQ(enc_body(body), b);
    }
  };
  body_decodes_canonically(CommandBody{});
  body_decodes_canonically(AckBody{});
  body_decodes_canonically(TrajectoryChunkBody{});
  return ok;
}

TEST(RadioPackets, RandomBytesNeverCrashAndDecodeCanonically) {
  std::mt19937 rng(20240611);
  int decoded = 0;
  for (int i = 0; i < 10000; ++i) {
    // Half of them get a plausible header and a length their type can have, so the decoders get
    // past the first checks; the others are any bytes of any length.
    const bool plausible = rng() % 2 == 0;
    const int type = 1 + static_cast<int>(rng() % 5);
    std::size_t length = rng() % 100;
    if (plausible) {
      const std::size_t lengths[] = {kTelemetryBytes, kStatusFixedBytes + rng() % 33, kCommandBytes,
                                     kAckFixedBytes + rng() % 57, 35 + 10 * (rng() % 6)};
      length = lengths[type - 1];
    }
    Bytes b(length);
    for (std::uint8_t& x : b) x = static_cast<std::uint8_t>(rng());
    if (plausible) {
      b[0] = kRadioProtocolVersion;
      b[1] = static_cast<std::uint8_t>(type);
    }
    decoded += decode_everything(b);
  }
  EXPECT_GT(decoded, 200);  // telemetry accepts most well-headed 32-byte strings
}

TEST(RadioPackets, MutatedPacketsNeverCrashAndDecodeCanonically) {
  std::mt19937 rng(777);
  const std::vector<Golden> seeds = all_packets();
  int decoded = 0;
  for (int i = 0; i < 10000; ++i) {
    Bytes b = seeds[rng() % seeds.size()].bytes;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 4) {
        case 0:
        case 1:
          if (!b.empty()) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
          break;
        case 2:
          if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(rng() % b.size()));
          break;
        case 3:
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(rng() % (b.size() + 1)),
                   static_cast<std::uint8_t>(rng()));
          break;
      }
    }
    decoded += decode_everything(b);
  }
  EXPECT_GT(decoded, 1000);
}

}  // namespace
}  // namespace swarm::fw
