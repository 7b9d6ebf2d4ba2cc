// Pieces the subcommands of swarm-gs share. Each subcommand lives in a file of its own; main.cpp
// registers them.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "swarm/cli/program.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/mcap/mcap_reader.hpp"

namespace swarm::gs::cli {

using clock_type = std::chrono::steady_clock;

using swarm::cli::Command;
using swarm::cli::install_stop_signals;
using swarm::cli::stop_requested;
using swarm::cli::stop_signals;

// Options every subcommand shares; `domain` is resolved (flag, $SWARM_DOMAIN, 0) before run().
struct Common {
  int domain = -1;
  std::string
      secure;  // --secure: DDS Security identity folder ("": none); the process's once parsed
  swarm::cli::DiscoveryOptions discovery;  // the process's once parsed
};

// How far a long read of `what` has come, for McapReader::read: every 10 % of a large file, and
// when it is done.
std::function<void(std::uint64_t, std::uint64_t)> read_progress(const std::string& what);

// For --json: where an MCAP read error is ({"file": ..., "offset": byte or null}), and whether a
// file read to its end was cut short ({"truncated": bool, "truncated_at_byte": its size or null,
// "messages_read": all there were, or those readable before the cut}).
nlohmann::json mcap_error_where(const mcap::McapReadError& e);
nlohmann::json truncation_json(const mcap::McapReader& reader);

Command add_launch(CLI::App& app, const Common& common);
Command add_record(CLI::App& app, const Common& common);
Command add_discovery_server(CLI::App& app, const Common& common);
Command add_export(CLI::App& app);
Command add_report(CLI::App& app);
Command add_identify(CLI::App& app);
Command add_replay(CLI::App& app, const Common& common);
Command add_serve(CLI::App& app, const Common& common);
// formation, trajectory, goto.
std::vector<Command> add_plan_commands(CLI::App& app, const Common& common);

}  // namespace swarm::gs::cli
