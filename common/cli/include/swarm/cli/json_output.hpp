// What a command's --json prints when it fails: one JSON object on stdout,
//   {"error": {"kind": "not_mcap", "message": "FILE: not an MCAP file (no magic)", "file": FILE, ...}}
// the kind a script can branch on, the message the log shows too, and the fields that say where
// (file, offset, line, key, topic, vehicle, ...). A command that has a result of its own adds the
// error to it instead (what it had done before it failed stays in the document).
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace swarm::cli {

// {"kind": kind, "message": message} with the fields of `where` (an object) added.
nlohmann::json error_json(const std::string& kind, const std::string& message,
                          const nlohmann::json& where = nlohmann::json::object());

// Prints {"error": error} on stdout, one line, flushed.
void print_error(const nlohmann::json& error);

// A refusal: the message logged as an error and, with --json, the error document on stdout.
// Returns status, the exit status to give.
int refuse(bool json, int status, const std::string& kind, const std::string& message,
           const nlohmann::json& where = nlohmann::json::object());

// Whether the program, or the subcommand chosen on its command line, was given --json.
bool json_requested(const CLI::App& app);

}  // namespace swarm::cli
