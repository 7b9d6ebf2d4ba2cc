// swarm-gs: the ground station. Sees the swarm on DDS and commands it.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/heartbeat.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/groundstation/vehicle_json.hpp"

namespace {

using namespace swarm;
using swarm::gs::status_table;
using swarm::gs::cli::clock_type;

struct Common : gs::cli::Common {
  double wait_s = 2.0;
};

// Watches the swarm for wait_s seconds (or until `until` is true).
void observe(gs::SwarmView& view, double wait_s, const std::function<bool()>& until = nullptr) {
  const auto end = clock_type::now() + std::chrono::duration_cast<clock_type::duration>(
                                           std::chrono::duration<double>(wait_s));
  while (clock_type::now() < end) {
    view.poll();
    if (until && until()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// A live view: redraws the table every refresh_s until Ctrl-C (or duration_s, if set). On a
// terminal it redraws in place; otherwise each frame follows the last.
int watch(const Common& c, double refresh_s, double duration_s) {
  idl::Participant participant(c.domain, "swarm-gs watch");
  gs::SwarmView view(participant);
  gs::cli::install_stop_signals();
  const bool tty = ::isatty(STDOUT_FILENO);
  const auto start = clock_type::now();
  auto next = start;
  while (!gs::cli::stop_requested()) {
    view.poll();
    const auto now = clock_type::now();
    if (duration_s > 0 && now - start >= std::chrono::duration<double>(duration_s)) break;
    if (now >= next) {
      const std::string frame = status_table(view, now);
      std::cout << (tty ? "\x1b[H\x1b[2J" : "\n")
                << fmt::format("swarm on domain {}: {} vehicles, t = {:.1f} s\n", c.domain,
                               view.vehicles().size(),
                               std::chrono::duration<double>(now - start).count())
                << frame << std::flush;
      next = now + std::chrono::duration_cast<clock_type::duration>(
                       std::chrono::duration<double>(refresh_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::cout << status_table(view, clock_type::now()) << std::flush;
  return 0;
}

// The ground station's heartbeat alone, until Ctrl-C (or duration_s): what keeps armed vehicles
// flying between one-shot commands (failsafe.link_hold_s).
int heartbeat(const Common& c, double duration_s) {
  idl::Participant participant(c.domain, "swarm-gs heartbeat");
  gs::cli::install_stop_signals();
  gs::HeartbeatPublisher beat(participant);
  const auto start = clock_type::now();
  while (
      !gs::cli::stop_requested() &&
      (duration_s <= 0 || clock_type::now() - start < std::chrono::duration<double>(duration_s))) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
}

int status(const Common& c, bool json) {
  idl::Participant participant(c.domain, "swarm-gs status");
  gs::SwarmView view(participant);
  observe(view, c.wait_s);
  const auto now = clock_type::now();
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [id, v] : view.vehicles()) out.push_back(gs::vehicle_json(v, now));
    std::cout << out.dump() << '\n';
    return 0;
  }
  std::cout << status_table(view, now);
  return 0;
}

// What arm, disarm, takeoff, hold, land and emergency share.
struct CommandOptions {
  std::string agents = "all";
  float altitude = 0;
  double timeout_s = 5;
  double wait_s = 10;   // all: listen at most this long
  double settle_s = 1;  // all: discovery has settled after this long with nothing new
  int expect = 0;       // all: fewer vehicles heard is a failure
  bool json = false;
};

int command(const Common& c, const CommandOptions& opt, msg::CommandKind kind) {
  const double timeout_s = opt.timeout_s;
  const bool json = opt.json;
  std::vector<std::uint16_t> targets;
  try {
    targets = config::parse_ids(opt.agents);
  } catch (const std::invalid_argument& e) {
    spdlog::error("--agents: {}", e.what());
    return 2;
  }
  idl::Participant participant(c.domain, "swarm-gs command");
  gs::SwarmView view(participant);
  gs::Commander commander(participant);
  if (targets.empty()) {  // "all": every vehicle heard once discovery has settled
    const gs::Listened heard = gs::listen_until_settled(view, opt.wait_s, opt.settle_s);
    for (const auto& [id, v] : view.vehicles()) {
      if (v.status) targets.push_back(id);
    }
    if (targets.empty()) {
      return swarm::cli::refuse(
          json, 1, "no_vehicles",
          fmt::format("no vehicle answered on domain {} within {} s", c.domain, opt.wait_s),
          {{"heard", 0}});
    }
    const std::string how = heard.settled
                                ? fmt::format("discovery settled after {:.1f} s", heard.seconds)
                                : fmt::format("still discovering after --wait {} s", opt.wait_s);
    if (opt.expect > 0 && targets.size() < static_cast<std::size_t>(opt.expect)) {
      return swarm::cli::refuse(
          json, 1, "too_few_vehicles",
          fmt::format("all: {} vehicles heard of the {} expected ({})", targets.size(), opt.expect,
                      how),
          {{"heard", targets}, {"expected", opt.expect}, {"settled", heard.settled}});
    }
    spdlog::info("all: {} vehicles heard ({})", targets.size(), how);
  }
  const auto outcomes = commander.send(
      targets, kind, opt.altitude, std::chrono::milliseconds(static_cast<long>(timeout_s * 1000)));
  int failed = 0;
  nlohmann::json answers = nlohmann::json::array();
  for (const auto& o : outcomes) {
    if (o.result != gs::CommandOutcome::Result::kAccepted) ++failed;
    if (json) {
      answers.push_back(gs::outcome_json(o));
      continue;
    }
    switch (o.result) {
      case gs::CommandOutcome::Result::kAccepted:
        std::cout << fmt::format("vehicle {}: accepted ({})\n", o.id, gs::to_string(o.mode_after));
        break;
      case gs::CommandOutcome::Result::kRefused:
        std::cout << fmt::format("vehicle {}: refused: {}\n", o.id, o.reason);
        break;
      case gs::CommandOutcome::Result::kNoAnswer:
        std::cout << fmt::format("vehicle {}: no answer within {} s\n", o.id, timeout_s);
        break;
    }
  }
  if (json) std::cout << answers.dump(2) << std::endl;
  return failed ? 1 : 0;
}

// swarm-gs watch.
gs::cli::Command add_watch(CLI::App& app, const Common& c) {
  struct Options {
    double refresh_s = 0.5, duration_s = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* wt =
      app.add_subcommand("watch", "A live, refreshing view of the swarm (Ctrl-C ends it)");
  wt->add_option("--refresh", o->refresh_s, "Redraw every this many seconds")
      ->check(CLI::Range(0.05, 60.0));
  wt->add_option("--duration", o->duration_s, "Stop after this long [s] (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  return {wt, [o, &c] { return watch(c, o->refresh_s, o->duration_s); }};
}

// swarm-gs heartbeat.
gs::cli::Command add_heartbeat(CLI::App& app, const Common& c) {
  auto duration_s = std::make_shared<double>(0);
  CLI::App* hb = app.add_subcommand("heartbeat",
                                    "Publish the ground station's heartbeat until Ctrl-C: armed "
                                    "vehicles hold, then land, without one");
  hb->add_option("--duration", *duration_s, "Stop after this long [s] (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  return {hb, [duration_s, &c] { return heartbeat(c, *duration_s); }};
}

// swarm-gs status.
gs::cli::Command add_status(CLI::App& app, Common& c) {
  auto json = std::make_shared<bool>(false);
  CLI::App* st = app.add_subcommand("status", "Every vehicle seen: mode, state, position, age");
  st->add_flag("--json", *json, "Print one JSON array of vehicles");
  st->add_option("--wait", c.wait_s, "Listen this long before answering [s]")
      ->check(CLI::Range(0.0, 3600.0));
  return {st, [json, &c] { return status(c, *json); }};
}

// arm, disarm, takeoff, hold, land, emergency: one subcommand each, sharing their options.
std::vector<gs::cli::Command> add_commands(CLI::App& app, Common& c) {
  struct Cmd {
    const char* name;
    const char* help;
    msg::CommandKind kind;
  };
  const Cmd cmds[] = {
      {"arm", "Arm vehicles on the ground", msg::CMD_ARM},
      {"disarm", "Disarm vehicles on the ground", msg::CMD_DISARM},
      {"takeoff", "Take off to --altitude", msg::CMD_TAKEOFF},
      {"hold", "Hold the current reference", msg::CMD_HOLD},
      {"land", "Land where they are", msg::CMD_LAND},
      {"emergency", "Emergency landing (final until touchdown)", msg::CMD_EMERGENCY_LAND},
  };
  auto o = std::make_shared<CommandOptions>();
  std::vector<gs::cli::Command> out;
  for (const Cmd& cmd : cmds) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.help);
    sub->add_option("--agents", o->agents, "Targets: all, or ids and ranges like 1,3-5");
    sub->add_option("--timeout", o->timeout_s, "Wait this long for acknowledgements [s]")
        ->check(CLI::Range(0.1, 600.0));
    sub->add_option("--wait", o->wait_s,
                    "With --agents all: listen at most this long for the swarm [s]")
        ->check(CLI::Range(0.0, 600.0));
    sub->add_option("--settle", o->settle_s,
                    "With --agents all: discovery has settled once nothing new was heard for "
                    "this long [s]")
        ->check(CLI::Range(0.1, 60.0));
    sub->add_option("--expect", o->expect,
                    "With --agents all: fail, commanding no one, if fewer vehicles are heard")
        ->check(CLI::Range(1, 65535));
    sub->add_flag("--json", o->json,
                  "Print the answers as one JSON array (vehicle, result, reason, mode_after, "
                  "answer_s: seconds from the first send to the answer)");
    if (cmd.kind == msg::CMD_TAKEOFF) {
      sub->add_option("--altitude", o->altitude, "Target altitude [m] (default: the vehicle's)")
          ->check(CLI::Range(0.3, 4.0));
    }
    const msg::CommandKind kind = cmd.kind;
    out.push_back({sub, [o, kind, &c] { return command(c, *o, kind); }});
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  swarm::cli::init_logging("swarm-gs");
  CLI::App app{"swarm-gs: ground station of the MAV swarm"};
  app.require_subcommand(1);
  app.fallthrough();
  Common c;
  app.add_option("--domain", c.domain, "DDS domain (default $SWARM_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--secure", c.secure,
                 "DDS Security: this identity folder of scripts/make-certs.sh (launch: the "
                 "vehicles' are beside it)");
  swarm::cli::add_discovery_options(app, c.discovery);
  // In the order --help lists them.
  std::vector<gs::cli::Command> subcommands = {add_watch(app, c), add_heartbeat(app, c),
                                               add_status(app, c), gs::cli::add_launch(app, c)};
  for (gs::cli::Command& p : gs::cli::add_plan_commands(app, c)) subcommands.push_back(p);
  subcommands.push_back(gs::cli::add_record(app, c));
  subcommands.push_back(gs::cli::add_discovery_server(app, c));
  subcommands.push_back(gs::cli::add_export(app));
  subcommands.push_back(gs::cli::add_report(app));
  subcommands.push_back(gs::cli::add_replay(app, c));
  subcommands.push_back(gs::cli::add_serve(app, c));
  subcommands.push_back(gs::cli::add_identify(app));
  for (gs::cli::Command& k : add_commands(app, c)) subcommands.push_back(k);

  if (const int status = swarm::cli::parse(app, argc, argv); status >= 0) return status;
  if (const auto e = idl::use_security_dir(c.secure)) {
    spdlog::error("--secure: {}", e->what());
    if (swarm::cli::json_requested(app)) {
      swarm::cli::print_error(swarm::cli::error_json(
          "security", e->what(), {{"file", e->file()}, {"problem", to_string(e->problem())}}));
    }
    return 2;
  }
  if (const auto e = idl::use_discovery(c.discovery.mode, c.discovery.servers)) {
    return swarm::cli::refuse(swarm::cli::json_requested(app), 2, "discovery", e->what(),
                              {{"option", e->where()}});
  }
  return swarm::cli::guarded([&] {
    try {
      idl::load_qos_profiles();
      if (c.domain < 0) c.domain = idl::default_domain();
      for (const gs::cli::Command& sub : subcommands) {
        if (sub.app->parsed()) return sub.run();
      }
    } catch (const idl::DdsError& e) {
      spdlog::error("{}", e.what());
      if (swarm::cli::json_requested(app))
        swarm::cli::print_error(swarm::cli::error_json("dds", e.what()));
      return 1;
    }
    return 2;
  });
}
