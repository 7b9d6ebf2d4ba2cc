// Subcommands of swarm-agent. Each add_* registers its options on the app and returns the action
// to run when that subcommand was chosen; the action returns the exit status (0, 1 failure, 2 input).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace swarm::agent::cli {

struct Command {
  std::function<int()> run;
};

Command add_experiment(CLI::App& app);

// The configs/ folder: $SWARM_CONFIG_DIR, else next to the source tree the binary was built from.
std::string config_dir();

}  // namespace swarm::agent::cli
