// swarm-gs serve with a swarm on loopback: one swarm-agent process flying N vehicles (telemetry at
// 20 Hz each), the server, and its clients:
//  - the official Foxglove client (node, tests/tools/live-view/foxglove-client.mjs --lag)
//    subscribed to everything, timing each telemetry sample from the vehicle's stamp to its decode;
//  - the dashboard in Debian's headless Chromium (dashboard.mjs --lag), timing each vehicle's state
//    from the vehicle's stamp to the page (sampled at 20 Hz, so up to 50 ms of it is the sampling);
//  - a Foxglove client that stops reading, which must be dropped while the others go on;
//  - and, as the baseline, this process's own DDS reader of the telemetry, timed the same way: the
//    lag the vehicles and DDS make before the server sees a sample.
// Prints the server's CPU share and the lags (p50, p99, max), a table and one JSON line per case.
// Run: build/bin/bench_serve [--vehicles 100] [--seconds 20]   (after npm ci --prefix tests/tools/live-view)
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "process_stats.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/stamp/stamps.hpp"

namespace {

using nlohmann::json;
using swarm::gs::AgentProcesses;

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in, nullptr, false);
}

std::string tool(const std::string& script) {
  return std::string(SWARM_SOURCE_DIR) + "/tests/tools/live-view/" + script;
}

}  // namespace

