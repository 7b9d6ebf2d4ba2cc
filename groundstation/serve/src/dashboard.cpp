#include "swarm/groundstation/dashboard.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <random>

#include "swarm/config/ids.hpp"
#include "swarm/groundstation/vehicle_json.hpp"
#include "swarm/groundstation/web_assets.hpp"

namespace swarm::gs::web {

namespace {

using nlohmann::json;

std::string make_token() {
  std::random_device rd;
  std::string out;
  for (int i = 0; i < 4; ++i) out += fmt::format("{:08x}", rd());
  return out;
}

// Compares without an early exit, so the time taken says nothing of how much of a guess was right.
bool same_token(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

constexpr std::chrono::milliseconds kCommandTimeout{5000};
constexpr std::size_t kMaxQueuedCommands = 32;

}  // namespace

namespace {
const std::pair<const char*, msg::CommandKind> kKinds[] = {
    {"arm", msg::CMD_ARM},   {"disarm", msg::CMD_DISARM}, {"takeoff", msg::CMD_TAKEOFF},
    {"hold", msg::CMD_HOLD}, {"land", msg::CMD_LAND},     {"emergency", msg::CMD_EMERGENCY_LAND}};
}  // namespace

std::optional<msg::CommandKind> command_kind(const std::string& name) {
  for (const auto& [n, k] : kKinds) {
    if (name == n) return k;
  }
  return std::nullopt;
}

const char* command_name(msg::CommandKind kind) {
  for (const auto& [n, k] : kKinds) {
    if (kind == k) return n;
  }
  return "?";
}

ParsedCommand parse_command(const std::string& text, const std::string& token, ClientId client) {
  auto bad = [](const std::string& message) {
    return ParsedCommand{std::nullopt, "bad_request", message};
  };
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return bad("not a JSON object");
  if (j.value("op", "") != "command")
    return bad("unknown op " + (j.contains("op") ? j["op"].dump() : std::string("(none)")));
  if (!j.contains("token") || !j["token"].is_string() || !same_token(j["token"], token))
    return {std::nullopt, "not_authorised", "commands need the token printed when serve started"};
  CommandRequest c;
  c.client = client;
  c.request = j.value("request", json());
  const std::string kind = j.value("kind", json()).is_string() ? j["kind"].get<std::string>() : "";
  const auto k = command_kind(kind);
  if (!k) return bad("kind: '" + kind + "' is not arm, disarm, takeoff, hold, land or emergency");
  c.kind = *k;
  if (!j.contains("vehicles") || !j["vehicles"].is_array() || j["vehicles"].empty())
    return bad("vehicles: not a non-empty array of vehicle ids");
  for (const json& v : j["vehicles"]) {
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() < 1 || v.get<std::uint64_t>() > 65535)
      return bad("vehicles: " + v.dump() + " is not a vehicle id (1-65535)");
    c.vehicles.push_back(v.get<std::uint16_t>());
  }
  if (j.contains("altitude_m") && !j["altitude_m"].is_null()) {
    if (!j["altitude_m"].is_number()) return bad("altitude_m: not a number");
    const double a = j["altitude_m"];
    if (a != 0 && (a < 0.3 || a > 4.0))
      return bad("altitude_m: outside 0.3-4 m (0: the vehicle's)");
    c.altitude_m = static_cast<float>(a);
  }
  return {c, "", ""};
}

json state_json(const std::map<std::uint16_t, VehicleView>& all, const Trails& trails,
                const std::map<std::uint16_t, msg::LinkStats>& links,
                std::chrono::steady_clock::time_point now) {
  json vehicles = json::array();
  std::optional<VehicleLimits> volume;
  for (const auto& [id, v] : all) {
    json j = vehicle_json(v, now);
    json trail = json::array();
    // Centimetres: the trail is a line on a map.
    auto cm = [](double x) { return std::round(x * 100.0) / 100.0; };
    for (const Point& p : trails.of(id)) trail.push_back({cm(p.x), cm(p.y), cm(p.z)});
    j["trail"] = trail;
    j["health"] = v.status ? json(v.status->health()) : json();
    j["failsafe_text"] = v.failsafe_text();
    const auto mode = v.mode();
    j["airborne"] = mode && airborne(*mode);
    vehicles.push_back(j);
    if (v.status && !volume) volume = limits_of(*v.status);
  }
  json links_json = json::array();
  for (const auto& [id, l] : links) {
    json j = link_stats_json(l);
    j["vehicle"] = id;
    j["link"] = l.link() == msg::LINK_XBEE ? "xbee" : "dds";
    links_json.push_back(j);
  }
  json out{{"op", "state"}, {"vehicles", vehicles}, {"links", links_json}};
  auto xyz = [](const Point3& p) { return json{p.x, p.y, p.z}; };
  out["volume"] =
      volume ? json{{"min_m", xyz(volume->volume_min_m)}, {"max_m", xyz(volume->volume_max_m)}}
             : json();
  return out;
}

Dashboard::Dashboard(const std::string& bind, std::uint16_t port, idl::Participant& participant,
                     std::size_t max_queued_bytes)
    : token_(make_token()),
      commander_(participant),
      link_stats_(
          participant.reader(participant.topic<msg::LinkStatsPubSubType>(idl::kLinkStatsTopic),
                             "recorder_best_effort_reader")) {
  WsHandlers h;
  h.accept = [](const std::string& path, const std::vector<std::string>&, std::string&) {
    return path == "/ws" || path.rfind("/ws?", 0) == 0;
  };
  h.open = [this](ClientId c, const std::string&) {
    json commands = json::array();
    for (const auto& [n, k] : kKinds) commands.push_back(n);
    answer(c, {{"op", "hello"}, {"commands", commands}});
  };
  h.text = [this](ClientId c, const std::string& t) { on_text(c, t); };
  h.binary = [this](ClientId c, const std::string&) {
    answer(c, {{"op", "refused"},
               {"error", "bad_request"},
               {"message", "binary messages are not taken"}});
  };
  h.http = [](const std::string& method, const std::string& target) {
    HttpReply r;
    if (method != "GET" && method != "HEAD") {
      r.status = 405;
      r.body = method + ": only GET is served\n";
      return r;
    }
    const std::string path = target.substr(0, target.find('?'));
    const WebAsset* a = find_asset(path == "/" ? "/index.html" : path);
    if (!a) {
      r.body = path + ": not found\n";
      return r;
    }
    r.status = 200;
    r.content_type = a->content_type;
    r.body = a->body;
    return r;
  };
  endpoint_ = std::make_unique<WsEndpoint>(bind, port, std::move(h), max_queued_bytes);
  endpoint_->start();
}

void Dashboard::answer(ClientId client, const json& message) {
  endpoint_->send_text(client, message.dump());
}

void Dashboard::on_text(ClientId client, const std::string& text) {
  ParsedCommand p = parse_command(text, token_, client);
  if (!p.command) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++commands_refused_;
    }
    const json request = json::parse(text, nullptr, false);
    answer(client, {{"op", "refused"},
                    {"request", request.is_object() ? request.value("request", json()) : json()},
                    {"error", p.error},
                    {"message", p.message}});
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.size() >= kMaxQueuedCommands) {
    ++commands_refused_;
    answer(client, {{"op", "refused"},
                    {"request", p.command->request},
                    {"error", "busy"},
                    {"message", fmt::format("{} commands are already waiting", queue_.size())}});
    return;
  }
  queue_.push_back(std::move(*p.command));
}

