#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "swarm/agent/fleet.hpp"
#include "swarm/agent/radio_flight.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::agent::cli {

namespace {

struct Options {
  int id = 0;
  std::string ids;
  std::string vehicle;
  int domain = -1;
  std::string controller;
  std::vector<double> start{0, 0, 0};
  double speed = 1.0;
  double telemetry_hz = 20;
  double status_hz = 5;
  std::uint64_t seed = 0;
  double duration_s = 0;
  std::int64_t epoch_ns = -1;
  std::string log;   // MCAP file of every control step ("": none)
  std::string link;  // "dds" (default) or "xbee:DEVICE"
  std::string radios;
  int baud = 115200;
  fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
  std::vector<std::string> inject;  // faults.hpp
  std::string radio_state;          // with --link xbee: RadioFlight's state file
  std::string secure;               // DDS Security identity folder
  swarm::cli::DiscoveryOptions discovery;
  bool json = false;  // a summary on stdout at the end
};

// One `swarm-agent run`, in the order it happens: what the command line asks for, the link (an
// XBee radio, or DDS), the onboard log, the flight in real time, and what the vehicles did.
class Run {
 public:
  explicit Run(const Options& o) : o_(o) {}
  int run();

 private:
  int read_inputs();
  int read_ids();
  int check_instance_limit();
  int read_starts();
  int open_radio(const Fleet::Clock& clock);
  int open_dds(const Fleet::Clock& clock);
  int open_log();
  int run_steps();
  void fly(const Fleet::Clock& clock);
  void summarise();
  // Said in the log and kept for --json; returns the exit status.
  int refuse(int status, const std::string& kind, const std::string& message,
             const nlohmann::json& where = nlohmann::json::object()) {
    spdlog::error("{}", message);
    error_ = swarm::cli::error_json(kind, message, where);
    return status;
  }
  int refuse_option(const std::string& option, const std::string& message) {
    return refuse(2, "bad_option", message, {{"option", option}});
  }
  int refuse_config(const config::ConfigError& e) {
    return refuse(2, "config", e.what(),
                  {{"file", e.file()}, {"line", e.line()}, {"key", e.key()}});
  }

  const Options& o_;
  std::vector<InjectedFault> faults_;
  VehicleConfig vehicle_;
  fw::CoreTables tables_;
  int domain_ = 0;
  std::vector<std::uint16_t> ids_;
  std::vector<Vec3> starts_;
  std::unique_ptr<PeerWatch> peers_;
  std::unique_ptr<idl::Participant> participant_;
  std::unique_ptr<FleetLink> link_;
  std::unique_ptr<XbeePort> port_;
  std::unique_ptr<RadioFlight> radio_;
  std::unique_ptr<Fleet> node_;
  std::unique_ptr<mcap::McapWriter> log_file_;
  std::unique_ptr<VehicleLogWriter> log_;
  double simulated_s_ = 0;
  std::uint64_t turns_ = 0;            // control loop turns
  std::uint64_t deadline_misses_ = 0;  // turns that started more than a period late
  double late_s_ = 0;                  // by how much, summed: the wall time those turns lost [s]
  double loop_wall_s_ = 0;             // how long the control loop ran [s]
  double turn_period_s_ = 0;           // its period in wall time [s]
  nlohmann::json summary_;
  nlohmann::json error_;  // why it did not fly (refuse)
};

int Run::read_inputs() {
  for (const std::string& f : o_.inject) {
    try {
      faults_.push_back(parse_fault(f));
    } catch (const std::invalid_argument& e) {
      return refuse_option("--inject", fmt::format("--inject {}", e.what()));
    }
  }
  try {
    vehicle_ = load_vehicle(o_.vehicle.empty() ? config_dir() + "/vehicles/tricopter-2015.yaml"
                                               : o_.vehicle);
    if (o_.controller == "pid") vehicle_.core.controller = fw::ControllerKind::kPid;
    if (o_.controller == "mpc") vehicle_.core.controller = fw::ControllerKind::kMpc;
    build_tables(vehicle_, tables_);
  } catch (const config::ConfigError& e) {
    return refuse_config(e);
  }
  if (const int bad = read_ids()) return bad;
  return read_starts();
}

int Run::read_ids() {
  if (o_.ids.empty()) {
    ids_.push_back(static_cast<std::uint16_t>(o_.id));
    return 0;
  }
  try {
    ids_ = config::parse_ids(o_.ids);
  } catch (const std::invalid_argument& e) {
    return refuse_option("--ids", fmt::format("--ids: {}", e.what()));
  }
  if (ids_.empty())
    return refuse_option("--ids", "--ids: give ids or ranges such as 1-100, not 'all'");
  return 0;
}

// One process writes an instance of each keyed topic per vehicle.
int Run::check_instance_limit() {
  try {
    if (const auto e = idl::instance_limit_error(
            ids_.size(), {"telemetry_writer", "status_writer", "command_writer", "command_reader",
                          "trajectory_reader"})) {
      return refuse(2, "instance_limit", "--ids: " + *e,
                    {{"option", "--ids"}, {"file", idl::qos_profile_file()}});
    }
  } catch (const idl::DdsError& e) {
    return refuse(2, "dds", e.what(), {{"file", idl::qos_profile_file()}});
  }
  return 0;
}

// One start for each vehicle, or several vehicles on a grid with 1 m spacing from --start.
int Run::read_starts() {
  if (o_.start.size() == 3 * ids_.size()) {
    for (std::size_t k = 0; k < ids_.size(); ++k) {
      starts_.push_back({o_.start[3 * k], o_.start[3 * k + 1], o_.start[3 * k + 2]});
    }
  } else if (o_.start.size() == 3) {
    const auto side =
        static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(ids_.size()))));
    for (std::size_t k = 0; k < ids_.size(); ++k) {
      starts_.push_back({o_.start[0] + static_cast<double>(k % side),
                         o_.start[1] + static_cast<double>(k / side), o_.start[2]});
    }
  } else {
    return refuse_option(
        "--start", fmt::format("--start: give x,y,z, or x,y,z for each of the {} vehicles ({} "
                               "values given)",
                               ids_.size(), o_.start.size()));
  }
  return 0;
}

