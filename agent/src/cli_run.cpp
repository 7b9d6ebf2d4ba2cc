#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <memory>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/agent/fleet.hpp"
#include "swarm/agent/radio_flight.hpp"
#include "swarm/config/ids.hpp"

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
  std::string log;  // MCAP file of every control step ("": none)
  std::string link;  // "dds" (default) or "xbee:DEVICE"
  std::string radios;
  int baud = 115200;
  int api_mode = 2;
  std::vector<std::string> inject;  // faults.hpp
  std::string radio_state;          // with --link xbee: RadioFlight's state file
  std::string secure;               // DDS Security identity folder
};

int run(const Options& o) {
  // First of all: a launcher may stop us while we are still starting, and that is a clean stop.
  cli::install_stop_signals();
  std::vector<InjectedFault> faults;
  for (const std::string& f : o.inject) {
    try {
      faults.push_back(parse_fault(f));
    } catch (const std::invalid_argument& e) {
      spdlog::error("--inject {}", e.what());
      return 2;
    }
  }
  VehicleConfig vehicle;
  fw::CoreTables tables;
  try {
    vehicle = load_vehicle(o.vehicle.empty() ? config_dir() + "/vehicles/tricopter-2015.yaml"
                                             : o.vehicle);
    if (o.controller == "pid") vehicle.core.controller = fw::ControllerKind::kPid;
    if (o.controller == "mpc") vehicle.core.controller = fw::ControllerKind::kMpc;
    build_tables(vehicle, tables);
  } catch (const config::ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  try {
    idl::load_qos_profiles();
    const int domain = o.domain >= 0 ? o.domain : idl::default_domain();
    std::vector<std::uint16_t> ids;
    if (!o.ids.empty()) {
      try {
        ids = config::parse_ids(o.ids);
      } catch (const std::invalid_argument& e) {
        spdlog::error("--ids: {}", e.what());
        return 2;
      }
      if (ids.empty()) {
        spdlog::error("--ids: give ids or ranges such as 1-100, not 'all'");
        return 2;
      }
    } else {
      ids.push_back(static_cast<std::uint16_t>(o.id));
    }
    // One start for each vehicle, or several vehicles on a grid with 1 m spacing from --start.
    std::vector<Vec3> starts;
    if (o.start.size() == 3 * ids.size()) {
      for (std::size_t k = 0; k < ids.size(); ++k) {
        starts.push_back({o.start[3 * k], o.start[3 * k + 1], o.start[3 * k + 2]});
      }
    } else if (o.start.size() == 3) {
      const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(ids.size()))));
      for (std::size_t k = 0; k < ids.size(); ++k) {
        starts.push_back({o.start[0] + static_cast<double>(k % side),
                          o.start[1] + static_cast<double>(k / side), o.start[2]});
      }
    } else {
      spdlog::error("--start: give x,y,z, or x,y,z for each of the {} vehicles ({} values given)",
                    ids.size(), o.start.size());
      return 2;
    }
    // Without a launch's epoch the process's own start is the epoch: at speed 1 the swarm clock is
    // then the wall clock, shared by every agent on synchronised hosts.
    const std::uint64_t wall_t0 = idl::wall_clock_ns();
    const Fleet::Clock swarm_clock{o.epoch_ns < 0 ? wall_t0 : static_cast<std::uint64_t>(o.epoch_ns), o.speed};
    // The vehicles' link: a DDS participant of their own, or an XBee radio and nothing else.
    std::unique_ptr<PeerWatch> peers;
    std::unique_ptr<idl::Participant> participant;
    std::unique_ptr<FleetLink> link;
    std::unique_ptr<XbeePort> port;
    std::unique_ptr<RadioFlight> radio;
    std::unique_ptr<Fleet> node;
    if (o.link.rfind("xbee:", 0) == 0) {
      if (ids.size() != 1) {
        spdlog::error("--link xbee: one vehicle per radio: give --id, not --ids");
        return 2;
      }
      if (!o.secure.empty()) {
        spdlog::error("--secure is DDS Security, for a vehicle on DDS; a radio vehicle's link is secured by its "
                      "radio key (the bridge's identity speaks for it on DDS)");
        return 2;
      }
      config::RadiosConfig radios;
      const std::string radios_path = o.radios.empty() ? config_dir() + "/radios.yaml" : o.radios;
      try {
        radios = config::load_radios(radios_path);
      } catch (const config::ConfigError& e) {
        spdlog::error("{}", e.what());
        return 2;
      }
      const config::RadioEntry* entry = radios.find(ids.front());
      if (!entry) {
        spdlog::error("--link {}: {} has no radio for vehicle {}", o.link, radios_path, ids.front());
        return 2;
      }
      try {
        port = std::make_unique<XbeePort>(o.link.substr(5), o.baud,
                                          o.api_mode == 1 ? fw::XbeeApiMode::kUnescaped : fw::XbeeApiMode::kEscaped,
                                          ids.front());
      } catch (const serial::SerialError& e) {
        spdlog::error("--link: {}", e.what());
        return 2;
      }
      try {
        radio = std::make_unique<RadioFlight>(vehicle, tables, *entry, starts.front(), o.seed ? o.seed : ids.front(),
                                              *port, swarm_clock.epoch_ns, o.radio_state);
      } catch (const std::runtime_error& e) {
        spdlog::error("--radio-state {}", e.what());
        return 2;
      }
    } else if (!o.radio_state.empty()) {
      spdlog::error("--radio-state is for a vehicle on a radio (--link xbee:DEVICE)");
      return 2;
    } else if (!o.link.empty() && o.link != "dds") {
      spdlog::error("--link {}: give dds or xbee:DEVICE", o.link);
      return 2;
    } else {
      if (const std::string e = idl::use_security_dir(o.secure); !e.empty()) {
        spdlog::error("--secure: {}", e);
        return 2;
      }
      peers = std::make_unique<PeerWatch>(ids, idl::wall_clock_ns());
      participant = std::make_unique<idl::Participant>(domain, peers->participant_name(), peers.get());
      link = std::make_unique<DdsLink>(*participant, *peers);
      node = std::make_unique<Fleet>(*link, vehicle, tables, ids, starts, o.seed ? o.seed : ids.front(), swarm_clock);
    }
    if (!faults.empty()) {
      node ? node->set_faults(FaultSchedule(faults)) : radio->set_faults(FaultSchedule(faults));
      spdlog::warn("vehicles {}: {} fault(s) injected (--inject)", config::format_ids(ids), faults.size());
    }
    // The onboard log: flushed every half second, so a vehicle killed outright loses at most that.
    std::unique_ptr<mcap::McapWriter> log_file;
    std::unique_ptr<VehicleLogWriter> log;
    if (!o.log.empty()) {
      std::error_code ec;
      if (std::filesystem::exists(o.log, ec)) {
        spdlog::error("--log {}: exists; the vehicle does not replace a log", o.log);
        return 2;
      }
      try {
        log_file = std::make_unique<mcap::McapWriter>(o.log);
        log = std::make_unique<VehicleLogWriter>(*log_file, ids);
      } catch (const mcap::McapError& e) {
        spdlog::error("--log: {}", e.what());
        return 1;
      }
      node ? node->set_log(log.get()) : radio->set_log(log.get());
    }
    if (radio) {
      spdlog::info("vehicle {} ({}) on radio {}, speed {}x", ids.front(), vehicle.name, o.link.substr(5), o.speed);
    } else {
      spdlog::info("vehicles {} ({}) on domain {}, speed {}x", config::format_ids(ids), vehicle.name, domain, o.speed);
    }
    if (o.speed != 1.0 && o.epoch_ns < 0) {
      spdlog::warn("at {}x without --epoch-ns the swarm clock is this process's own: vehicles of other "
                   "processes cannot start plans with these (swarm-gs launch gives them one epoch)", o.speed);
    }

    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    // Simulated time at t0: how far the swarm clock has run since its epoch.
    const double sim_t0 = (static_cast<double>(idl::wall_clock_ns()) -
                           static_cast<double>(swarm_clock.epoch_ns)) * 1e-9 * o.speed;
    // At low speeds a control period is long in wall time; the loop still turns at least every
    // 50 ms so that status (and with it liveliness, 1 s lease) keeps flowing.
    const auto wall_period =
        std::chrono::duration<double>(std::min(vehicle.core.period_s / o.speed, 0.05));
    const auto telemetry_every = std::chrono::duration<double>(1.0 / o.telemetry_hz);
    const auto status_every = std::chrono::duration<double>(1.0 / o.status_hz);
    auto next_telemetry = t0, next_status = t0, next_flush = t0;
    while (!cli::stop_requested()) {
      const auto now = clock::now();
      const double sim_t = sim_t0 + std::chrono::duration<double>(now - t0).count() * o.speed;
      if (o.duration_s > 0 && sim_t >= o.duration_s) break;
      if (radio) {
        radio->advance_to(sim_t);  // telemetry and status after each step, within the radio's budget
      } else {
        node->advance_to(sim_t);
      }
      if (node && now >= next_telemetry) {
        node->publish_telemetry();
        next_telemetry += std::chrono::duration_cast<clock::duration>(telemetry_every);
      }
      if (log_file && now >= next_flush) {
        log_file->flush();
        next_flush = now + std::chrono::milliseconds(500);
      }
      if (node && now >= next_status) {
        node->publish_status();
        next_status += std::chrono::duration_cast<clock::duration>(status_every);
      }
      std::this_thread::sleep_until(now + std::chrono::duration_cast<clock::duration>(wall_period));
    }
    spdlog::info("vehicles {} stopping", config::format_ids(ids));
    if (node) {
      for (const std::string& c : node->counts()) spdlog::info("{}", c);
    }
    if (radio) {
      const fw::RadioVehicleCounters& c = radio->vehicle().counters();
      const fw::RadioEndpointCounters& e = radio->vehicle().endpoint().counters();
      const XbeePortCounters p = port->counters();
      spdlog::info("vehicle {}: {} commands executed, {} refused", radio->id(), c.commands_executed, c.commands_refused);
      spdlog::info("radio: {} packets executed, {} resends answered again, {} forged and {} replayed refused; "
                   "telemetry {} sent, {} left out for the budget; {} bytes written, {} bad frames",
                   radio->vehicle().endpoint().gate_counters().executed, e.duplicates, e.forged, e.replayed,
                   c.telemetry_sent, radio->vehicle().budget().skipped_telemetry(), p.bytes_sent, p.frames_bad);
    }
    if (log_file) {
      node ? node->set_log(nullptr) : radio->set_log(nullptr);
      log_file->close();
      spdlog::info("log {}: {} control steps", o.log, log_file->message_count());
    }
  } catch (const idl::DdsError& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const mcap::McapError& e) {
    spdlog::error("--log: {}", e.what());  // what was logged before stays readable
    return 1;
  }
  return 0;
}

}  // namespace

