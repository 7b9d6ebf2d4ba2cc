// swarm-agent: the simulated vehicle. Subcommands are registered by their own files.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "cli.hpp"

int main(int argc, char** argv) {
  // Logs go to stderr so that stdout carries only what a script would parse.
  spdlog::set_default_logger(spdlog::stderr_color_mt("swarm-agent"));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  CLI::App app{"swarm-agent: simulated MAV running the flight core (estimator, governor, MPC)"};
  app.require_subcommand(1);
  app.fallthrough();  // global options such as --log-level may follow the subcommand
  std::string level = "info";
  app.add_option("--log-level", level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(level)); });
  namespace cli = swarm::agent::cli;
  const cli::Command commands[] = {cli::add_experiment(app), cli::add_tune_pid(app), cli::add_run(app),
                                   cli::add_vehicle(app), cli::add_hil(app),
                                   cli::add_provision(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const cli::Command& c : commands) {
    if (c.app->parsed()) return c.run();
  }
  return 2;
}
