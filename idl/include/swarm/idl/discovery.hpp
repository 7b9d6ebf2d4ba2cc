// How a participant finds the others: Fast DDS's simple discovery (multicast on one broadcast
// domain, every participant announcing itself to every other) or its Discovery Server (unicast,
// each participant a client of one or more servers: `fastdds discovery` of fastdds-tools, or the
// server participant `swarm-gs launch` starts). The setting is the process's, like its security
// identity: the programs take it from --discovery / --discovery-server or the environment, and
// every participant the process creates uses it.
//
// Why the setting is always explicit: Fast DDS 2.9 turns a participant whose QoS says SIMPLE into
// a plain client of $ROS_DISCOVERY_SERVER without a word. The programs read that variable
// themselves (Fast DDS's convention) and set the protocol they mean, so `--discovery simple` is
// simple discovery whatever the shell holds.
#pragma once

#include <cstdint>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <optional>
#include <string>
#include <vector>

#include "swarm/idl/dds_error.hpp"

namespace swarm::idl {

// A Discovery Server: where it listens and its id, which gives its GUID prefix
// (44.53.<id>.5f.45.50.52.4f.53.49.4d.41, as `fastdds discovery -i <id>` uses). In a list the
// position is the id, as in ROS_DISCOVERY_SERVER.
struct DiscoveryServerAddress {
  std::string host;          // as written
  std::string address;       // its IPv4 address
  std::uint16_t port = 0;    // UDP
  int id = 0;                // 0-255
  std::string text() const;  // "HOST:PORT"
  bool operator==(const DiscoveryServerAddress&) const = default;
};

inline constexpr std::uint16_t kDefaultDiscoveryServerPort = 11811;

struct DiscoveryConfig {
  enum class Mode { kSimple, kServer };
  Mode mode = Mode::kSimple;
  std::vector<DiscoveryServerAddress> servers;  // kServer: at least one
  std::string source = "default";  // where it was set: an option, a variable, a scenario key
  bool server() const { return mode == Mode::kServer; }
  // The servers as a list every program reads back ("10.0.0.1:11811,10.0.0.1:11812"; an id
  // skipped is an empty item).
  std::string servers_text() const;
};

// What is wrong with a discovery setting: where it was given (an option, a variable, a scenario
// key), and the message naming the item at fault.
class DiscoveryError : public DdsError {
 public:
  DiscoveryError(std::string where, const std::string& what)
      : DdsError(where + ": " + what), where_(std::move(where)), message_(what) {}
  const std::string& where() const { return where_; }
  const std::string& message() const { return message_; }  // without where

 private:
  std::string where_;
  std::string message_;
};

// "HOST[:PORT],HOST[:PORT]..." (',' or ';' between servers, the default port 11811, an empty item
// skipping an id). HOST is an IPv4 address or a name this host resolves. Throws DiscoveryError
// naming `where` and the item.
std::vector<DiscoveryServerAddress> parse_discovery_servers(const std::string& text,
                                                            const std::string& where);

// "simple" or "server" with an optional server list (empty: $SWARM_DISCOVERY_SERVER, else
// $ROS_DISCOVERY_SERVER, else 127.0.0.1:11811); `where` names both in errors. A list with
// "simple" is an error; a list alone means "server".
DiscoveryConfig discovery_config(const std::string& mode, const std::string& servers,
                                 const std::string& where);

// From the environment: $SWARM_DISCOVERY (simple|server), $SWARM_DISCOVERY_SERVER, and Fast DDS's
// $ROS_DISCOVERY_SERVER (a list means server discovery). Simple when none is set.
DiscoveryConfig discovery_from_environment();

// What the programs' --discovery / --discovery-server do: the setting (from the environment when
// both are empty) made the process's. The error, or nullopt when it is in place.
std::optional<DiscoveryError> use_discovery(const std::string& mode, const std::string& servers);
void set_process_discovery(const DiscoveryConfig& config);
// The process's setting; the environment's until set.
const DiscoveryConfig& process_discovery();

// The options a child program takes to discover as this setting says.
std::vector<std::string> discovery_arguments(const DiscoveryConfig& config);

// Makes the participant a client of the servers (kServer); leaves simple discovery as it is.
void apply_discovery(eprosima::fastdds::dds::DomainParticipantQos& qos,
                     const DiscoveryConfig& config);

}  // namespace swarm::idl
