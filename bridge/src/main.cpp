// swarm-bridge: radio vehicles on DDS, and the emulated radio network they fly on in simulation.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>

#include "cli.hpp"

namespace swarm::bridge::cli {
std::atomic<bool> g_stop{false};
}

namespace {
void on_signal(int) { swarm::bridge::cli::g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  // Logs go to stderr so that stdout carries only what a script would parse.
  spdlog::set_default_logger(spdlog::stderr_color_mt("swarm-bridge"));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  CLI::App app{"swarm-bridge: XBee radio vehicles on DDS, and an emulated XBee network"};
  app.require_subcommand(0, 1);
  app.fallthrough();
  std::string level = "info";
  app.add_option("--log-level", level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(level)); });
  namespace cli = swarm::bridge::cli;
  cli::BridgeCliOptions bridge;
  cli::add_bridge_options(app, bridge);
  const cli::Command commands[] = {cli::add_radio_sim(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_signal);
  for (const cli::Command& c : commands) {
    if (c.app->parsed()) return c.run();
  }
  if (bridge.port.empty()) {
    spdlog::error("give --port DEV (the coordinator's serial device), or a subcommand (radio-sim)");
    return 2;
  }
  return cli::run_bridge(bridge);
}
