// Subcommands of swarm-bridge, each in its own file; main.cpp registers them. An action returns the
// exit status (0 success, 1 failure of the operation, 2 bad usage or bad input).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <string>

#include "swarm/cli/program.hpp"
#include "swarm/firmware/xbee_frame.hpp"

namespace swarm::bridge::cli {

using swarm::cli::Command;

Command add_radio_sim(CLI::App& app);

// The bridge itself: options on the top-level command (swarm-bridge --port DEV ...).
struct BridgeCliOptions {
  std::string port;
  int baud = 115200;
  fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
  std::string radios;
  int domain = -1;
  std::string secure;  // DDS Security identity folder
  swarm::cli::DiscoveryOptions discovery;
  std::int64_t epoch_ns = -1;
  double speed = 1.0;
  std::string session_file = "~/.swarm-bridge-session";
  std::string vehicles;   // ids of the radios file served ("": all)
  std::string own_clock;  // ids whose control steps count from their own boot
  bool json = false;      // what it did (or why it refused) as JSON on stdout at the end
};
void add_bridge_options(CLI::App& app, BridgeCliOptions& o);
int run_bridge(const BridgeCliOptions& o);

}  // namespace swarm::bridge::cli
