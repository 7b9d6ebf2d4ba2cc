// swarm-agent hil --serial DEV: the plant and sensors of one vehicle in real time against a flight
// image on the other end of a serial device (QEMU's -serial pty, or a USB serial adapter on the
// real board's sensor port). Its simulated truth goes on DDS like any simulated vehicle's.
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "swarm/agent/hil_plant.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/serial/serial_port.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::agent::cli {

namespace {

struct Options {
  std::string serial;
  int baud = 115200;
  std::string vehicle;
  std::vector<double> start{0, 0, 0};
  int id = 1;
  int domain = -1;
  std::string secure;  // DDS Security identity folder
  swarm::cli::DiscoveryOptions discovery;
  std::uint64_t seed = 1;
  double duration_s = 0;
  bool json = false;
  HilFaults faults;
  double truth_hz = 20;
};

msg::Vec3 to_msg(const Vec3& v) {
  msg::Vec3 m;
  m.x(static_cast<float>(v[0]));
  m.y(static_cast<float>(v[1]));
  m.z(static_cast<float>(v[2]));
  return m;
}

nlohmann::json report(const HilPlant& hil, double elapsed_s) {
  const HilCounters& c = hil.counters();
  const fw::MavlinkSysStatus& s = hil.sys_status();
  const fw::MavlinkDecoderCounters& d = hil.decoder_counters();
  const PlantState& t = hil.truth();
  nlohmann::json pulses = nlohmann::json::array();
  for (int ch = 0; ch < fw::kPpmChannels; ++ch) pulses.push_back(hil.pulses().width_us[ch]);
  return {
      {"elapsed_s", elapsed_s},
      {"steps", c.steps},
      {"flow_sent", c.flow_sent},
      {"frames_corrupted", c.frames_corrupted},
      {"servo_messages", c.servo_messages},
      {"servo_rate_hz", elapsed_s > 0 ? static_cast<double>(c.servo_messages) / elapsed_s : 0.0},
      {"servo_during_stall", c.servo_during_stall},
      {"pulses_us", pulses},
      {"heartbeats", c.heartbeats},
      {"image_mode", hil.heartbeat().custom_mode},
      {"image_armed", (hil.heartbeat().base_mode & 128) != 0},
      {"sys_status", c.sys_status},
      {"image_status",
       {{"load_permille", s.load},
        {"malformed_frames", s.errors_comm},
        {"missed_steps", s.errors_count[0]},
        {"driver_errors", s.errors_count[1]},
        {"flow_rejected", s.errors_count[2]},
        {"crash_kind", s.errors_count[3]}}},
      // The image's painted stack never written (MEMINFO; null before the first).
      {"stack_untouched_bytes",
       c.meminfo > 0 ? nlohmann::json(hil.meminfo().freemem32) : nlohmann::json()},
      {"from_image",
       {{"messages", d.messages}, {"bad_crc", d.bad_crc}, {"skipped_bytes", d.skipped_bytes}}},
      {"truth_m", {t.position_m[0], t.position_m[1], t.position_m[2]}},
  };
}

int run(const Options& o) {
  VehicleConfig vehicle;
  std::unique_ptr<serial::SerialPort> port;
  try {
    vehicle = load_vehicle(o.vehicle.empty() ? config_dir() + "/vehicles/tricopter-2015.yaml"
                                             : o.vehicle);
    port = std::make_unique<serial::SerialPort>(o.serial, o.baud);
  } catch (const config::ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const serial::SerialError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (const auto e = idl::use_security_dir(o.secure)) {
    spdlog::error("--secure: {}", e->what());
    return 2;
  }
  if (const auto e = idl::use_discovery(o.discovery.mode, o.discovery.servers)) {
    spdlog::error("{}", e->what());
    return 2;
  }
  std::unique_ptr<idl::Participant> participant;
  idl::dds::DataWriter* truth_writer = nullptr;
  try {
    idl::load_qos_profiles();
    participant = std::make_unique<idl::Participant>(
        o.domain >= 0 ? o.domain : idl::default_domain(), "swarm-agent hil");
    truth_writer = participant->writer(
        participant->topic<msg::SimTruthPubSubType>(idl::kSimTruthTopic), "telemetry_writer",
        nullptr, {idl::vehicle_partition(static_cast<std::uint16_t>(o.id))});
  } catch (const idl::DdsError& e) {
    spdlog::error("DDS: {}", e.what());
    return 1;
  }
  cli::install_stop_signals();
  HilPlant hil(vehicle, {o.start[0], o.start[1], o.start[2]}, o.seed, o.faults);
  spdlog::info("hil: vehicle {} ({}) on {}", o.id, vehicle.name, o.serial);

  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration<double>(vehicle.core.period_s);
  const auto started = clock::now();
  const int truth_every =
      std::max(1, static_cast<int>(1.0 / (o.truth_hz * vehicle.core.period_s) + 0.5));
  std::vector<std::uint8_t> out;
  std::uint8_t in[512];
  double t = 0;
  // The device going away (the image stopped, a USB adapter pulled) is logged and it is reopened
  // every half second until it is back; the plant flies on meanwhile with the pulses it had.
  auto next_open = started;
  std::uint64_t port_lost = 0;
  for (std::uint64_t k = 0; !cli::stop_requested(); ++k) {
    t = static_cast<double>(k) * vehicle.core.period_s;
    if (o.duration_s > 0 && t >= o.duration_s) break;
    std::this_thread::sleep_until(
        started + std::chrono::duration_cast<clock::duration>(period * static_cast<double>(k)));
    if (!port && clock::now() >= next_open) {
      next_open = clock::now() + std::chrono::milliseconds(500);
      try {
        port = std::make_unique<serial::SerialPort>(o.serial, o.baud);
        spdlog::info("hil: {} is back", o.serial);
      } catch (const serial::SerialError&) {
      }
    }
    out.clear();
    try {
      if (port) {
        for (std::size_t n; (n = port->read(in, sizeof in)) > 0;) hil.receive(in, n);
      }
      hil.step(t, out);
      if (port && !out.empty()) port->write(out.data(), out.size());
    } catch (const serial::SerialError& e) {
      if (!cli::stop_requested()) spdlog::warn("hil: {}: {}; reopening it", o.serial, e.what());
      port.reset();
      ++port_lost;
    }
    if (k % static_cast<std::uint64_t>(truth_every) == 0) {
      msg::SimTruth truth;
      truth.vehicle_id(static_cast<std::uint16_t>(o.id));
      truth.sample_stamp_ns(stamp::wall_clock_ns());
      const PlantState& p = hil.truth();
      truth.position_m(to_msg(p.position_m));
      truth.velocity_m_s(to_msg(p.velocity_m_s));
      truth_writer->write(&truth);
    }
  }
  const double elapsed = std::chrono::duration<double>(clock::now() - started).count();
  nlohmann::json r = report(hil, elapsed);
  r["port_lost"] = port_lost;
  std::cout << (o.json ? r.dump() : r.dump(2)) << '\n';
  return 0;
}

}  // namespace

Command add_hil(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("hil",
                                     "Hardware in the loop: the plant and sensors of one vehicle "
                                     "against a flight image on a serial "
                                     "device (OPTICAL_FLOW out, SERVO_OUTPUT_RAW in)");
  sub->add_option("--serial", o->serial,
                  "The image's sensor port (QEMU's -serial pty, or a serial adapter)")
      ->required();
  sub->add_option("--baud", o->baud, "Baud rate of the serial device")->check(CLI::PositiveNumber);
  sub->add_option("--vehicle", o->vehicle,
                  "Vehicle file (default configs/vehicles/tricopter-2015.yaml)");
  sub->add_option("--start", o->start, "Where the vehicle stands, x,y,z [m]")
      ->delimiter(',')
      ->check(kFinite)
      ->expected(3);
  sub->add_option("--id", o->id, "Vehicle id of its simulated truth on DDS (1-65535)")
      ->check(CLI::Range(1, 65535));
  sub->add_option("--domain", o->domain, "DDS domain (default $SWARM_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  sub->add_option("--secure", o->secure,
                  "DDS Security: the identity folder of scripts/make-certs.sh for this vehicle");
  swarm::cli::add_discovery_options(*sub, o->discovery);
  sub->add_option("--seed", o->seed, "Seed of the sensor noise");
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: until signalled)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", o->json, "Print the report as one JSON line");
  sub->add_option("--corrupt-every", o->faults.corrupt_every,
                  "Corrupt every Nth flow frame (fault injection)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--corrupt-from", o->faults.corrupt_from_s, "... from this time [s]")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--corrupt-until", o->faults.corrupt_until_s, "... until this time [s]")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--stall-at", o->faults.stall_from_s,
                  "Stop sending at this time [s] (fault injection)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--stall-for", o->faults.stall_for_s, "... for this long [s]")
      ->check(CLI::NonNegativeNumber);
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::agent::cli