// An XBee radio and nothing else: the vehicle as the MCU is.
int Run::open_radio(const Fleet::Clock& clock) {
  if (ids_.size() != 1)
    return refuse_option("--ids", "--link xbee: one vehicle per radio: give --id, not --ids");
  if (!o_.secure.empty()) {
    return refuse_option(
        "--secure",
        "--secure is DDS Security, for a vehicle on DDS; a radio vehicle's link is secured by its "
        "radio key (the bridge's identity speaks for it on DDS)");
  }
  config::RadiosConfig radios;
  const std::string radios_path = o_.radios.empty() ? config_dir() + "/radios.yaml" : o_.radios;
  try {
    radios = config::load_radios(radios_path);
  } catch (const config::ConfigError& e) {
    return refuse_config(e);
  }
  const config::RadioEntry* entry = radios.find(ids_.front());
  if (!entry) {
    return refuse(2, "no_radio",
                  fmt::format("--link {}: {} has no radio for vehicle {}", o_.link, radios_path,
                              ids_.front()),
                  {{"file", radios_path}, {"vehicle", ids_.front()}});
  }
  try {
    port_ = std::make_unique<XbeePort>(o_.link.substr(5), o_.baud, o_.api_mode, ids_.front());
  } catch (const serial::SerialError& e) {
    return refuse(2, "serial", fmt::format("--link: {}", e.what()),
                  {{"device", o_.link.substr(5)}});
  }
  try {
    radio_ = std::make_unique<RadioFlight>(vehicle_, tables_, *entry, starts_.front(),
                                           o_.seed ? o_.seed : ids_.front(), *port_, clock.epoch_ns,
                                           o_.radio_state);
  } catch (const std::runtime_error& e) {
    return refuse(2, "radio_state", fmt::format("--radio-state {}", e.what()),
                  {{"file", o_.radio_state}});
  }
  return 0;
}

// A DDS participant of the vehicles' own.
int Run::open_dds(const Fleet::Clock& clock) {
  if (!o_.radio_state.empty())
    return refuse_option("--radio-state",
                         "--radio-state is for a vehicle on a radio (--link xbee:DEVICE)");
  if (!o_.link.empty() && o_.link != "dds")
    return refuse_option("--link", fmt::format("--link {}: give dds or xbee:DEVICE", o_.link));
  if (const auto e = idl::use_security_dir(o_.secure)) {
    return refuse(2, "security", fmt::format("--secure: {}", e->what()),
                  {{"file", e->file()}, {"problem", to_string(e->problem())}});
  }
  if (const auto e = idl::use_discovery(o_.discovery.mode, o_.discovery.servers)) {
    return refuse(2, "discovery", e->what(), {{"option", e->where()}});
  }
  if (const int bad = check_instance_limit()) return bad;
  peers_ = std::make_unique<PeerWatch>(ids_, stamp::wall_clock_ns());
  participant_ =
      std::make_unique<idl::Participant>(domain_, peers_->participant_name(), peers_.get());
  link_ = std::make_unique<DdsLink>(*participant_, *peers_);
  node_ = std::make_unique<Fleet>(*link_, vehicle_, tables_, ids_, starts_,
                                  o_.seed ? o_.seed : ids_.front(), clock);
  return 0;
}

