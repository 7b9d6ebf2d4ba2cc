// What an MCAP file should hold, and what a reader found in it, in one form to compare.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace swarm::mcap::test {

struct SchemaRec {
  std::uint16_t id = 0;
  std::string name, encoding, data;
  bool operator==(const SchemaRec&) const = default;
};
struct ChannelRec {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const ChannelRec&) const = default;
};
struct MsgRec {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::string data;
  bool operator==(const MsgRec&) const = default;
};

}  // namespace swarm::mcap::test
