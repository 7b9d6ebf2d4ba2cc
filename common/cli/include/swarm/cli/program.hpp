// What the three programs (swarm-agent, swarm-bridge, swarm-gs) share around their subcommands:
// logging to stderr (stdout carries only what a script would parse), --log-level, the parse, the
// chosen subcommand's exit status (0 success, 1 the operation failed, 2 bad usage or input), and
// the rule that nothing escapes main() as an abort.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>

#include "swarm/firmware/xbee_frame.hpp"

namespace swarm::cli {

struct Command {
  CLI::App* app;             // the subcommand
  std::function<int()> run;  // its action, returning the exit status
};

// The default logger on stderr, named after the program, in the pattern all programs share.
void init_logging(const std::string& program);
// --log-level (trace ... off), applied as soon as the command line is parsed.
void add_log_level(CLI::App& app);

// --discovery simple|server and --discovery-server HOST:PORT[,HOST:PORT], for a program that
// joins DDS (read with idl::use_discovery; both empty: the environment decides).
struct DiscoveryOptions {
  std::string mode;
  std::string servers;
};
void add_discovery_options(CLI::App& app, DiscoveryOptions& o);

// --api-mode 1|2 into `mode`, whose value now is the default shown: the XBee API mode (AP) of the
// modules a program talks to or emulates.
void add_api_mode_option(CLI::App& app, fw::XbeeApiMode& mode, const std::string& help);

// Parses the command line: 0 for --help, 2 (said why) for bad usage, -1 when parsed.
int parse(CLI::App& app, int argc, char** argv);

// Runs `action`; an exception that escapes it is logged and gives exit status 1.
int guarded(const std::function<int()>& action);

// The running program's file (/proc/self/exe), or "" if it cannot be told.
std::filesystem::path executable();
// A program of the project beside this one (they land together in build/bin), else `name`, for
// PATH to resolve.
std::string sibling_program(const std::string& name);

}  // namespace swarm::cli
