// MCAP files crafted byte by byte from the spec (https://mcap.dev/spec), independent of McapWriter,
// for what the writer never writes: messages outside chunks, no Data End, unknown opcodes,
// compressed chunks, bad CRCs and lengths.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mcap_test_bytes.hpp"

namespace swarm::mcap::test {

struct Out {
  Bytes b;
  Out& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Out& u16(std::uint16_t v) { return le(v, 2); }
  Out& u32(std::uint32_t v) { return le(v, 4); }
  Out& u64(std::uint64_t v) { return le(v, 8); }
  Out& le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  Out& raw(const Bytes& v) {
    b.insert(b.end(), v.begin(), v.end());
    return *this;
  }
  Out& str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
};

inline std::uint32_t crc32(const Bytes& bytes,
                           std::size_t n) {  // bitwise: independent of the reader's tables
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= bytes[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320U & (0U - (c & 1U)));
  }
  return ~c;
}
inline std::uint32_t crc32(const Bytes& bytes) { return crc32(bytes, bytes.size()); }

inline Bytes record(std::uint8_t op, const Bytes& content) {
  return Out().u8(op).u64(content.size()).raw(content).b;
}
inline Bytes header() {
  return record(0x01, Out().str("").str("test").b);
}  // bytes 8 to 28: the next record is at 29
inline Bytes schema(std::uint16_t id, const std::string& name) {
  return record(0x03, Out().u16(id).str(name).str("ros2msg").str("int32 a").b);
}
inline Bytes channel(std::uint16_t id, std::uint16_t schema_id, const std::string& topic) {
  return record(0x04, Out().u16(id).u16(schema_id).str(topic).str("cdr").u32(0).b);
}
inline Bytes message(std::uint16_t channel_id, std::uint32_t seq, const std::string& data) {
  return record(0x05, Out()
                          .u16(channel_id)
                          .u32(seq)
                          .u64(100 + seq)
                          .u64(90 + seq)
                          .raw(Bytes(data.begin(), data.end()))
                          .b);
}
inline Bytes concat(const std::vector<Bytes>& parts) {
  Out o;
  for (const Bytes& p : parts) o.raw(p);
  return o.b;
}
// crc 1 (never a real CRC here): compute it.
inline Bytes chunk(const Bytes& records, const std::string& compression = "",
                   std::uint32_t crc = 1) {
  return record(0x06, Out()
                          .u64(100)
                          .u64(200)
                          .u64(records.size())
                          .u32(crc == 1 ? crc32(records) : crc)
                          .str(compression)
                          .u64(records.size())
                          .raw(records)
                          .b);
}
inline Bytes footer(std::uint64_t summary_start = 0, std::uint64_t summary_offset_start = 0,
                    std::uint32_t crc = 0) {
  return record(0x02, Out().u64(summary_start).u64(summary_offset_start).u32(crc).b);
}
// Magic, Header, the records, Data End (with the data section CRC unless told), Footer(0, 0, 0), magic.
inline Bytes mcap_file(const std::vector<Bytes>& records, bool data_end = true,
                       std::uint32_t data_crc = 1) {
  Out o;
  o.raw(Bytes(kMagic.begin(), kMagic.end())).raw(header());
  for (const Bytes& r : records) o.raw(r);
  if (data_end) o.raw(record(0x0F, Out().u32(data_crc == 1 ? crc32(o.b) : data_crc).b));
  o.raw(footer()).raw(Bytes(kMagic.begin(), kMagic.end()));
  return o.b;
}

}  // namespace swarm::mcap::test
