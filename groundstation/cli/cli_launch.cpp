// swarm-gs launch: the command line of a launch (see swarm/groundstation/launch.hpp).
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/groundstation/launch.hpp"

namespace swarm::gs::cli {

namespace {

struct Options {
  std::string scenario;
  LaunchOptions launch;
  bool json = false;
};

}  // namespace

Command add_launch(CLI::App& app, const Common& common) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "launch", "Start a scenario's simulated swarm, fly its mission, stop it cleanly");
  sub->add_option("scenario", o->scenario, "Scenario file (see configs/scenarios/)")->required();
  sub->add_option("--duration", o->launch.duration_s,
                  "Stop after this much simulated time [s] (0: with the mission, or on Ctrl-C; "
                  "default: the scenario's)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--speed", o->launch.speed,
                  "Run K times faster than real time (default: the scenario's)")
      ->check(CLI::Range(0.01, 100.0));
  sub->add_option("--agent-bin", o->launch.agent_bin,
                  "swarm-agent to start (default: the one beside swarm-gs)");
  sub->add_option("--log-dir", o->launch.log_dir,
                  "Folder for the vehicles' logs (default $TMPDIR/swarm-launch/NAME-PID)");
  sub->add_option("--refresh", o->launch.refresh_s, "Redraw the live view every this many seconds")
      ->check(CLI::Range(0.05, 60.0));
  sub->add_option("--record", o->launch.record,
                  "Record the swarm into this MCAP file (overrides the scenario's record:)");
  sub->add_flag("--no-land", o->launch.no_land,
                "At the end (a failure, a signal, the duration), stop vehicles in the air without "
                "landing them "
                "first (by default they are landed; a second Ctrl-C skips it too)");
  sub->add_flag(
      "--json", o->json,
      "At the end, print what the launch did as JSON on stdout (steps with their outcome and "
      "timing, failures with their vehicles, failsafes, the landing); the live view goes to "
      "stderr");
  sub->add_option("--progress", o->launch.progress_file,
                  "Write the launch's progress into this file as it happens, one JSON object per "
                  "line: started, discovered, each step running and done or failed, failures, "
                  "failsafes, stopping, landing, end (replaced if it exists)");
  sub->add_option("--grace", o->launch.grace_s,
                  "Seconds a vehicle process gets to stop after SIGTERM before it is killed")
      ->check(CLI::Range(0.1, 60.0));
  return {sub, [o, &common] {
            Scenario s;
            try {
              s = load_scenario(o->scenario);
            } catch (const config::ConfigError& e) {
              spdlog::error("{}", e.what());
              if (o->json) {
                LaunchReport refused;
                refused.domain = common.domain;
                refused.failures.push_back({LaunchFailure::Kind::kSetup, {}, e.what()});
                refused.exit_code = 2;
                nlohmann::json j = to_json(refused);
                j["error"] = swarm::cli::error_json(
                    "config", e.what(), {{"file", e.file()}, {"line", e.line()}, {"key", e.key()}});
                std::cout << j.dump(2) << std::endl;
              }
              return 2;
            }
            o->launch.quiet_stdout = o->json;
            const LaunchReport report = run_launch(o->launch, s, common.domain);
            if (o->json) std::cout << to_json(report).dump(2) << std::endl;
            return report.exit_code;
          }};
}

}  // namespace swarm::gs::cli
