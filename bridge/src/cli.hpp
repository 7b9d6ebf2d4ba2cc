// Subcommands of swarm-bridge, each in its own file; main.cpp registers them. An action returns the
// exit status (0 success, 1 failure of the operation, 2 bad usage or bad input).
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>

namespace swarm::bridge::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};

// Set by SIGINT, SIGTERM and SIGHUP.
extern std::atomic<bool> g_stop;

Command add_radio_sim(CLI::App& app);

}  // namespace swarm::bridge::cli
