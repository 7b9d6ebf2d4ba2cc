#include "swarm/groundstation/foxglove_server.hpp"

#include <nlohmann/json.hpp>

#include "swarm/firmware/bytes.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::gs::web {

namespace {

enum BinaryOpcode : std::uint8_t { kMessageData = 1, kTime = 2 };
enum StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

bool whole(const nlohmann::json& v) { return v.is_number_unsigned(); }

std::string frame(std::uint8_t opcode, std::size_t size) {
  std::string out(size, '\0');
  out[0] = static_cast<char>(opcode);
  return out;
}

std::uint8_t* bytes(std::string& s) { return reinterpret_cast<std::uint8_t*>(s.data()); }

}  // namespace

FoxgloveServer::FoxgloveServer(const std::string& bind, std::uint16_t port, std::string name,
                               std::vector<std::string> capabilities, std::size_t max_queued_bytes)
    : name_(std::move(name)),
      capabilities_(std::move(capabilities)),
      endpoint_(bind, port,
                WsHandlers{
                    .accept =
                        [](const std::string&, const std::vector<std::string>& offered,
                           std::string& chosen) {
                          for (const std::string& p : offered) {
                            if (p == kFoxgloveSubprotocol) {
                              chosen = p;
                              return true;
                            }
                          }
                          return false;  // a client that does not speak v1 is refused
                        },
                    .open = [this](ClientId c, const std::string&) { on_open(c); },
                    .text = [this](ClientId c, const std::string& t) { on_text(c, t); },
                    .binary =
                        [this](ClientId c, const std::string&) {
                          status(c, kError, "this server takes no client data (no clientPublish)");
                        },
                    .close = [this](ClientId c) { on_close(c); },
                    .http = nullptr,
                },
                max_queued_bytes) {
  endpoint_.start();
}

std::uint32_t FoxgloveServer::add_channel(const FoxgloveChannel& channel) {
  std::uint32_t id;
  std::vector<ClientId> clients;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = channels_.empty() ? 1 : channels_.rbegin()->first + 1;
    channels_.emplace(id, channel);
    clients.assign(clients_.begin(), clients_.end());
  }
  const std::string advert = advertise_json({id});
  for (ClientId c : clients) endpoint_.send_text(c, advert);
  return id;
}

std::string FoxgloveServer::advertise_json(const std::vector<std::uint32_t>& ids) const {
  nlohmann::json channels = nlohmann::json::array();
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::uint32_t id : ids) {
    const FoxgloveChannel& c = channels_.at(id);
    channels.push_back({{"id", id},
                        {"topic", c.topic},
                        {"encoding", c.encoding},
                        {"schemaName", c.schema_name},
                        {"schema", c.schema},
                        {"schemaEncoding", c.schema_encoding}});
  }
  return nlohmann::json{{"op", "advertise"}, {"channels", channels}}.dump();
}

void FoxgloveServer::on_open(ClientId client) {
  std::vector<std::uint32_t> ids;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    clients_.insert(client);
    for (const auto& [id, c] : channels_) ids.push_back(id);
  }
  endpoint_.send_text(client, nlohmann::json{{"op", "serverInfo"},
                                             {"name", name_},
                                             {"capabilities", capabilities_},
                                             {"supportedEncodings", nlohmann::json::array()},
                                             {"metadata", nlohmann::json::object()},
                                             {"sessionId", std::to_string(stamp::wall_clock_ns())}}
                                  .dump());
  endpoint_.send_text(client, advertise_json(ids));
}

void FoxgloveServer::on_close(ClientId client) {
  std::lock_guard<std::mutex> lock(mutex_);
  clients_.erase(client);
  auto it = subscriptions_.find(client);
  if (it == subscriptions_.end()) return;
  for (const auto& [sub, channel] : it->second) subscribers_[channel].erase({client, sub});
  subscriptions_.erase(it);
}

void FoxgloveServer::status(ClientId client, int level, const std::string& message) {
  if (level == kError) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++refused_;
  }
  endpoint_.send_text(
      client, nlohmann::json{{"op", "status"}, {"level", level}, {"message", message}}.dump());
}

