// Little-endian loads and stores, byte by byte: wire formats never depend on the host's endianness
// or on a struct's layout, and no load is unaligned (which faults on some Cortex-M configurations).
// The one copy for the radio packets, the radio authentication, MAVLink, provisioning and MCAP.
// (XBee API frames are big-endian: xbee_frame.cpp keeps its own.)
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace swarm::fw::le {

inline std::uint16_t u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline std::uint64_t u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(u32(p)) | (static_cast<std::uint64_t>(u32(p + 4)) << 32);
}
// The first `bytes` (0..8) bytes as an unsigned number.
inline std::uint64_t uint(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline float f32(const std::uint8_t* p) {
  const std::uint32_t bits = u32(p);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_f32(std::uint8_t* p, float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  put_u32(p, bits);
}

// A writer over a buffer the caller has sized for the whole packet.
struct Writer {
  std::uint8_t* out;
  std::size_t pos = 0;

  void u8(std::uint8_t v) { out[pos++] = v; }
  void u16(std::uint16_t v) {
    put_u16(out + pos, v);
    pos += 2;
  }
  void u32(std::uint32_t v) {
    put_u32(out + pos, v);
    pos += 4;
  }
  // Two's complement of a code already inside the field's range.
  void i8(std::int64_t code) { u8(static_cast<std::uint8_t>(code & 0xFF)); }
  void i16(std::int64_t code) { u16(static_cast<std::uint16_t>(code & 0xFFFF)); }
  void bytes(const std::uint8_t* data, std::size_t length) {
    for (std::size_t i = 0; i < length; ++i) u8(data[i]);
  }
};

// A reader over bytes whose length the caller has already checked.
struct Reader {
  const std::uint8_t* in;
  std::size_t pos = 0;

  std::uint8_t u8() { return in[pos++]; }
  std::uint16_t u16() {
    pos += 2;
    return le::u16(in + pos - 2);
  }
  std::uint32_t u32() {
    pos += 4;
    return le::u32(in + pos - 4);
  }
  std::int64_t i8() {
    const std::int64_t v = u8();
    return v >= 0x80 ? v - 0x100 : v;
  }
  std::int64_t i16() {
    const std::int64_t v = u16();
    return v >= 0x8000 ? v - 0x10000 : v;
  }
};

}  // namespace swarm::fw::le
