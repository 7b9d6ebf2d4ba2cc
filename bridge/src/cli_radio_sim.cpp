// swarm-bridge radio-sim: XBee modules and the air between them, each module a pseudo-terminal.
#include <fmt/format.h>
#include <poll.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "swarm/bridge/radio_air.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/cli/signals.hpp"
#include "swarm/config/config_dir.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/serial/serial_port.hpp"

namespace swarm::bridge::cli {

namespace fs = std::filesystem;

namespace {

struct Options {
  int vehicles = 3;
  std::string radios;
  AirConfig air;  // the options set some of its fields; the others keep the model's defaults
  fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
  std::string links;
  double duration_s = 0;
};

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// A refusal: said in the log, and on stdout as the document instead of the modules ({"error": ...}).
int refuse(int status, const std::string& kind, const std::string& message,
           const nlohmann::json& where = nlohmann::json::object()) {
  spdlog::error("{}", message);
  swarm::cli::print_error(swarm::cli::error_json(kind, message, where));
  return status;
}

// 2 when the radios file cannot be read or lacks a vehicle's radio.
int load_radios(const Options& o, const std::string& radios_path, config::RadiosConfig& radios) {
  try {
    radios = config::load_radios(radios_path);
  } catch (const config::ConfigError& e) {
    return refuse(2, "config", e.what(),
                  {{"file", e.file()}, {"line", e.line()}, {"key", e.key()}});
  }
  for (int id = 1; id <= o.vehicles; ++id) {
    if (!radios.find(static_cast<std::uint16_t>(id))) {
      return refuse(
          2, "no_radio",
          fmt::format("--vehicles {}: {} has no radio for vehicle {}", o.vehicles, radios_path, id),
          {{"file", radios_path}, {"vehicle", id}});
    }
  }
  return 0;
}

AirConfig air_config_of(const Options& o) {
  AirConfig air_config = o.air;
  air_config.jitter_ms = std::min(o.air.jitter_ms, o.air.latency_ms);  // no negative delays
  return air_config;
}

// The emulated modules: module i is the air's module i, on ptys[i]; 0 is the coordinator.
struct Modules {
  std::vector<serial::Pty> ptys;
  std::vector<std::string> names;
  nlohmann::json out;  // what is printed: each module's pty and address
};

// 1 when a pty cannot be opened.
int add_modules(const Options& o, const config::RadiosConfig& radios, RadioAir& air, Modules& m) {
  const fw::XbeeApiMode mode = o.api_mode;
  try {
    air.add_module(radios.coordinator, true, "coordinator", mode);
    m.ptys.emplace_back();
    m.names.push_back("coordinator");
    m.out["coordinator"] = {{"pty", m.ptys.back().path()},
                            {"address", config::format_address(radios.coordinator)}};
    for (int id = 1; id <= o.vehicles; ++id) {
      const config::RadioEntry& r = *radios.find(static_cast<std::uint16_t>(id));
      air.add_module(r.address, false, "vehicle-" + std::to_string(id), mode);
      m.ptys.emplace_back();
      m.names.push_back("vehicle-" + std::to_string(id));
      m.out["vehicles"][std::to_string(id)] = {{"pty", m.ptys.back().path()},
                                               {"address", config::format_address(r.address)}};
    }
  } catch (const serial::SerialError& e) {
    return refuse(1, "serial", fmt::format("radio-sim: {}", e.what()));
  }
  return 0;
}

// Stable names for the devices, so that users (and a restarted emulator) find them again.
// 1 when a link cannot be made.
int make_links(const Options& o, Modules& m, std::vector<fs::path>& links) {
  if (o.links.empty()) return 0;
  std::error_code ec;
  fs::create_directories(o.links, ec);
  for (std::size_t i = 0; i < m.ptys.size(); ++i) {
    const fs::path link = fs::path(o.links) / m.names[i];
    fs::remove(link, ec);
    fs::create_symlink(m.ptys[i].path(), link, ec);
    if (ec) {
      return refuse(1, "cannot_write", fmt::format("--links {}: {}", link.string(), ec.message()),
                    {{"file", link.string()}});
    }
    links.push_back(link);
  }
  m.out["links"] = o.links;
  return 0;
}

// Sleeps until a pty has input or the air's next event is due, at most 50 ms.
void wait_for_input(const RadioAir& air, std::vector<pollfd>& fds, std::int64_t now) {
  const std::int64_t next = air.next_event_ns();
  const std::int64_t wait_ns =
      std::clamp<std::int64_t>(next == RadioAir::kNever ? 50'000'000 : next - now, 0, 50'000'000);
  ::poll(fds.data(), fds.size(), static_cast<int>((wait_ns + 999'999) / 1'000'000));
}

// What the users wrote into the air, the air advanced to t_ns, what it delivered out to the users.
void exchange(RadioAir& air, std::vector<serial::Pty>& ptys, std::vector<std::uint64_t>& serial_in,
              std::int64_t t_ns) {
  std::uint8_t buf[4096];
  for (std::size_t i = 0; i < ptys.size(); ++i) {
    for (std::size_t n; (n = ptys[i].read(buf, sizeof buf)) > 0;) {
      air.feed(i, buf, n, t_ns);
      serial_in[i] += n;
    }
  }
  air.advance(t_ns);
  for (std::size_t i = 0; i < ptys.size(); ++i) {
    const std::vector<std::uint8_t> bytes = air.take_output(i);
    if (!bytes.empty()) ptys[i].write(bytes.data(), bytes.size());
  }
}

void log_channel(const RadioAir& air, std::size_t modules) {
  std::uint64_t ok = 0, failed = 0, retries = 0;
  for (std::size_t i = 0; i < modules; ++i) {
    ok += air.stats(i).deliveries_ok;
    failed += air.stats(i).deliveries_failed;
    retries += air.stats(i).retries;
  }
  spdlog::info("radio-sim: channel {:.0f} % busy, {} delivered, {} failed, {} retries",
               100 * air.channel_utilisation(), ok, failed, retries);
}

// Emulates until signalled or --duration is over, logging the channel every 10 s. serial_in: API-frame
// bytes the users wrote to each module (framing included), for the link's load. Returns when it
// started [ns].
std::int64_t emulate(const Options& o, RadioAir& air, std::vector<serial::Pty>& ptys,
                     std::vector<std::uint64_t>& serial_in) {
  std::vector<pollfd> fds;
  for (const serial::Pty& p : ptys) fds.push_back({p.master(), POLLIN, 0});
  const std::int64_t start = now_ns();
  std::int64_t next_report = start + 10'000'000'000;
  while (!swarm::cli::stop_requested()) {
    const std::int64_t now = now_ns();
    if (o.duration_s > 0 && static_cast<double>(now - start) * 1e-9 >= o.duration_s) break;
    wait_for_input(air, fds, now);
    const std::int64_t t = now_ns();
    exchange(air, ptys, serial_in, t);
    if (t >= next_report) {
      next_report += 10'000'000'000;
      log_channel(air, ptys.size());
    }
  }
  return start;
}

// The load of the run, for benchmarks: API frames from the vehicles and from the coordinator, and
// the air (payload plus the per-packet overhead of the timing model).
void log_load(const RadioAir& air, const std::vector<std::uint64_t>& serial_in,
              std::int64_t start_ns) {
  const double seconds = std::max(1e-3, static_cast<double>(now_ns() - start_ns) * 1e-9);
  std::uint64_t from_vehicles = 0, on_air = 0, ok = 0, failed = 0;
  for (std::size_t i = 0; i < serial_in.size(); ++i) {
    if (i > 0) from_vehicles += serial_in[i];
    on_air += air.stats(i).bytes_on_air;
    ok += air.stats(i).deliveries_ok;
    failed += air.stats(i).deliveries_failed;
  }
  const nlohmann::json stats = {
      {"seconds", seconds},
      {"vehicles_api_bit_s", 8.0 * static_cast<double>(from_vehicles) / seconds},
      {"coordinator_api_bit_s", 8.0 * static_cast<double>(serial_in[0]) / seconds},
      {"air_bit_s", 8.0 * static_cast<double>(on_air) / seconds},
      {"channel_busy", air.channel_utilisation()},
      {"delivered", ok},
      {"failed", failed}};
  spdlog::info("radio-sim: stopped; load {}", stats.dump());
}

int run(const Options& o) {
  const std::string radios_path =
      o.radios.empty() ? config::config_dir() + "/radios.yaml" : o.radios;
  config::RadiosConfig radios;
  if (const int rc = load_radios(o, radios_path, radios); rc != 0) return rc;
  const AirConfig air_config = air_config_of(o);
  std::unique_ptr<RadioAir> air;
  try {
    air = std::make_unique<RadioAir>(air_config);
  } catch (const std::invalid_argument& e) {
    return refuse(2, "bad_option", fmt::format("radio-sim: {}", e.what()));
  }
  Modules modules;
  if (const int rc = add_modules(o, radios, *air, modules); rc != 0) return rc;
  std::vector<fs::path> links;
  if (const int rc = make_links(o, modules, links); rc != 0) return rc;
  std::cout << modules.out.dump() << std::endl;
  spdlog::info("radio-sim: coordinator and {} vehicles, {} kbit/s, {} ms +- {} ms, loss {}, AP={}",
               o.vehicles, air_config.bandwidth_bps / 1000, air_config.latency_ms,
               air_config.jitter_ms, air_config.loss, fw::ap_parameter(o.api_mode));

  std::vector<std::uint64_t> serial_in(modules.ptys.size(), 0);
  const std::int64_t start_ns = emulate(o, *air, modules.ptys, serial_in);
  std::error_code ec;
  for (const fs::path& l : links) fs::remove(l, ec);
  log_load(*air, serial_in, start_ns);
  return 0;
}

}  // namespace

Command add_radio_sim(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "radio-sim",
      "Emulate XBee modules (a coordinator and one per vehicle) and the air between them on ptys; "
      "stdout: one JSON object, each module's pty and address (or the error: kind, message, "
      "file, ...)");
  sub->option_defaults()->always_capture_default();  // --help shows the air model's defaults
  sub->add_option("--vehicles", o->vehicles,
                  "Vehicles 1..N (each needs an entry in the radios file)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--radios", o->radios, "Radios file (default configs/radios.yaml)");
  sub->add_option("--latency-ms", o->air.latency_ms, "Mean one-way delay on an idle channel [ms]")
      ->check(CLI::Range(0.0, 10000.0));
  sub->add_option("--jitter-ms", o->air.jitter_ms, "Half-width of the delay's uniform jitter [ms]")
      ->check(CLI::Range(0.0, 10000.0));
  sub->add_option_function<double>(
         "--kbps", [o](double kbps) { o->air.bandwidth_bps = kbps * 1000; },
         "Shared channel rate [kbit/s]")
      ->default_str(fmt::format("{}", o->air.bandwidth_bps / 1000))
      ->check(CLI::Range(0.1, 1000.0));
  sub->add_option("--loss", o->air.loss, "Probability one over-the-air attempt is lost")
      ->check(CLI::Range(0.0, 1.0));
  swarm::cli::add_api_mode_option(*sub, o->api_mode, "XBee API mode of every module (AP)");
  sub->add_option("--route-spikes", o->air.route_discovery,
                  "Probability a unicast first waits 500-800 ms for a route discovery")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--mac-retries", o->air.mac_retries,
                  "Retries of a lost unicast attempt by the modules themselves (ZigBee: 3); 0 lets "
                  "--loss through")
      ->check(CLI::Range(0, 10));
  sub->add_option("--seed", o->air.seed, "Seed of loss and jitter");
  sub->add_option("--links", o->links,
                  "Also make DIR/coordinator and DIR/vehicle-N symlinks to the ptys");
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: until signalled)")
      ->check(CLI::NonNegativeNumber);
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::bridge::cli