void FoxgloveServer::on_text(ClientId client, const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    status(client, kError, "not a JSON object with a string 'op'");
    return;
  }
  const std::string op = j["op"];
  if (op == "subscribe") {
    each_of(client, j, op, "subscriptions", [&](const nlohmann::json& s, Subscriptions& mine) {
      return subscribe(client, s, mine);
    });
  } else if (op == "unsubscribe") {
    each_of(client, j, op, "subscriptionIds", [&](const nlohmann::json& s, Subscriptions& mine) {
      return unsubscribe(client, s, mine);
    });
  } else {
    status(client, kWarning, "operation '" + op + "' is not supported by this server");
  }
}

void FoxgloveServer::each_of(ClientId client, const nlohmann::json& request, const std::string& op,
                             const char* key, const EachRequest& each) {
  if (!request.contains(key) || !request[key].is_array()) {
    status(client, kError, op + ": '" + key + "' is not an array");
    return;
  }
  std::vector<std::string> problems;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Subscriptions& mine = subscriptions_[client];
    for (const nlohmann::json& element : request[key]) {
      std::string problem = each(element, mine);
      if (!problem.empty()) problems.push_back(std::move(problem));
    }
  }
  for (const std::string& p : problems) status(client, kError, op + ": " + p);
}

std::string FoxgloveServer::subscribe(ClientId client, const nlohmann::json& s,
                                      Subscriptions& mine) {
  if (!s.is_object() || !whole(s.value("id", nlohmann::json())) ||
      !whole(s.value("channelId", nlohmann::json())))
    return "a subscription without a whole 'id' and 'channelId'";
  const std::uint32_t sub = s["id"], channel = s["channelId"];
  if (!channels_.count(channel))
    return "subscription " + std::to_string(sub) + ": no channel " + std::to_string(channel);
  if (mine.count(sub)) return "subscription id " + std::to_string(sub) + " is already in use";
  mine[sub] = channel;
  subscribers_[channel].insert({client, sub});
  return "";
}

std::string FoxgloveServer::unsubscribe(ClientId client, const nlohmann::json& id,
                                        Subscriptions& mine) {
  auto it = whole(id) ? mine.find(id.get<std::uint32_t>()) : mine.end();
  if (it == mine.end()) return "no subscription " + id.dump();
  subscribers_[it->second].erase({client, it->first});
  mine.erase(it);
  return "";
}

bool FoxgloveServer::subscribed(std::uint32_t channel) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = subscribers_.find(channel);
  return it != subscribers_.end() && !it->second.empty();
}

void FoxgloveServer::publish(std::uint32_t channel, std::uint64_t log_time_ns, const void* data,
                             std::size_t size) {
  std::vector<std::pair<ClientId, std::uint32_t>> to;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = subscribers_.find(channel);
    if (it == subscribers_.end()) return;
    to.assign(it->second.begin(), it->second.end());
    messages_ += to.size();
  }
  for (const auto& [client, sub] : to) {
    std::string f = frame(kMessageData, 13 + size);
    fw::le::put_u32(bytes(f) + 1, sub);
    fw::le::put_u64(bytes(f) + 5, log_time_ns);
    if (size) std::memcpy(bytes(f) + 13, data, size);
    endpoint_.send_binary(client, std::move(f));
  }
}

void FoxgloveServer::time(std::uint64_t time_ns) {
  std::vector<ClientId> to;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    to.assign(clients_.begin(), clients_.end());
  }
  for (ClientId c : to) {
    std::string f = frame(kTime, 9);
    fw::le::put_u64(bytes(f) + 1, time_ns);
    endpoint_.send_binary(c, std::move(f));
  }
}

FoxgloveCounts FoxgloveServer::counts() const {
  FoxgloveCounts out;
  out.clients = endpoint_.clients();
  out.dropped = endpoint_.dropped();
  std::lock_guard<std::mutex> lock(mutex_);
  out.messages = messages_;
  out.refused = refused_;
  for (const auto& [client, subs] : subscriptions_) out.subscriptions += subs.size();
  return out;
}

}  // namespace swarm::gs::web