// The onboard log: flushed every half second, so a vehicle killed outright loses at most that.
int Run::open_log() {
  if (o_.log.empty()) return 0;
  std::error_code ec;
  if (std::filesystem::exists(o_.log, ec)) {
    return refuse(2, "output_exists",
                  fmt::format("--log {}: exists; the vehicle does not replace a log", o_.log),
                  {{"file", o_.log}});
  }
  try {
    log_file_ = std::make_unique<mcap::McapWriter>(o_.log);
    log_ = std::make_unique<VehicleLogWriter>(*log_file_, ids_);
  } catch (const mcap::McapError& e) {
    return refuse(1, "cannot_write", fmt::format("--log: {}", e.what()), {{"file", o_.log}});
  }
  node_ ? node_->set_log(log_.get()) : radio_->set_log(log_.get());
  return 0;
}

void Run::fly(const Fleet::Clock& clock) {
  using steady = std::chrono::steady_clock;
  const auto t0 = steady::now();
  // Simulated time at t0: how far the swarm clock has run since its epoch.
  const double sim_t0 =
      (static_cast<double>(stamp::wall_clock_ns()) - static_cast<double>(clock.epoch_ns)) * 1e-9 *
      o_.speed;
  // At low speeds a control period is long in wall time; the loop still turns at least every
  // 50 ms so that status (and with it liveliness, 1 s lease) keeps flowing.
  const auto wall_period =
      std::chrono::duration<double>(std::min(vehicle_.core.period_s / o_.speed, 0.05));
  const auto telemetry_every = std::chrono::duration<double>(1.0 / o_.telemetry_hz);
  const auto status_every = std::chrono::duration<double>(1.0 / o_.status_hz);
  const auto turn_every = std::chrono::duration_cast<steady::duration>(wall_period);
  turn_period_s_ = std::chrono::duration<double>(turn_every).count();
  auto next_telemetry = t0, next_status = t0, next_flush = t0, due = t0;
  while (!cli::stop_requested()) {
    const auto now = steady::now();
    // A turn that starts more than a period after it was due has missed its deadline: counted,
    // and the schedule starts again from now rather than rushing to catch up.
    if (now - due > turn_every) {
      ++deadline_misses_;
      late_s_ += std::chrono::duration<double>(now - due).count();
      due = now;
    }
    const double sim_t = sim_t0 + std::chrono::duration<double>(now - t0).count() * o_.speed;
    if (o_.duration_s > 0 && sim_t >= o_.duration_s) break;
    simulated_s_ = sim_t;
    if (radio_) {
      radio_->advance_to(sim_t);  // telemetry and status after each step, within the radio's budget
    } else {
      node_->advance_to(sim_t);
    }
    if (node_ && now >= next_telemetry) {
      node_->publish_telemetry();
      next_telemetry += std::chrono::duration_cast<steady::duration>(telemetry_every);
    }
    if (log_file_ && now >= next_flush) {
      log_file_->flush();
      next_flush = now + std::chrono::milliseconds(500);
    }
    if (node_ && now >= next_status) {
      node_->publish_status();
      next_status += std::chrono::duration_cast<steady::duration>(status_every);
    }
    due += turn_every;
    std::this_thread::sleep_until(due);
    ++turns_;
  }
  loop_wall_s_ = std::chrono::duration<double>(steady::now() - t0).count();
}

