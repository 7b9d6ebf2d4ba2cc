// swarm-gs discovery-server: a Fast DDS Discovery Server on this host until Ctrl-C or SIGTERM, on
// the swarm's transport (what `swarm-gs launch` starts for `discovery: server`, and what a host of a
// swarm spread over several machines runs; `fastdds discovery` of fastdds-tools serves as well).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/idl/discovery_server.hpp"

namespace swarm::gs::cli {

namespace {

struct ServerOptions {
  std::string listen = "127.0.0.1";
  int id = 0;
  std::string peers;  // other servers this one connects to
  std::string ready_file;
  double duration_s = 0;
  bool json = false;
};

// Its clients as they come and go, for the log and the summary.
class Clients : public idl::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      idl::dds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    if (info.status == Info::DISCOVERED_PARTICIPANT) {
      ++now_;
      ++ever_;
      spdlog::debug("client {} joined", info.info.m_participantName.to_string());
    } else if (info.status == Info::REMOVED_PARTICIPANT ||
               info.status == Info::DROPPED_PARTICIPANT) {
      --now_;
    }
  }
  int now() const { return now_; }
  int ever() const { return ever_; }

 private:
  std::atomic<int> now_{0};
  std::atomic<int> ever_{0};
};

int serve(const Common& common, const ServerOptions& o) {
  std::vector<idl::DiscoveryServerAddress> listen, peers;
  try {
    // The id is the position in a server list: a list of one at that position.
    listen = idl::parse_discovery_servers(
        std::string(static_cast<std::size_t>(o.id), ',') + o.listen, "--listen");
    if (!o.peers.empty()) peers = idl::parse_discovery_servers(o.peers, "--peers");
  } catch (const idl::DiscoveryError& e) {
    return swarm::cli::refuse(o.json, 2, "discovery", e.what(), {{"option", e.where()}});
  }
  install_stop_signals();
  Clients clients;
  std::unique_ptr<idl::DiscoveryServerParticipant> server;
  try {
    server = std::make_unique<idl::DiscoveryServerParticipant>(common.domain, listen.front(), peers,
                                                               &clients);
  } catch (const idl::DdsError& e) {
    return swarm::cli::refuse(o.json, 1, "dds", e.what(), {{"option", "--listen"}});
  }
  spdlog::info("Discovery Server {} on {} (domain {}){}", o.id, listen.front().text(),
               common.domain, peers.empty() ? "" : fmt::format(", connected to {}", o.peers));
  if (!o.ready_file.empty() && !std::ofstream(o.ready_file)) {
    return swarm::cli::refuse(o.json, 1, "cannot_write",
                              fmt::format("{}: cannot write the ready file", o.ready_file),
                              {{"file", o.ready_file}});
  }
  const auto start = std::chrono::steady_clock::now();
  int reported = -1;
  while (!stop_requested()) {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.duration_s > 0 && s >= o.duration_s) break;
    if (clients.now() != reported) {
      reported = clients.now();
      spdlog::info("{} client(s)", reported);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const int clients_now = clients.now();
  server.reset();
  if (o.json) {
    std::cout << nlohmann::json{{"id", o.id},
                                {"listen", listen.front().text()},
                                {"domain", common.domain},
                                {"clients_at_end", clients_now},
                                {"clients_seen", clients.ever()}}
                     .dump()
              << std::endl;
  }
  return 0;
}

}  // namespace

Command add_discovery_server(CLI::App& app, const Common& common) {
  auto o = std::make_shared<ServerOptions>();
  CLI::App* sub = app.add_subcommand(
      "discovery-server",
      "Run a Fast DDS Discovery Server here until Ctrl-C (for --discovery server)");
  sub->add_option("--listen", o->listen,
                  "HOST[:PORT] to listen on, an address of this host (default 127.0.0.1:11811)");
  sub->add_option("--id", o->id, "Server id 0-255: its place in the clients' --discovery-server")
      ->check(CLI::Range(0, 255));
  sub->add_option("--peers", o->peers,
                  "Other servers to connect to, as in --discovery-server (a redundant pair)");
  sub->add_option("--ready-file", o->ready_file, "Create this file once the server is up");
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: on Ctrl-C or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", o->json,
                "At the end, print one JSON object (id, listen, clients_seen, clients_at_end), or "
                "the error (kind, message, option)");
  return {sub, [o, &common] { return serve(common, *o); }};
}

}  // namespace swarm::gs::cli