void Dashboard::publish(const SwarmView& view, const Trails& trails,
                        std::chrono::steady_clock::time_point now) {
  msg::LinkStats l;
  while (idl::take_next(link_stats_, l)) links_[l.vehicle_id()] = l;
  if (endpoint_->clients() == 0) return;
  // Every page gets the same state; a page that stopped reading is dropped by the endpoint.
  endpoint_->broadcast_text(state_json(view.vehicles(), trails, links_, now).dump());
}

void Dashboard::poll() {
  if (in_flight_) {
    if (!commander_.poll()) return;
    json outcomes = json::array();
    for (const CommandOutcome& o : commander_.outcomes()) outcomes.push_back(outcome_json(o));
    answer(in_flight_->client,
           {{"op", "answer"}, {"request", in_flight_->request}, {"outcomes", outcomes}});
    in_flight_.reset();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) return;
  in_flight_ = std::move(queue_.front());
  queue_.pop_front();
  ++commands_run_;
  spdlog::info("dashboard: {} for vehicles {}", command_name(in_flight_->kind),
               config::format_ids(in_flight_->vehicles));
  commander_.begin(in_flight_->vehicles, in_flight_->kind, in_flight_->altitude_m, kCommandTimeout);
}

json Dashboard::summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"commands_run", commands_run_},
          {"commands_refused", commands_refused_},
          {"pages_dropped", endpoint_->dropped()}};
}

}  // namespace swarm::gs::web