// What the vehicles did, in the log and (for --json) as data.
void Run::summarise() {
  spdlog::info("vehicles {} stopping", config::format_ids(ids_));
  nlohmann::json vehicles = nlohmann::json::array();
  summary_ = {{"link", radio_ ? "xbee" : "dds"},
              {"simulated_s", simulated_s_},
              {"loop_turns", turns_},
              {"deadline_misses", deadline_misses_},
              {"late_s", late_s_},
              {"loop_wall_s", loop_wall_s_},
              {"turn_period_s", turn_period_s_}};
  if (node_) {
    summary_["domain"] = domain_;
    summary_["failed_writes"] = link_->failed_writes();
    for (const Fleet::CommandCounts& c : node_->command_counts()) {
      spdlog::info("vehicle {}: {} commands executed, {} refused", c.id, c.executed, c.refused);
      vehicles.push_back({{"id", c.id},
                          {"commands_executed", c.executed},
                          {"commands_refused", c.refused},
                          {"resends_answered", c.resends_answered},
                          {"duplicate_id", c.duplicate_id}});
    }
  }
  if (radio_) {
    const fw::RadioVehicleCounters& c = radio_->vehicle().counters();
    const fw::RadioEndpointCounters& e = radio_->vehicle().endpoint().counters();
    const XbeePortCounters p = port_->counters();
    const std::uint32_t packets = radio_->vehicle().endpoint().gate_counters().executed;
    spdlog::info("vehicle {}: {} commands executed, {} refused", radio_->id(), c.commands_executed,
                 c.commands_refused);
    spdlog::info(
        "radio: {} packets executed, {} resends answered again, {} forged and {} replayed refused; "
        "telemetry {} sent, {} left out for the budget; {} bytes written, {} bad frames",
        packets, e.duplicates, e.forged, e.replayed, c.telemetry_sent,
        radio_->vehicle().budget().skipped_telemetry(), p.bytes_sent, p.frames_bad);
    vehicles.push_back({{"id", radio_->id()},
                        {"commands_executed", c.commands_executed},
                        {"commands_refused", c.commands_refused},
                        {"resends_answered", e.duplicates}});
    summary_["radio"] = {{"packets_executed", packets},
                         {"forged_refused", e.forged},
                         {"replayed_refused", e.replayed},
                         {"no_session_refused", e.no_session},
                         {"malformed", e.malformed},
                         {"sessions_agreed", e.sessions_agreed},
                         {"telemetry_sent", c.telemetry_sent},
                         {"telemetry_left_out", radio_->vehicle().budget().skipped_telemetry()},
                         {"bytes_written", p.bytes_sent},
                         {"frames_bad", p.frames_bad},
                         {"reconnects", p.reconnects}};
  }
  summary_["vehicles"] = vehicles;
  if (log_file_) {
    node_ ? node_->set_log(nullptr) : radio_->set_log(nullptr);
    log_file_->close();
    spdlog::info("log {}: {} control steps", o_.log, log_file_->message_count());
    summary_["log"] = {{"file", o_.log}, {"control_steps", log_file_->message_count()}};
  }
}

int Run::run() {
  const int status = run_steps();
  if (status != 0 && o_.json && !error_.is_null()) swarm::cli::print_error(error_);
  return status;
}

int Run::run_steps() {
  // First of all: a launcher may stop us while we are still starting, and that is a clean stop.
  cli::install_stop_signals();
  if (const int bad = read_inputs()) return bad;
  idl::load_qos_profiles();
  domain_ = o_.domain >= 0 ? o_.domain : idl::default_domain();
  // Without a launch's epoch the process's own start is the epoch: at speed 1 the swarm clock is
  // then the wall clock, shared by every agent on synchronised hosts.
  const std::uint64_t wall_t0 = stamp::wall_clock_ns();
  const Fleet::Clock clock{o_.epoch_ns < 0 ? wall_t0 : static_cast<std::uint64_t>(o_.epoch_ns),
                           o_.speed};
  if (const int bad = o_.link.rfind("xbee:", 0) == 0 ? open_radio(clock) : open_dds(clock))
    return bad;
  if (!faults_.empty()) {
    node_ ? node_->set_faults(FaultSchedule(faults_)) : radio_->set_faults(FaultSchedule(faults_));
    spdlog::warn("vehicles {}: {} fault(s) injected (--inject)", config::format_ids(ids_),
                 faults_.size());
  }
  if (const int bad = open_log()) return bad;
  if (radio_) {
    spdlog::info("vehicle {} ({}) on radio {}, speed {}x", ids_.front(), vehicle_.name,
                 o_.link.substr(5), o_.speed);
  } else {
    spdlog::info("vehicles {} ({}) on domain {}, speed {}x", config::format_ids(ids_),
                 vehicle_.name, domain_, o_.speed);
  }
  if (o_.speed != 1.0 && o_.epoch_ns < 0) {
    spdlog::warn(
        "at {}x without --epoch-ns the swarm clock is this process's own: vehicles of other "
        "processes cannot start plans with these (swarm-gs launch gives them one epoch)",
        o_.speed);
  }
  fly(clock);
  summarise();
  if (o_.json) std::cout << summary_.dump(2) << std::endl;
  return 0;
}

