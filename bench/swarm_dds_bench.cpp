// DDS figures of the swarm on loopback, with real agent processes:
//  - telemetry latency from the agent's publish (wall-clock stamp in the sample) to receipt here,
//    p50 and p99, with 10 vehicles at the default 20 Hz;
//  - time until a launch of N vehicle processes is fully discovered (every status received).
// Run: build/bin/bench_swarm_dds [--vehicles 10,50] [--seconds 10]
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "swarm/groundstation/swarm_view.hpp"

extern char** environ;

namespace {

using namespace swarm;
using clock_type = std::chrono::steady_clock;

std::vector<pid_t> spawn_agents(int domain, int count) {
  std::vector<pid_t> pids;
  const std::string bin = std::string(SWARM_BIN_DIR) + "/swarm-agent";
  for (int id = 1; id <= count; ++id) {
    std::vector<std::string> args = {bin, "run", "--id", std::to_string(id), "--domain",
                                     std::to_string(domain), "--log-level", "warn"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (::posix_spawn(&pid, bin.c_str(), nullptr, nullptr, argv.data(), environ) == 0) {
      pids.push_back(pid);
    }
  }
  return pids;
}

void stop(const std::vector<pid_t>& pids) {
  for (pid_t p : pids) ::kill(p, SIGTERM);
  for (pid_t p : pids) ::waitpid(p, nullptr, 0);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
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
  const int domain = 200 + static_cast<int>(::getpid() % 30);
  for (const int n : launches) {
    idl::Participant participant(domain, "bench");
    gs::SwarmView view(participant);
    const auto t0 = clock_type::now();
    const std::vector<pid_t> pids = spawn_agents(domain, n);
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
      std::printf("launch of %d vehicle processes: fully discovered after %.2f s\n", n, discovered_s);
    } else {
      std::printf("launch of %d vehicle processes: only %zu discovered after 60 s\n", n,
                  view.with_status());
    }
    // Latency: take every telemetry sample as it arrives.
    auto* reader = participant.reader(participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic),
                                      "telemetry_reader");
    std::vector<double> latency_ms;
    const auto end = clock_type::now() + std::chrono::duration<double>(seconds);
    msg::Telemetry t;
    while (clock_type::now() < end) {
      while (idl::take_next(reader, t)) {
        latency_ms.push_back(static_cast<double>(idl::wall_clock_ns() - t.publish_stamp_ns()) / 1e6);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    std::printf("telemetry latency with %d vehicles (%zu samples in %.0f s): p50 %.3f ms, p99 %.3f ms\n",
                n, latency_ms.size(), seconds, percentile(latency_ms, 0.5),
                percentile(latency_ms, 0.99));
    stop(pids);
  }
  return 0;
}
