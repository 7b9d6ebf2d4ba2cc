// The web dashboard of `swarm-gs serve`: static pages built into the program (nothing fetched at
// run time) and, on the same port at /ws, a WebSocket that pushes the swarm's state as JSON and
// takes commands. A command is carried out by the same Commander as the CLI's, and only with the
// token made at start (without it the page is read-only); each vehicle's answer goes back to the
// page that asked. The messages: groundstation/serve/docs/dashboard-protocol.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/scene.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/groundstation/ws_endpoint.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs::web {

// A page's request, as parsed from its JSON ({"op": "command", ...}).
struct CommandRequest {
  ClientId client = 0;
  nlohmann::json request;  // the page's own id for it, echoed in the answer
  msg::CommandKind kind = msg::CMD_HOLD;
  std::vector<std::uint16_t> vehicles;
  float altitude_m = 0;
};

// Reads a page's command message; an error names what is wrong (and no command is made). The
// token is checked here: a wrong or missing one is "not authorised".
struct ParsedCommand {
  std::optional<CommandRequest> command;
  std::string error;  // kind of refusal: "bad_request", "not_authorised"
  std::string message;
};
ParsedCommand parse_command(const std::string& text, const std::string& token, ClientId client);

// The command kinds a page may send, by the names the CLI uses ("arm", "takeoff", ...).
std::optional<msg::CommandKind> command_kind(const std::string& name);
const char* command_name(msg::CommandKind kind);

// The state message the page draws ({"op": "state", ...}).
nlohmann::json state_json(const std::map<std::uint16_t, VehicleView>& vehicles,
                          const Trails& trails,
                          const std::map<std::uint16_t, msg::LinkStats>& links,
                          std::chrono::steady_clock::time_point now);

class Dashboard {
 public:
  // Serves on bind:port (0: any free). Commands go out through `participant`, which must use the
  // generated types.
  Dashboard(const std::string& bind, std::uint16_t port, idl::Participant& participant,
            std::size_t max_queued_bytes);
  std::uint16_t port() const { return endpoint_->port(); }
  const std::string& token() const { return token_; }
  // The state to every page.
  void publish(const SwarmView& view, const Trails& trails,
               std::chrono::steady_clock::time_point now);
  // Carries the pages' commands forward (one at a time, in the order they came) and answers them.
  // Call it from the thread that owns the participant.
  void poll();
  // Commands run and refused, pages connected and dropped.
  nlohmann::json summary() const;

 private:
  void on_text(ClientId client, const std::string& text);
  void answer(ClientId client, const nlohmann::json& message);

  const std::string token_;
  Commander commander_;
  idl::dds::DataReader* link_stats_;
  std::map<std::uint16_t, msg::LinkStats> links_;
  mutable std::mutex mutex_;  // guards the queue: pages' messages arrive on the endpoint's thread
  std::deque<CommandRequest> queue_;
  std::optional<CommandRequest> in_flight_;
  std::uint64_t commands_run_ = 0, commands_refused_ = 0;
  std::unique_ptr<WsEndpoint> endpoint_;  // last: its thread calls into the members above
};

}  // namespace swarm::gs::web