int run(const Options& o) {
  try {
    return Run(o).run();
  } catch (const idl::DdsError& e) {
    spdlog::error("{}", e.what());
    if (o.json) swarm::cli::print_error(swarm::cli::error_json("dds", e.what()));
    return 1;
  } catch (const mcap::McapError& e) {
    spdlog::error("--log: {}", e.what());  // what was logged before stays readable
    if (o.json) {
      swarm::cli::print_error(swarm::cli::error_json(
          "write_failed", std::string("--log: ") + e.what(), {{"file", o.log}}));
    }
    return 1;
  }
}

}  // namespace

Command add_run(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "run", "Fly simulated vehicles in real time on DDS (or one on an XBee radio)");
  CLI::Option* id =
      sub->add_option("--id", o->id, "Vehicle id (1-65535)")->check(CLI::Range(1, 65535));
  CLI::Option* ids = sub->add_option("--ids", o->ids,
                                     "Many vehicles in this process, e.g. 1-100 (one participant)");
  id->excludes(ids);
  sub->callback([id, ids] {
    if (id->count() + ids->count() == 0) throw CLI::RequiredError("--id or --ids");
  });
  sub->add_option("--vehicle", o->vehicle,
                  "Vehicle file (default configs/vehicles/tricopter-2015.yaml)");
  sub->add_option("--domain", o->domain, "DDS domain (default $SWARM_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  sub->add_option(
      "--secure", o->secure,
      "DDS Security: the identity folder of scripts/make-certs.sh covering these vehicles");
  swarm::cli::add_discovery_options(*sub, o->discovery);
  sub->add_option("--controller", o->controller, "Override the vehicle file's controller")
      ->check(CLI::IsMember({"mpc", "pid"}));
  sub->add_option("--start", o->start,
                  "Start position x,y,z [m] (on the ground: z = 0); with --ids the first of a 1 m "
                  "grid, or x,y,z of every vehicle in order")
      ->delimiter(',')
      ->check(kFinite)
      ->expected(3, 3 * 65535);
  sub->add_option("--speed", o->speed, "Run K times faster than real time")
      ->check(CLI::Range(0.01, 100.0));
  sub->add_option("--telemetry-hz", o->telemetry_hz, "Telemetry rate (wall clock)")
      ->check(CLI::Range(0.1, 500.0));
  sub->add_option("--seed", o->seed, "Seed of sensor noise (default: the id)");
  sub->add_option("--duration", o->duration_s,
                  "Stop after this much simulated time [s] (0: run until signalled)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
      "--log", o->log,
      "Write every control step (estimator, reference, input, QP, truth) into this MCAP file");
  sub->add_option("--link", o->link,
                  "dds (default), or xbee:DEVICE: speak only XBee API frames on that serial "
                  "device, as the MCU");
  sub->add_option("--radios", o->radios,
                  "With --link xbee: the radios file (default configs/radios.yaml)");
  sub->add_option(
      "--radio-state", o->radio_state,
      "With --link xbee: keep the radio session here, so that after a restart the vehicle refuses "
      "commands it executed before (recorded radio traffic played back)");
  sub->add_option("--baud", o->baud, "With --link xbee: the serial device's baud rate")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200, 230400}));
  swarm::cli::add_api_mode_option(*sub, o->api_mode,
                                  "With --link xbee: the module's API mode (AP)");
  sub->add_option(
      "--inject", o->inject,
      "Inject a fault, KIND@START[+DURATION][:X,Y,Z] in simulated seconds: flow@12 (the flow "
      "stops), sonar@12+3 (silent for 3 s), gust@20+1.5:1,0,0 (a push [m/s^2]); repeatable");
  sub->add_flag(
      "--json", o->json,
      "At the end, print what the vehicles did as JSON on stdout (commands executed and refused, "
      "resends answered, the radio's counters, the log); refused to start: the error (kind, "
      "message, file, option, ...)");
  sub->add_option(
         "--epoch-ns", o->epoch_ns,
         "Shared clock of a launch: wall-clock time [ns since 1970] at which simulated time "
         "is 0 (default: this process's start)")
      ->check(CLI::NonNegativeNumber);
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::agent::cli
