#include "swarm/cli/program.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <exception>
#include <new>

namespace swarm::cli {

void init_logging(const std::string& program) {
  spdlog::set_default_logger(spdlog::stderr_color_mt(program));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
}

void add_log_level(CLI::App& app) {
  auto level = std::make_shared<std::string>("info");
  app.add_option("--log-level", *level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.parse_complete_callback([level] { spdlog::set_level(spdlog::level::from_str(*level)); });
}

void add_discovery_options(CLI::App& app, DiscoveryOptions& o) {
  app.add_option("--discovery", o.mode,
                 "DDS discovery: simple (multicast) or server (clients of Fast DDS Discovery "
                 "Servers; default $SWARM_DISCOVERY, else server if $SWARM_DISCOVERY_SERVER or "
                 "$ROS_DISCOVERY_SERVER is set, else simple)")
      ->check(CLI::IsMember({"simple", "server"}));
  app.add_option("--discovery-server", o.servers,
                 "The Discovery Servers, HOST[:PORT][,HOST[:PORT]] (port 11811 by default; the "
                 "position is the server id, as in ROS_DISCOVERY_SERVER)");
}

void add_api_mode_option(CLI::App& app, fw::XbeeApiMode& mode, const std::string& help) {
  app.add_option_function<int>(
         "--api-mode", [&mode](int ap) { mode = static_cast<fw::XbeeApiMode>(ap); }, help)
      ->check(CLI::IsMember({1, 2}))
      ->default_str(std::to_string(fw::ap_parameter(mode)));
}

int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return -1;
}

int guarded(const std::function<int()>& action) {
  try {
    return action();
  } catch (const std::bad_alloc&) {
    spdlog::error("out of memory");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  } catch (...) {
    spdlog::error("failed with an exception of unknown type");
  }
  return 1;
}

std::filesystem::path executable() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : self;
}

std::string sibling_program(const std::string& name) {
  const std::filesystem::path self = executable();
  return self.empty() ? name : (self.parent_path() / name).string();
}

}  // namespace swarm::cli
