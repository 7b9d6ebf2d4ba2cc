// swarm-bridge --port DEV --radios FILE: the radio vehicles on DDS (radio_bridge.hpp) through the
// coordinator module on a serial device, which may go away and come back.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "cli.hpp"
#include "swarm/bridge/radio_bridge.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/config/config_dir.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/firmware/xbee_frame.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/serial/serial_port.hpp"

namespace swarm::bridge::cli {

namespace {

// Why the bridge will not start: said in the log and, for --json, as the document on stdout.
struct Refusal {
  int status;
  std::string kind;
  std::string message;
  nlohmann::json where;
};

int refuse(const BridgeCliOptions& o, const Refusal& r) {
  spdlog::error("{}", r.message);
  if (o.json) swarm::cli::print_error(swarm::cli::error_json(r.kind, r.message, r.where));
  return r.status;
}

nlohmann::json counters_json(const RadioBridge::VehicleCounters& c) {
  return {{"packets_in", c.packets_in},
          {"packets_bad", c.packets_bad},
          {"bytes_up", c.bytes_up},
          {"bytes_down", c.bytes_down},
          {"acks_forged", c.acks_forged},
          {"delivery_failures", c.delivery_failures},
          {"commands_failed", c.commands_failed},
          {"heartbeats_sent", c.heartbeats_sent},
          {"sessions_granted", c.sessions_granted}};
}

// "~/.swarm-bridge-session" in the home folder ($HOME, else /tmp); any other path as it is.
std::string session_file_of(const std::string& option) {
  if (option != "~/.swarm-bridge-session") return option;
  const char* home = std::getenv("HOME");
  return std::string(home && *home ? home : "/tmp") + "/.swarm-bridge-session";
}

// The vehicles of the radios file this bridge serves, and those with clocks of their own; on bad
// input, why not.
std::optional<Refusal> load_served(const BridgeCliOptions& o, config::RadiosConfig& radios,
                                   std::set<std::uint16_t>& own_clock) {
  const std::string radios_path =
      o.radios.empty() ? config::config_dir() + "/radios.yaml" : o.radios;
  try {
    radios = config::load_radios(radios_path);
  } catch (const config::ConfigError& e) {
    return Refusal{
        2, "config", e.what(), {{"file", e.file()}, {"line", e.line()}, {"key", e.key()}}};
  }
  try {
    if (!o.vehicles.empty()) {
      const std::vector<std::uint16_t> served = config::parse_ids(o.vehicles);
      for (std::uint16_t id : served) {
        if (!radios.find(id)) {
          return Refusal{2,
                         "no_radio",
                         fmt::format("--vehicles: {} has no radio for vehicle {}", radios_path, id),
                         {{"file", radios_path}, {"vehicle", id}}};
        }
      }
      std::erase_if(radios.vehicles, [&](const auto& e) {
        return std::find(served.begin(), served.end(), e.first) == served.end();
      });
    }
    if (!o.own_clock.empty()) {
      for (std::uint16_t id : config::parse_ids(o.own_clock)) own_clock.insert(id);
    }
  } catch (const std::invalid_argument& e) {
    return Refusal{2,
                   "bad_option",
                   fmt::format("--vehicles/--own-clock: {}", e.what()),
                   {{"option", "--vehicles/--own-clock"}}};
  }
  return std::nullopt;
}

BridgeOptions bridge_options(const BridgeCliOptions& o, const std::set<std::uint16_t>& own_clock) {
  BridgeOptions options;
  if (o.epoch_ns >= 0) options.epoch_ns = static_cast<std::uint64_t>(o.epoch_ns);
  options.clock_rate = o.speed;
  options.session_file = o.session_file;
  options.own_clock = own_clock;
  return options;
}

// The coordinator module on its serial device, which may go away and come back: what it
// received goes to the bridge, what the bridge has due goes to it.
class Coordinator {
 public:
  Coordinator(const BridgeCliOptions& o, std::unique_ptr<serial::SerialPort> port)
      : o_(o), mode_(o.api_mode), port_(std::move(port)), decoder_(mode_) {}

