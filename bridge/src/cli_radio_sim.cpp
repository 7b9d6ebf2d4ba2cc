// swarm-bridge radio-sim: XBee modules and the air between them, each module a pseudo-terminal.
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
#include "swarm/cli/signals.hpp"
#include "swarm/bridge/radio_air.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/serial/serial_port.hpp"
#include "swarm/config/config_dir.hpp"

namespace swarm::bridge::cli {

namespace fs = std::filesystem;

namespace {

struct Options {
  int vehicles = 3;
  std::string radios;
  double latency_ms = 150;
  double jitter_ms = 20;
  double kbps = 20;
  double loss = 0;
  int api_mode = 2;
  double route_spikes = 0;
  int mac_retries = 3;
  std::uint64_t seed = 1;
  std::string links;
  double duration_s = 0;
};

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int run(const Options& o) {
  const std::string radios_path = o.radios.empty() ? config::config_dir() + "/radios.yaml" : o.radios;
  config::RadiosConfig radios;
  try {
    radios = config::load_radios(radios_path);
  } catch (const config::ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  for (int id = 1; id <= o.vehicles; ++id) {
    if (!radios.find(static_cast<std::uint16_t>(id))) {
      spdlog::error("--vehicles {}: {} has no radio for vehicle {}", o.vehicles, radios_path, id);
      return 2;
    }
  }
  AirConfig air_config;
  air_config.latency_ms = o.latency_ms;
  air_config.jitter_ms = std::min(o.jitter_ms, o.latency_ms);
  air_config.bandwidth_bps = o.kbps * 1000;
  air_config.loss = o.loss;
  air_config.route_discovery = o.route_spikes;
  air_config.mac_retries = static_cast<unsigned>(o.mac_retries);
  air_config.seed = o.seed;
  std::unique_ptr<RadioAir> air;
  try {
    air = std::make_unique<RadioAir>(air_config);
  } catch (const std::invalid_argument& e) {
    spdlog::error("radio-sim: {}", e.what());
    return 2;
  }
  const auto mode = o.api_mode == 1 ? fw::XbeeApiMode::kUnescaped : fw::XbeeApiMode::kEscaped;
  std::vector<serial::Pty> ptys;
  std::vector<std::string> names;
  nlohmann::json out;
  try {
    air->add_module(radios.coordinator, true, "coordinator", mode);
    ptys.emplace_back();
    names.push_back("coordinator");
    out["coordinator"] = {{"pty", ptys.back().path()}, {"address", config::format_address(radios.coordinator)}};
    for (int id = 1; id <= o.vehicles; ++id) {
      const config::RadioEntry& r = *radios.find(static_cast<std::uint16_t>(id));
      air->add_module(r.address, false, "vehicle-" + std::to_string(id), mode);
      ptys.emplace_back();
      names.push_back("vehicle-" + std::to_string(id));
      out["vehicles"][std::to_string(id)] = {{"pty", ptys.back().path()}, {"address", config::format_address(r.address)}};
    }
  } catch (const serial::SerialError& e) {
    spdlog::error("radio-sim: {}", e.what());
    return 1;
  }
  // Stable names for the devices, so that users (and a restarted emulator) find them again.
  std::vector<fs::path> links;
  if (!o.links.empty()) {
    std::error_code ec;
    fs::create_directories(o.links, ec);
    for (std::size_t i = 0; i < ptys.size(); ++i) {
      const fs::path link = fs::path(o.links) / names[i];
      fs::remove(link, ec);
      fs::create_symlink(ptys[i].path(), link, ec);
      if (ec) {
        spdlog::error("--links {}: {}", link.string(), ec.message());
        return 1;
      }
      links.push_back(link);
    }
    out["links"] = o.links;
  }
  std::cout << out.dump() << std::endl;
  spdlog::info("radio-sim: coordinator and {} vehicles, {} kbit/s, {} ms +- {} ms, loss {}, AP={}", o.vehicles,
               o.kbps, o.latency_ms, air_config.jitter_ms, o.loss, o.api_mode);

  // API-frame bytes the users wrote to each module (framing included), for the link's load.
  std::vector<std::uint64_t> serial_in(ptys.size(), 0);
  std::vector<pollfd> fds;
  for (const serial::Pty& p : ptys) fds.push_back({p.master(), POLLIN, 0});
  const std::int64_t start = now_ns();
  std::int64_t next_report = start + 10'000'000'000;
  std::uint8_t buf[4096];
  while (!swarm::cli::stop_requested()) {
    const std::int64_t now = now_ns();
    if (o.duration_s > 0 && static_cast<double>(now - start) * 1e-9 >= o.duration_s) break;
    const std::int64_t next = air->next_event_ns();
    const std::int64_t wait_ns = std::clamp<std::int64_t>(next == RadioAir::kNever ? 50'000'000 : next - now, 0,
                                                          50'000'000);
    ::poll(fds.data(), fds.size(), static_cast<int>((wait_ns + 999'999) / 1'000'000));
    const std::int64_t t = now_ns();
    for (std::size_t i = 0; i < ptys.size(); ++i) {
      for (std::size_t n; (n = ptys[i].read(buf, sizeof buf)) > 0;) {
        air->feed(i, buf, n, t);
        serial_in[i] += n;
      }
    }
    air->advance(t);
    for (std::size_t i = 0; i < ptys.size(); ++i) {
      const std::vector<std::uint8_t> bytes = air->take_output(i);
      if (!bytes.empty()) ptys[i].write(bytes.data(), bytes.size());
    }
    if (t >= next_report) {
      next_report += 10'000'000'000;
      std::uint64_t ok = 0, failed = 0, retries = 0;
      for (std::size_t i = 0; i < ptys.size(); ++i) {
        ok += air->stats(i).deliveries_ok;
        failed += air->stats(i).deliveries_failed;
        retries += air->stats(i).retries;
      }
      spdlog::info("radio-sim: channel {:.0f} % busy, {} delivered, {} failed, {} retries",
                   100 * air->channel_utilisation(), ok, failed, retries);
    }
  }
  std::error_code ec;
  for (const fs::path& l : links) fs::remove(l, ec);
  // The load of the run, for benchmarks: API frames from the vehicles and from the coordinator, and
  // the air (payload plus the per-packet overhead of the timing model).
  const double seconds = std::max(1e-3, static_cast<double>(now_ns() - start) * 1e-9);
  std::uint64_t from_vehicles = 0, on_air = 0, ok = 0, failed = 0;
  for (std::size_t i = 0; i < ptys.size(); ++i) {
    if (i > 0) from_vehicles += serial_in[i];
    on_air += air->stats(i).bytes_on_air;
    ok += air->stats(i).deliveries_ok;
    failed += air->stats(i).deliveries_failed;
  }
  const nlohmann::json stats = {{"seconds", seconds},
                                {"vehicles_api_bit_s", 8.0 * static_cast<double>(from_vehicles) / seconds},
                                {"coordinator_api_bit_s", 8.0 * static_cast<double>(serial_in[0]) / seconds},
                                {"air_bit_s", 8.0 * static_cast<double>(on_air) / seconds},
                                {"channel_busy", air->channel_utilisation()},
                                {"delivered", ok},
                                {"failed", failed}};
  spdlog::info("radio-sim: stopped; load {}", stats.dump());
  return 0;
}

}  // namespace

Command add_radio_sim(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "radio-sim", "Emulate XBee modules (a coordinator and one per vehicle) and the air between them on ptys");
  sub->add_option("--vehicles", o->vehicles, "Vehicles 1..N (each needs an entry in the radios file)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--radios", o->radios, "Radios file (default configs/radios.yaml)");
  sub->add_option("--latency-ms", o->latency_ms, "Mean one-way delay on an idle channel [ms]")
      ->check(CLI::Range(0.0, 10000.0));
  sub->add_option("--jitter-ms", o->jitter_ms, "Half-width of the delay's uniform jitter [ms]")
      ->check(CLI::Range(0.0, 10000.0));
  sub->add_option("--kbps", o->kbps, "Shared channel rate [kbit/s]")->check(CLI::Range(0.1, 1000.0));
  sub->add_option("--loss", o->loss, "Probability one over-the-air attempt is lost")->check(CLI::Range(0.0, 1.0));
  sub->add_option("--api-mode", o->api_mode, "XBee API mode of every module (AP)")->check(CLI::IsMember({1, 2}));
  sub->add_option("--route-spikes", o->route_spikes,
                  "Probability a unicast first waits 500-800 ms for a route discovery")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--mac-retries", o->mac_retries,
                  "Retries of a lost unicast attempt by the modules themselves (ZigBee: 3); 0 lets --loss through")
      ->check(CLI::Range(0, 10));
  sub->add_option("--seed", o->seed, "Seed of loss and jitter");
  sub->add_option("--links", o->links, "Also make DIR/coordinator and DIR/vehicle-N symlinks to the ptys");
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: until signalled)")
      ->check(CLI::NonNegativeNumber);
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::bridge::cli