Command add_run(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("run", "Fly simulated vehicles in real time on DDS (or one on an XBee radio)");
  CLI::Option* id = sub->add_option("--id", o->id, "Vehicle id (1-65535)")->check(CLI::Range(1, 65535));
  CLI::Option* ids = sub->add_option("--ids", o->ids, "Many vehicles in this process, e.g. 1-100 (one participant)");
  id->excludes(ids);
  sub->callback([id, ids] {
    if (id->count() + ids->count() == 0) throw CLI::RequiredError("--id or --ids");
  });
  sub->add_option("--vehicle", o->vehicle, "Vehicle file (default configs/vehicles/tricopter-2015.yaml)");
  sub->add_option("--domain", o->domain, "DDS domain (default $SWARM_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  sub->add_option("--secure", o->secure,
                  "DDS Security: the identity folder of scripts/make-certs.sh covering these vehicles");
  sub->add_option("--controller", o->controller, "Override the vehicle file's controller")
      ->check(CLI::IsMember({"mpc", "pid"}));
  sub->add_option("--start", o->start,
                  "Start position x,y,z [m] (on the ground: z = 0); with --ids the first of a 1 m "
                  "grid, or x,y,z of every vehicle in order")
      ->delimiter(',')->check(kFinite)->expected(3, 3 * 65535);
  sub->add_option("--speed", o->speed, "Run K times faster than real time")
      ->check(CLI::Range(0.01, 100.0));
  sub->add_option("--telemetry-hz", o->telemetry_hz, "Telemetry rate (wall clock)")
      ->check(CLI::Range(0.1, 500.0));
  sub->add_option("--seed", o->seed, "Seed of sensor noise (default: the id)");
  sub->add_option("--duration", o->duration_s, "Stop after this much simulated time [s] (0: run until signalled)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--log", o->log,
                  "Write every control step (estimator, reference, input, QP, truth) into this MCAP file");
  sub->add_option("--link", o->link,
                  "dds (default), or xbee:DEVICE: speak only XBee API frames on that serial device, as the MCU");
  sub->add_option("--radios", o->radios, "With --link xbee: the radios file (default configs/radios.yaml)");
  sub->add_option("--radio-state", o->radio_state,
                  "With --link xbee: keep the radio session here, so that after a restart the vehicle refuses "
                  "commands it executed before (recorded radio traffic played back)");
  sub->add_option("--baud", o->baud, "With --link xbee: the serial device's baud rate")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200, 230400}));
  sub->add_option("--api-mode", o->api_mode, "With --link xbee: the module's API mode (AP)")
      ->check(CLI::IsMember({1, 2}));
  sub->add_option("--inject", o->inject,
                  "Inject a fault, KIND@START[+DURATION][:X,Y,Z] in simulated seconds: flow@12 (the flow "
                  "stops), sonar@12+3 (silent for 3 s), gust@20+1.5:1,0,0 (a push [m/s^2]); repeatable");
  sub->add_option("--epoch-ns", o->epoch_ns,
                  "Shared clock of a launch: wall-clock time [ns since 1970] at which simulated time "
                  "is 0 (default: this process's start)")
      ->check(CLI::NonNegativeNumber);
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::agent::cli