  // One turn of the loop: the device reopened if it is due, its frames in, DDS polled, frames out.
  void turn(RadioBridge& bridge) {
    reopen_if_due(std::chrono::steady_clock::now());
    try {
      if (port_) {
        receive(bridge);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      bridge.poll_dds();
      send_due(bridge);
    } catch (const serial::SerialError& e) {
      spdlog::warn("bridge: {}; reopening it every 0.5 s", e.what());
      ++port_lost_;
      port_.reset();
    }
    bridge.housekeeping(std::chrono::steady_clock::now());
  }

  // How often the device went away, and came back (a USB module unplugged and plugged in again).
  std::uint64_t port_lost() const { return port_lost_; }
  std::uint64_t reconnects() const { return reconnects_; }

 private:
  void reopen_if_due(std::chrono::steady_clock::time_point now) {
    if (port_ || now < next_open_) return;
    next_open_ = now + std::chrono::milliseconds(500);
    try {
      port_ = std::make_unique<serial::SerialPort>(o_.port, o_.baud);
      decoder_.reset();
      ++reconnects_;
      spdlog::info("bridge: {} is back", o_.port);
    } catch (const serial::SerialError&) {
    }
  }

  // Every frame waiting on the device: received RF data and delivery reports.
  void receive(RadioBridge& bridge) {
    port_->wait_readable(5);
    for (std::size_t n; (n = port_->read(buf_, sizeof buf_)) > 0;) {
      for (std::size_t i = 0; i < n; ++i) {
        if (decoder_.push(buf_[i]) != fw::XbeePush::kFrame) continue;
        fw::XbeeReceivePacket rx;
        fw::XbeeTransmitStatus ts;
        if (fw::xbee_parse(decoder_.frame_data(), decoder_.frame_length(), rx) ==
            fw::XbeeParseError::kOk) {
          bridge.on_receive(rx.source64, rx.rf_data, rx.rf_length,
                            std::chrono::steady_clock::now());
        } else if (fw::xbee_parse(decoder_.frame_data(), decoder_.frame_length(), ts) ==
                   fw::XbeeParseError::kOk) {
          bridge.on_transmit_status(ts.frame_id, ts.delivery_status, ts.retry_count);
        }
      }
    }
    bridge.set_frame_errors(decoder_.counters().frames_good, decoder_.counters().bad_checksum);
  }

  void send_due(RadioBridge& bridge) {
    // A coordinator buffers a few frames only (a full buffer refuses with 0x32): no more than
    // kFramesInFlight await their Transmit Status; the rest wait in the retry queues.
    constexpr std::size_t kFramesInFlight = 3;
    const auto t = std::chrono::steady_clock::now();
    const std::size_t busy = bridge.frames_unconfirmed(t);
    for (const RadioOut& out :
         bridge.due(t, port_ && busy < kFramesInFlight ? kFramesInFlight - busy : 0)) {
      if (!port_) continue;  // the queue resends it when the device is back
      fw::XbeeTransmitRequest tx;
      tx.frame_id = out.frame_id;
      tx.destination64 = out.destination;
      tx.destination16 = fw::kXbeeUnknown16;
      std::memcpy(tx.rf_data, out.rf.data(), out.rf.size());
      tx.rf_length = out.rf.size();
      std::uint8_t wire[fw::kXbeeMaxEncodedFrame];
      const std::size_t w = fw::xbee_encode(mode_, tx, wire, sizeof wire);
      if (w) port_->write(wire, w);
    }
  }

  const BridgeCliOptions& o_;
  fw::XbeeApiMode mode_;
  std::unique_ptr<serial::SerialPort> port_;
  fw::XbeeDecoder decoder_;
  std::chrono::steady_clock::time_point next_open_ = std::chrono::steady_clock::now();
  std::uint8_t buf_[1024];
  std::uint64_t port_lost_ = 0, reconnects_ = 0;
};

// What the bridge did, for --json: the device's losses and returns, each vehicle's counters.
nlohmann::json summary_json(const BridgeCliOptions& o, int domain,
                            const config::RadiosConfig& radios, const RadioBridge& bridge,
                            const Coordinator& coordinator) {
  nlohmann::json vehicles = nlohmann::json::array();
  for (const auto& [id, entry] : radios.vehicles) {
    nlohmann::json v = {{"id", id}};
    if (const RadioBridge::VehicleCounters* c = bridge.counters(id)) v.update(counters_json(*c));
    vehicles.push_back(v);
  }
  return {{"port", o.port},
          {"domain", domain},
          {"port_lost", coordinator.port_lost()},
          {"reconnects", coordinator.reconnects()},
          {"vehicles", vehicles}};
}

int run(const BridgeCliOptions& options_in) {
  BridgeCliOptions o = options_in;
  o.session_file = session_file_of(o.session_file);
  if (const auto e = idl::use_security_dir(o.secure)) {
    return refuse(o, {2,
                      "security",
                      fmt::format("--secure: {}", e->what()),
                      {{"file", e->file()}, {"problem", to_string(e->problem())}}});
  }
  if (const auto e = idl::use_discovery(o.discovery.mode, o.discovery.servers)) {
    return refuse(o, {2, "discovery", e->what(), {{"option", e->where()}}});
  }
  config::RadiosConfig radios;
  std::set<std::uint16_t> own_clock;
  if (const auto r = load_served(o, radios, own_clock)) return refuse(o, *r);
  std::unique_ptr<serial::SerialPort> port;
  try {
    port = std::make_unique<serial::SerialPort>(o.port, o.baud);
  } catch (const serial::SerialError& e) {
    return refuse(o, {2, "serial", fmt::format("--port: {}", e.what()), {{"device", o.port}}});
  }
  nlohmann::json summary;
  try {
    idl::load_qos_profiles();
    const int domain = o.domain >= 0 ? o.domain : idl::default_domain();
    idl::Participant participant(domain, "swarm-bridge");
    RadioBridge bridge(participant, radios, bridge_options(o, own_clock));
    spdlog::info("bridge: {} radio vehicles through {} (AP={}) on domain {}",
                 radios.vehicles.size(), o.port, fw::ap_parameter(o.api_mode), domain);
    Coordinator coordinator(o, std::move(port));
    while (!swarm::cli::stop_requested()) coordinator.turn(bridge);
    summary = summary_json(o, domain, radios, bridge, coordinator);
  } catch (const idl::DdsError& e) {
    return refuse(o, {1, "dds", e.what(), nlohmann::json::object()});
  }
  spdlog::info("bridge: stopped");
  if (o.json) std::cout << summary.dump(2) << std::endl;
  return 0;
}

}  // namespace

void add_bridge_options(CLI::App& app, BridgeCliOptions& o) {
  app.add_option("--port", o.port,
                 "Serial device of the coordinator XBee (a USB module, or radio-sim's pty)");
  app.add_option("--baud", o.baud, "Its baud rate")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200, 230400}));
  swarm::cli::add_api_mode_option(app, o.api_mode, "Its API mode (AP)");
  app.add_option("--radios", o.radios, "Radios file (default configs/radios.yaml)");
  app.add_option("--domain", o.domain, "DDS domain (default $SWARM_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--secure", o.secure,
                 "DDS Security: the bridge's identity folder of scripts/make-certs.sh");
  swarm::cli::add_discovery_options(app, o.discovery);
  app.add_option("--epoch-ns", o.epoch_ns,
                 "Swarm clock at the vehicles' control step 0 [ns since 1970] (a launch's epoch; "
                 "default: estimated)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--session-file", o.session_file,
                 "Where the radio session is kept across restarts (default "
                 "~/.swarm-bridge-session; \"\": not kept)");
  app.add_option("--speed", o.speed, "Swarm-clock seconds per wall second (a launch's speed)")
      ->check(CLI::Range(0.01, 100.0));
  app.add_option("--vehicles", o.vehicles,
                 "Serve only these vehicles of the radios file, e.g. 1-4 (default: all)");
  app.add_option(
      "--own-clock", o.own_clock,
      "Vehicles whose control steps count from their own boot (hardware, QEMU), e.g. 1,2: "
      "their clock is estimated from their statuses even with --epoch-ns");
  app.add_flag("--json", o.json,
               "At the end, print what the bridge did as JSON on stdout (how often the device "
               "went away and came back, each vehicle's counters), or why it refused to start "
               "(kind, message, file, ...)");
}

int run_bridge(const BridgeCliOptions& o) { return run(o); }

}  // namespace swarm::bridge::cli
