#include "swarm/cli/json_output.hpp"

#include <spdlog/spdlog.h>

#include <iostream>

namespace swarm::cli {

nlohmann::json error_json(const std::string& kind, const std::string& message,
                          const nlohmann::json& where) {
  nlohmann::json e = {{"kind", kind}, {"message", message}};
  if (where.is_object()) e.update(where);
  return e;
}

void print_error(const nlohmann::json& error) {
  std::cout << nlohmann::json{{"error", error}}.dump() << std::endl;
}

int refuse(bool json, int status, const std::string& kind, const std::string& message,
           const nlohmann::json& where) {
  spdlog::error("{}", message);
  if (json) print_error(error_json(kind, message, where));
  return status;
}

bool json_requested(const CLI::App& app) {
  for (const CLI::App* a = &app; a != nullptr;) {
    const CLI::Option* json = a->get_option_no_throw("--json");
    if (json != nullptr && json->count() > 0) return true;
    const std::vector<CLI::App*> chosen = a->get_subcommands();
    a = chosen.empty() ? nullptr : chosen.front();
  }
  return false;
}

}  // namespace swarm::cli
