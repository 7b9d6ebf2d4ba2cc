// The Foxglove WebSocket protocol, v1 (subprotocol "foxglove.websocket.v1"), server side: what
// Foxglove (or Lichtblick) connects to for live data. Channels are advertised to every client;
// a client subscribes to those it wants, and only then gets their messages (binary "message
// data" frames: opcode 1, subscription id, log time, payload). Requests it cannot honour are
// answered with a status message that names what was wrong; nothing a client sends stops the
// server.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "swarm/groundstation/ws_endpoint.hpp"

namespace swarm::gs::web {

inline constexpr const char* kFoxgloveSubprotocol = "foxglove.websocket.v1";

struct FoxgloveChannel {
  std::string topic;
  std::string encoding;  // "cdr", "json"
  std::string schema_name;
  std::string schema;           // its text
  std::string schema_encoding;  // "omgidl", "jsonschema"
};

struct FoxgloveCounts {
  std::size_t clients = 0;
  std::size_t subscriptions = 0;  // of every client, now
  std::uint64_t dropped = 0;      // clients cut off for not reading
  std::uint64_t messages = 0;     // message data frames queued for clients
  std::uint64_t refused = 0;      // client requests answered with an error status
};

class FoxgloveServer {
 public:
  // capabilities: those announced in serverInfo ("time" if time() is used).
  FoxgloveServer(const std::string& bind, std::uint16_t port, std::string name,
                 std::vector<std::string> capabilities, std::size_t max_queued_bytes);

  std::uint16_t port() const { return endpoint_.port(); }
  // Advertised at once to the clients connected and to every later one. Returns its id.
  std::uint32_t add_channel(const FoxgloveChannel& channel);
  // True if any client is subscribed: lets a caller skip building a message no one gets.
  bool subscribed(std::uint32_t channel) const;
  // To every client subscribed to the channel, stamped with log_time_ns.
  void publish(std::uint32_t channel, std::uint64_t log_time_ns, const void* data,
               std::size_t size);
  // The "time" message: where playback is, to every client.
  void time(std::uint64_t time_ns);
  FoxgloveCounts counts() const;

 private:
  void on_open(ClientId client);
  void on_text(ClientId client, const std::string& text);
  void on_close(ClientId client);
  void status(ClientId client, int level, const std::string& message);
  std::string advertise_json(const std::vector<std::uint32_t>& ids) const;
  // Per client: subscription id -> channel id.
  using Subscriptions = std::map<std::uint32_t, std::uint32_t>;
  // One element of a request's array, under the lock: what could not be done, or "".
  using EachRequest = std::function<std::string(const nlohmann::json&, Subscriptions&)>;
  // Runs `each` on every element of the request's array `key`; each problem is a status.
  void each_of(ClientId client, const nlohmann::json& request, const std::string& op,
               const char* key, const EachRequest& each);
  std::string subscribe(ClientId client, const nlohmann::json& subscription, Subscriptions& mine);
  std::string unsubscribe(ClientId client, const nlohmann::json& id, Subscriptions& mine);

  const std::string name_;
  const std::vector<std::string> capabilities_;
  mutable std::mutex mutex_;
  std::map<std::uint32_t, FoxgloveChannel> channels_;
  std::map<ClientId, Subscriptions> subscriptions_;
  // Per channel: the (client, subscription id) pairs to send to.
  std::map<std::uint32_t, std::set<std::pair<ClientId, std::uint32_t>>> subscribers_;
  std::set<ClientId> clients_;
  std::uint64_t messages_ = 0;
  std::uint64_t refused_ = 0;
  WsEndpoint endpoint_;  // last: its thread calls into the members above, so it goes first
};

}  // namespace swarm::gs::web
