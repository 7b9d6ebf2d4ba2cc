// Recorder figures with real processes on loopback: a swarm-agent process flying 50 vehicles and
// swarm-gs record writing everything into an MCAP file.
//  - the recorder's CPU share while the 50 vehicles publish at the default rates (telemetry and
//    simulated truth 20 Hz, status 5 Hz);
//  - messages per second recorded with zero loss: this process publishes telemetry for 50 vehicle
//    ids at rising rates (one agent process cannot publish faster than its control loop turns), and
//    every sample published is looked for in the recording.
// Run: build/bin/bench_record [--seconds 10] [--rates 5000,10000,20000,40000]
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process_stats.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/stamp/stamps.hpp"

namespace {

using swarm::gs::AgentProcesses;

struct Result {
  double messages_per_s = 0;
  double cpu_share = 0;  // of one core
  unsigned long long messages = 0, lost = 0;
};

// The recorder's --json summary: messages, and those lost or rejected, over every topic.
void parse_summary(const std::string& json_path, Result& r) {
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object()) return;
  for (const auto& t : j.value("topics", nlohmann::json::array())) {
    r.messages += t.value("messages", 0ULL);
    r.lost += t.value("lost", 0ULL) + t.value("rejected", 0ULL);
  }
}

// The recorder's CPU share while a real 50-vehicle swarm publishes at the default rates.
Result swarm_load(int domain, double seconds, const std::string& dir) {
  AgentProcesses swarm, recorder;
  const std::string bin = SWARM_BIN_DIR;
  swarm.spawn({bin + "/swarm-agent", "run", "--ids", "1-50", "--domain", std::to_string(domain),
               "--log-level", "warn"},
              dir + "/agents.log", {});
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::string file = dir + "/bench.mcap";
  std::filesystem::remove(file);
  recorder.spawn({bin + "/swarm-gs", "--domain", std::to_string(domain), "record", file, "--json"},
                 dir + "/recorder.log", {}, dir + "/recorder.json");
  std::this_thread::sleep_for(std::chrono::seconds(3));  // discovery and warm-up
  const pid_t pid = recorder.children().front().pid;
  const double cpu0 = swarm::bench::usage(pid).cpu_s;
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double cpu1 = swarm::bench::usage(pid).cpu_s;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  recorder.stop_all(std::chrono::seconds(20));
  swarm.stop_all(std::chrono::seconds(10));
  Result r;
  r.cpu_share = (cpu1 - cpu0) / wall;
  parse_summary(dir + "/recorder.json", r);
  r.messages_per_s = static_cast<double>(r.messages) / (wall + 3.0);  // warm-up included
  std::filesystem::remove(file);
  return r;
}

// Telemetry for 50 ids at `rate` samples per second from this process, for `seconds`; the
// recording is then compared with what was published.
Result flood(int domain, double rate, double seconds, const std::string& dir) {
  AgentProcesses recorder;
  const std::string file = dir + "/flood.mcap";
  std::filesystem::remove(file);
  recorder.spawn({std::string(SWARM_BIN_DIR) + "/swarm-gs", "--domain", std::to_string(domain),
                  "record", file, "--topics", "telemetry", "--json"},
                 dir + "/recorder.log", {}, dir + "/recorder.json");
  Result r;
  {
    swarm::idl::Participant participant(domain, "bench_record publisher");
    auto* writer = participant.writer(
        participant.topic<swarm::msg::TelemetryPubSubType>(swarm::idl::kTelemetryTopic),
        "telemetry_writer");
    swarm::idl::dds::PublicationMatchedStatus matched;
    for (int i = 0;
         i < 500 && (writer->get_publication_matched_status(matched), matched.current_count == 0);
         ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    swarm::msg::Telemetry t;
    const pid_t pid = recorder.children().front().pid;
    const double cpu0 = swarm::bench::usage(pid).cpu_s;
    const auto t0 = std::chrono::steady_clock::now();
    unsigned long long published = 0;
    // In 1 ms slices: every slice writes what the rate owes it.
    for (auto now = t0; now - t0 < std::chrono::duration<double>(seconds);
         now = std::chrono::steady_clock::now()) {
      const auto due =
          static_cast<unsigned long long>(std::chrono::duration<double>(now - t0).count() * rate);
      for (; published < due; ++published) {
        t.vehicle_id(static_cast<std::uint16_t>(1 + published % 50));
        t.sample_stamp_ns(published);
        t.publish_stamp_ns(swarm::stamp::wall_clock_ns());
        writer->write(&t);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_share = (swarm::bench::usage(pid).cpu_s - cpu0) / wall;
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the last samples reach the recorder
    recorder.stop_all(std::chrono::seconds(30));
    parse_summary(dir + "/recorder.json", r);
    r.messages_per_s = static_cast<double>(published) / wall;
    r.lost = published > r.messages ? published - r.messages : 0;
  }
  std::filesystem::remove(file);
  return r;
}

// One result as a JSON line (for BENCHMARKS.md): what was measured, and the case.
void print_json(const Result& r, nlohmann::json j) {
  j["messages_per_s"] = r.messages_per_s;
  j["messages"] = r.messages;
  j["lost"] = r.lost;
  j["recorder_cpu_pct"] = 100 * r.cpu_share;
  std::printf("%s\n", j.dump().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10;
  std::vector<double> rates{5000, 10000, 20000, 40000};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::stod(argv[i + 1]);
    if (a == "--rates") {
      rates.clear();
      std::stringstream list(argv[i + 1]);
      for (std::string r; std::getline(list, r, ',');) rates.push_back(std::stod(r));
    }
  }
  swarm::idl::load_qos_profiles();
  const std::string dir = "/tmp/bench_record_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const int domain =
      11 + static_cast<int>(::getpid() % 10);  // 1-30 for benches, apart from the tests
  const Result s = swarm_load(domain, seconds, dir);
  std::printf(
      "50 vehicles (one swarm-agent process) at default rates, recorded by swarm-gs record for "
      "%.0f s:\n"
      "  %.0f messages/s, %llu messages, %llu lost, recorder CPU %.1f%% of one core\n",
      seconds, s.messages_per_s, s.messages, s.lost, 100 * s.cpu_share);
  print_json(s, {{"case", "swarm"}, {"vehicles", 50}, {"seconds", seconds}});
  std::printf(
      "telemetry published by this process, recorded by swarm-gs record (%.0f s per rate):\n",
      seconds);
  std::printf("%14s %12s %12s %12s\n", "published/s", "recorded", "lost", "CPU share");
  double best = 0;
  for (double rate : rates) {
    const Result r = flood(domain, rate, seconds, dir);
    std::printf("%14.0f %12llu %12llu %11.1f%%\n", r.messages_per_s, r.messages, r.lost,
                100 * r.cpu_share);
    print_json(r, {{"case", "flood"}, {"rate", rate}, {"seconds", seconds}});
    std::fflush(stdout);
    if (r.lost == 0) best = std::max(best, r.messages_per_s);
  }
  std::printf("highest rate recorded with zero loss: %.0f messages/s\n", best);
  return 0;
}
