// Message authentication for commands that reach a vehicle over its XBee radio. The radio link is
// open to anyone with a compatible module, so a vehicle must not act on a frame just because it
// parses; it acts only on frames tagged with the 128-bit key it shares with the ground bridge.
//
// SipHash-2-4 (Aumasson & Bernstein, "SipHash: a fast short-input PRF", 2012) is the MAC: it is a
// PRF designed for short inputs, so a 100-byte frame costs a few microseconds on a Cortex-M4 with
// no tables, no hardware support and no library, and its 64-bit output is a whole tag. It is
// implemented here from the paper rather than pulled in, because the core links nothing.
//
// The core has no heap and no strings: inputs are (pointer, length) pairs and results are
// fixed-size value types.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarm::fw {

inline constexpr int kMacKeyBytes = 16;
// Keys arrive in YAML as hex, two digits per byte; a dropped or extra digit changes the length.
inline constexpr int kMacKeyHexDigits = 2 * kMacKeyBytes;
// The tag is the whole 64-bit SipHash output. With 8 bytes a forger's best move is a blind guess
// that works with probability 2^-64; even at the radio's ~25 frames/s that is beyond any mission
// (4 bytes would be 2^-32: under three years of continuous guessing for an even chance, too close
// for a key that stays in a config file for years). 8 bytes of a ~100-byte XBee frame is
// affordable; more would not be, and SipHash-2-4 gives no more anyway.
inline constexpr int kMacBytes = 8;

struct MacKey {
  std::uint8_t bytes[kMacKeyBytes] = {};
};

struct MacTag {
  std::uint8_t bytes[kMacBytes] = {};
};

// What a tag vouches for. Part of the MAC input so that a tag made for one kind of frame can never
// be presented as another: an ack tag covers (vehicle, session, sequence) with an empty payload,
// which would otherwise be a valid tag for an empty command with the same numbers.
enum class MacDomain : std::uint8_t { kCommand = 1, kAck = 2, kHeartbeat = 3, kSessionGrant = 4 };

// Incremental SipHash-2-4, so a tag can be computed over the header fields and the payload in place
// without first copying them into one buffer. Message bytes are consumed in order; update() may be
// called any number of times with any lengths.
class SipHash24 {
 public:
  explicit SipHash24(const MacKey& key);
  void update(const std::uint8_t* data, std::size_t length);
  // The 64-bit result as the paper defines it (the reference code writes it little-endian).
  // The object is spent afterwards; make a new one for the next message.
  std::uint64_t finish();

 private:
  void compress(std::uint64_t m);

  std::uint64_t v0_, v1_, v2_, v3_;
  std::uint64_t tail_ = 0;  // bytes not yet forming a whole 8-byte word, little-endian
  int tail_bytes_ = 0;
  // Only the low byte of the length enters the final block, so counting mod 256 is enough.
  std::uint8_t length_mod_256_ = 0;
};

// One-shot SipHash-2-4 of a byte string.
std::uint64_t siphash24(const MacKey& key, const std::uint8_t* data, std::size_t length);

// Tag over: domain (u8) | vehicle_id (u16 LE) | session (u32 LE) | sequence (u32 LE) | payload.
// The header has a fixed length, so distinct field values always give distinct messages.
// vehicle_id is covered even when the radio frame does not carry it (it may be implied by the XBee
// address), so a command for one vehicle is useless at another even if two vehicles were
// configured with the same key by mistake.
MacTag compute_tag(const MacKey& key, MacDomain domain, std::uint16_t vehicle_id,
                   std::uint32_t session, std::uint32_t sequence, const std::uint8_t* payload,
                   std::size_t payload_length);

// Compares every byte whatever the first difference, so the time taken does not tell an attacker
// how many leading bytes of a guessed tag were right.
bool tags_equal(const MacTag& a, const MacTag& b);

// compute_tag() and tags_equal() together.
bool verify_tag(const MacKey& key, MacDomain domain, std::uint16_t vehicle_id,
                std::uint32_t session, std::uint32_t sequence, const std::uint8_t* payload,
                std::size_t payload_length, const MacTag& tag);

// Parses exactly kMacKeyHexDigits hex digits (either case, nothing else: no "0x", no spaces) into a
// key; byte i is digits 2i and 2i+1, so "000102...0f" is the paper's test key. An all-zero key is
// refused: it is what an unfilled config template holds, and flying with it would mean anyone can
// command the vehicle. On false, `out` is unchanged.
bool parse_mac_key(const char* text, std::size_t length, MacKey& out);

}  // namespace swarm::fw
