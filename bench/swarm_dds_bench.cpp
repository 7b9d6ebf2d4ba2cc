// DDS figures of the swarm on loopback, with real agent processes:
//  - telemetry latency from the agent's publish (wall-clock stamp in the sample) to receipt here,
//    p50 and p99, with 10 vehicles at the default 20 Hz;
//  - time until a launch (swarm-gs launch, one process per vehicle) of N vehicles is fully
//    discovered: every status received, by the launcher and by an independent participant.
// Run: build/bin/bench_swarm_dds [--vehicles 10,50] [--seconds 10]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "process_stats.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/stamp/stamps.hpp"

namespace {

using namespace swarm;
using clock_type = std::chrono::steady_clock;

// A scenario of n vehicles on a grid with no mission: they fly until the launcher is stopped.
std::string write_scenario(int n) {
  const std::string path = "/tmp/bench_swarm_dds_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << "name: bench-" << n << "\ngrid: {count: " << n << ", spacing_m: 1.0}\n"
                      << "discovery_timeout_s: 120\n";
  return path;
}

// The launcher's own figure: the line "all N vehicles discovered after X s" in its output.
double launcher_discovery_s(const std::string& log_path) {
  std::ifstream in(log_path);
  for (std::string line; std::getline(in, line);) {
    const std::size_t at = line.find("vehicles discovered after ");
    if (at != std::string::npos) return std::stod(line.substr(at + 26));
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> launches{10, 50};
  double seconds = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::stod(argv[i + 1]);
    if (a == "--vehicles") {
      launches.clear();
      std::string list = argv[i + 1];
      for (std::size_t s = 0; s < list.size();) {
        const std::size_t c = list.find(',', s);
        launches.push_back(std::stoi(list.substr(s, c - s)));
        s = c == std::string::npos ? list.size() : c + 1;
      }
    }
  }
  idl::load_qos_profiles();
  const int domain =
      21 + static_cast<int>(::getpid() % 10);  // 1-30 for benches, apart from the tests
  for (const int n : launches) {
    // The real launcher starts the swarm, one process per vehicle; this process watches.
    gs::AgentProcesses launcher;
    const std::string log = "/tmp/bench_swarm_dds_" + std::to_string(::getpid()) + ".log";
    const auto t0 = clock_type::now();
    launcher.spawn({std::string(SWARM_BIN_DIR) + "/swarm-gs", "--domain", std::to_string(domain),
                    "launch", write_scenario(n)},
                   log, {});
    idl::Participant participant(domain, "bench");
    gs::SwarmView view(participant);
    double discovered_s = -1;
    while (clock_type::now() - t0 < std::chrono::seconds(60)) {
      view.poll();
      if (view.with_status() == static_cast<std::size_t>(n)) {
        discovered_s = std::chrono::duration<double>(clock_type::now() - t0).count();
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (discovered_s >= 0) {
      // Both clocks start before the first process does; the launcher's ends when it has seen
      // every vehicle's status, this one when an independent participant has.
      while (launcher_discovery_s(log) < 0 && clock_type::now() - t0 < std::chrono::seconds(120)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::printf(
          "launch of %d vehicle processes: fully discovered after %.2f s (by swarm-gs "
          "launch: %.2f s)\n",
          n, discovered_s, launcher_discovery_s(log));
    } else {
      std::printf("launch of %d vehicle processes: only %zu discovered after 60 s\n", n,
                  view.with_status());
    }
    // Latency: take every telemetry sample as it arrives.
    auto* reader = participant.reader(
        participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic), "telemetry_reader");
    std::vector<double> latency_ms;
    const auto end = clock_type::now() + std::chrono::duration<double>(seconds);
    msg::Telemetry t;
    while (clock_type::now() < end) {
      while (idl::take_next(reader, t)) {
        latency_ms.push_back(static_cast<double>(stamp::wall_clock_ns() - t.publish_stamp_ns()) /
                             1e6);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    std::printf(
        "telemetry latency with %d vehicles (%zu samples in %.0f s): p50 %.3f ms, p99 %.3f ms\n", n,
        latency_ms.size(), seconds, bench::percentile(latency_ms, 0.5, 0),
        bench::percentile(latency_ms, 0.99, 0));
    launcher.stop_all(std::chrono::seconds(20));
    if (launcher.children()[0].failed()) {
      std::printf("the launcher reported a failure (%s); its output: %s\n",
                  launcher.children()[0].describe().c_str(), log.c_str());
      return 1;
    }
  }
  return 0;
}