int main(int argc, char** argv) {
  int vehicles = 100;
  double seconds = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--vehicles") {
      vehicles = std::stoi(argv[i + 1]);
    } else if (a == "--seconds") {
      seconds = std::stod(argv[i + 1]);
    } else {
      std::fprintf(stderr, "bench_serve: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!std::filesystem::exists(tool("node_modules/@foxglove/ws-protocol/package.json"))) {
    std::fprintf(stderr, "bench_serve: run npm ci --prefix tests/tools/live-view first\n");
    return 1;
  }
  const std::string dir = "/tmp/bench_serve_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string bin = SWARM_BIN_DIR;
  const std::string domain = std::to_string(21 + static_cast<int>(::getpid() % 10));
  try {
    swarm::idl::load_qos_profiles();
    AgentProcesses swarm, server, clients;
    swarm.spawn({bin + "/swarm-agent", "run", "--ids", "1-" + std::to_string(vehicles), "--domain",
                 domain, "--telemetry-hz", "20", "--log-level", "warn"},
                dir + "/agents.log", {});
    const std::string ready = dir + "/serve.ready";
    server.spawn({bin + "/swarm-gs", "--domain", domain, "serve", "--port", "0", "--http-port", "0",
                  "--ready-file", ready, "--max-queued-mb", "1", "--json"},
                 dir + "/serve.log", {}, dir + "/serve.json");
    json where;
    for (int i = 0; i < 200 && !where.is_object(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      where = read_json(ready);
    }
    if (!where.is_object())
      throw std::runtime_error("serve did not start: see " + dir + "/serve.log");
    std::this_thread::sleep_for(std::chrono::seconds(4));  // discovery of every vehicle
    const std::string secs = std::to_string(seconds);
    clients.spawn({"/usr/bin/env", "node", tool("foxglove-client.mjs"), where["foxglove_url"],
                   "--seconds", secs, "--lag"},
                  dir + "/foxglove.log", {}, dir + "/foxglove.json");
    clients.spawn({"/usr/bin/env", "node", tool("foxglove-client.mjs"), where["foxglove_url"],
                   "--seconds", secs, "--stall"},
                  dir + "/stalled.log", {}, dir + "/stalled.json");
    clients.spawn(
        {"/usr/bin/env", "node", tool("dashboard.mjs"), where["dashboard_url"], "--lag", secs},
        dir + "/browser.log", {}, dir + "/browser.json");
    const pid_t pid = server.children().front().pid;
    swarm::idl::Participant participant(std::stoi(domain), "bench_serve baseline");
    swarm::idl::dds::DataReader* telemetry = participant.reader(
        participant.topic<swarm::msg::TelemetryPubSubType>(swarm::idl::kTelemetryTopic),
        "telemetry_reader");
    std::this_thread::sleep_for(std::chrono::seconds(2));  // clients connected and subscribed
    const double cpu0 = swarm::bench::usage(pid).cpu_s;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> dds_lag_ms;
    swarm::msg::Telemetry sample;
    while (clients.running() > 0 &&
           std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds + 30)) {
      while (swarm::idl::take_next(telemetry, sample)) {
        dds_lag_ms.push_back(static_cast<double>(static_cast<std::int64_t>(
                                 swarm::stamp::wall_clock_ns() - sample.sample_stamp_ns())) /
                             1e6);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      clients.reap();
    }
    const double cpu1 = swarm::bench::usage(pid).cpu_s;
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const swarm::bench::Usage mem = swarm::bench::usage(pid);
    server.stop_all(std::chrono::seconds(10));
    swarm.stop_all(std::chrono::seconds(10));

    const json fox = read_json(dir + "/foxglove.json"), stalled = read_json(dir + "/stalled.json"),
               page = read_json(dir + "/browser.json"), summary = read_json(dir + "/serve.json");
    if (!fox.is_object() || !page.is_object() || !summary.is_object())
      throw std::runtime_error("a client or the server wrote no summary: see " + dir);
    const json& fl = fox["lag_ms"];
    const json& pl = page["lag_ms"];
    const double cpu_share = (cpu1 - cpu0) / wall;
    const json dl{{"samples", dds_lag_ms.size()},
                  {"p50", swarm::bench::percentile(dds_lag_ms, 0.5, 0)},
                  {"p99", swarm::bench::percentile(dds_lag_ms, 0.99, 0)},
                  {"max", swarm::bench::percentile(dds_lag_ms, 1.0, 0)}};
    std::printf(
        "%d vehicles, telemetry 20 Hz each, served for %.0f s (machine: see machine.json)\n",
        vehicles, seconds);
    std::printf("  server CPU %.1f%% of one core, %.0f MiB resident\n", 100 * cpu_share,
                mem.rss_mib);
    std::printf("  baseline, a DDS reader of the telemetry: lag p50 %.1f ms, p99 %.1f ms\n",
                dl["p50"].get<double>(), dl["p99"].get<double>());
    std::printf(
        "  Foxglove client: %s telemetry samples, lag p50 %.1f ms, p99 %.1f ms, max %.1f ms\n",
        fl["samples"].dump().c_str(), fl["p50"].get<double>(), fl["p99"].get<double>(),
        fl["max"].get<double>());
    std::printf("  dashboard in Chromium: %s states, lag p50 %.1f ms, p99 %.1f ms, max %.1f ms\n",
                pl["states"].dump().c_str(), pl["p50"].get<double>(), pl["p99"].get<double>(),
                pl["max"].get<double>());
    std::printf("  a client that stopped reading: %s (clients dropped: %s)\n",
                stalled.is_object() && stalled["closed"].is_object() ? "closed by the server"
                                                                     : "NOT closed",
                summary["foxglove"]["clients_dropped"].dump().c_str());
    std::printf("%s\n", json{{"case", "serve"},
                             {"vehicles", vehicles},
                             {"seconds", seconds},
                             {"server_cpu_share", cpu_share},
                             {"server_rss_mib", mem.rss_mib},
                             {"dds_lag_ms", dl},
                             {"foxglove_lag_ms", fl},
                             {"dashboard_lag_ms", pl},
                             {"stalled_client_closed",
                              stalled.is_object() && stalled["closed"].is_object()},
                             {"clients_dropped", summary["foxglove"]["clients_dropped"]}}
                            .dump()
                            .c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_serve: %s\n", e.what());
    return 1;
  }
  std::filesystem::remove_all(dir);
  return 0;
}
