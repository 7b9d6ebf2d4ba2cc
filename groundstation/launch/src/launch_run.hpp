// A launch as it runs (swarm-gs launch, launch.hpp): its state and its steps. The steps are
// defined by concept: preparing, running and summarising in launch.cpp, the child processes in
// launch_processes.cpp, watching the flight in launch_flight.cpp, landing at the end in
// launch_landing.cpp. Internal to the launch library.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "swarm/groundstation/launch.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <string_view>
#include <thread>

#include "swarm/cli/program.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/config/config_dir.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/firmware/provisioning.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/credentials.hpp"
#include "swarm/groundstation/mission.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::gs::launching {

using clock_type = std::chrono::steady_clock;
using swarm::cli::install_stop_signals;
using swarm::cli::stop_signals;

// The whole of a small text file, "" if it cannot be read.
std::string read_text(const std::string& path);

// What the launch tells its user: as log lines when the output is not a terminal; on a terminal
// the latest of them are drawn under the live table instead, so they do not tear it.
class Events {
 public:
  explicit Events(bool tty) : tty_(tty) {}
  void info(const std::string& s) { add(spdlog::level::info, s); }
  void warn(const std::string& s) { add(spdlog::level::warn, s); }
  void error(const std::string& s) { add(spdlog::level::err, s); }
  std::string recent() const {
    std::string out;
    for (const std::string& l : recent_) out += l + '\n';
    return out;
  }

 private:
  void add(spdlog::level::level_enum level, const std::string& s) {
    if (!tty_) {
      spdlog::log(level, "{}", s);
      return;
    }
    recent_.push_back(fmt::format(
        "{:<5} {}", level == spdlog::level::info ? "" : spdlog::level::to_string_view(level), s));
    if (recent_.size() > 12) recent_.erase(recent_.begin());
  }
  bool tty_;
  std::vector<std::string> recent_;
};

class Launch {
 public:
  Launch(const LaunchOptions& o, const Scenario& s, int domain)
      : o_(o),
        s_(s),
        domain_(domain),
        tty_(!o.quiet_stdout && ::isatty(STDOUT_FILENO)),
        events_(tty_) {}

  LaunchReport run();

 private:
  // The steps of run(), in order. Each returns an exit status (0: go on).
  int prepare();
  void choose_discovery();
  int start_children();
  void spawn_discovery_servers();
  int plan_participants();
  int resolve_via();
  // argv run through a command prefix (run_vehicles_with:, run_radio_with:), if any.
  static std::vector<std::string> via(const std::vector<std::string>& prefix,
                                      std::vector<std::string> argv);
  int check_instance_limit();
  // The discovery options every DDS child takes, appended.
  void with_discovery(std::vector<std::string>& argv) const;
  LaunchEnd fly(int& signals_seen);
  void stop_children(int signals_seen);
  void summarise();
  void collect_commands();
  // What fly() checks each turn; an end, or nullopt to go on.
  std::optional<LaunchEnd> check_children();
  std::optional<LaunchEnd> check_discovery(double wall_s);
  std::optional<LaunchEnd> tick_mission();

  std::vector<std::string> agent_argv(const std::vector<const ScenarioVehicle*>& vs) const;
  void spawn_recorder();
  void spawn_all();
  void spawn_radio();
  void spawn_mcu(const ScenarioVehicle& v);
  // A secured launch (the scenario's secure:, or --secure ROOT/gs): every identity it will hand out
  // found and checked before anything starts, and the launch's own set. False (logged) if not.
  bool secure_identities();
  // The shared clock: the wall clock is read once (at the epoch), then the steady clock runs it,
  // so a step of the system clock moves no deadline.
  double sim_now() const {
    return std::chrono::duration<double>(clock_type::now() - started_).count() * speed_;
  }
  double wall_now() const {
    return std::chrono::duration<double>(clock_type::now() - started_).count();
  }
  void watch_children();
  void watch_vehicles();
  // Lands the vehicles still in the air before their processes are stopped (a process stopped in
  // the air drops its vehicle); skipped by --no-land or a signal after signals_seen.
  void land_the_flying(int signals_seen);
  // The live view; once the children are stopped it shows the swarm as it was before.
  void draw(bool force);
  void fail(LaunchFailure::Kind kind, std::vector<std::uint16_t> vehicles, const std::string& why) {
    report_.failures.push_back({kind, std::move(vehicles), why});
    events_.error(why);
    progress("failure", to_json(report_.failures.back()));
  }
  // One line of the progress file (--progress): the event, its times, its data.
  void progress(const char* event, nlohmann::json data = nlohmann::json::object()) {
    if (!progress_) return;
    data["event"] = event;
    data["wall_s"] = wall_now();
    data["sim_s"] = sim_now();
    *progress_ << data.dump() << std::endl;  // flushed: a reader sees each event as it happens
  }
  // The mission's steps whose outcome changed since the last look, as progress events.
  void progress_steps();
  // Refused before anything started: said, and in the report.
  int refuse(int exit_code, const std::string& why) {
    spdlog::error("{}", why);
    report_.failures.push_back({LaunchFailure::Kind::kSetup, {}, why});
    return exit_code;
  }

  const LaunchOptions& o_;
  Scenario s_;  // its processes: as planned for the host
  int domain_;
  bool tty_;
  Events events_;
  LaunchReport report_;
  double speed_ = 1;
  double duration_s_ = 0;
  std::string agent_bin_;
  std::string qemu_bin_;  // firmware: qemu
  std::string firmware_image_;
  std::string log_dir_;
  std::int64_t epoch_ns_ = 0;
  std::optional<Credentials> credentials_;             // a secured launch's identities
  idl::DiscoveryConfig discovery_;                     // every process's, this one's included
  std::vector<std::string> vehicles_via_, radio_via_;  // the scenario's, the program a full path
  // discovery: server: the Discovery Servers it started (destroyed, so stopped, last).
  AgentProcesses servers_;
  AgentProcesses procs_;
  AgentProcesses recorder_;  // swarm-gs record, when the launch records
  AgentProcesses radio_;     // link: xbee: the radio emulator and the bridge
  std::string radio_links_;  // their devices' stable names
  std::string record_file_;
  std::string record_ready_;    // the recorder's ready file ("": not recording)
  bool recorder_ready_ = true;  // it exists (once it does, it is not looked for again)
  bool recorder_ready() {
    std::error_code ec;
    if (!recorder_ready_) recorder_ready_ = std::filesystem::exists(record_ready_, ec);
    return recorder_ready_;
  }
  std::unique_ptr<idl::Participant> participant_;
  std::unique_ptr<SwarmView> view_;
  std::unique_ptr<Commander> commander_;
  std::unique_ptr<PlanSender> sender_;
  std::unique_ptr<MissionRunner> mission_;
  bool discovered_ = false;
  bool bad_input_ = false;  // an agent refused its configuration
  std::map<std::uint16_t, VehicleState> last_state_;
  std::map<std::uint16_t, clock_type::time_point> lost_since_;
  double flight_started_s_ = 0;    // shared clock when every vehicle had been discovered
  std::set<std::uint16_t> ended_;  // vehicles whose process has ended
  std::map<std::uint16_t, std::string> last_failsafe_;  // VehicleView::failsafe_text() last seen
  clock_type::time_point started_{};
  clock_type::time_point next_draw_{};
  bool stopped_ = false;
  std::string last_table_;
  std::unique_ptr<std::ofstream> progress_;             // --progress
  std::vector<StepRecord::Outcome> progress_outcomes_;  // each step's, as last written
};

}  // namespace swarm::gs::launching
