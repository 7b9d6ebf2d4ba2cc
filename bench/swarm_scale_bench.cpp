// A swarm of real processes on loopback, measured at the scale it is flown: V vehicles in P
// swarm-agent processes (V/P each), with simple discovery or behind a Discovery Server
// (swarm-gs discovery-server), recorded by swarm-gs record, watched by this process. Per case:
//  - discovery: time from the first process started until this process has every vehicle's
//    status (a fresh participant, as a ground station started with the swarm);
//  - the control loops: turns run per turn due (1.0 keeps up; the loop counts a turn that starts
//    more than a period late as a deadline miss), from each process's --json;
//  - CPU (of one core) and RSS per vehicle over the steady part, and the whole machine's load:
//    a case whose processes want more than the cores have is marked CPU-bound;
//  - telemetry latency from the vehicle's publish to this process (p50, p99, UDP loopback);
//  - arm and takeoff of all (swarm-gs arm --agents all --expect V), once every vehicle was
//    discovered within 30 s: the command's wall time (listening until discovery settles
//    included), and each vehicle's round trip from the command's first send to its answer (p50,
//    max);
//  - the recording: messages, and lost ones (sequence gaps the recorder saw).
// One table row and one JSON line per case. Run:
//   build/bin/bench_swarm_scale --cases 10x1,1000x1,100x100,100x100:server [--seconds 8]
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process_stats.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/idl/discovery.hpp"
#include "swarm/stamp/stamps.hpp"

namespace {

using namespace swarm;
using clock_type = std::chrono::steady_clock;
using nlohmann::json;

struct Case {
  int vehicles = 0;
  int processes = 0;
  bool server = false;
  std::string name() const {
    return std::to_string(vehicles) + "x" + std::to_string(processes) +
           (server ? ":server" : ":simple");
  }
};

// "1000x1,100x100:server": vehicles x processes, simple discovery unless ":server".
std::vector<Case> parse_cases(const std::string& text) {
  std::vector<Case> out;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    Case c;
    const auto x = item.find('x');
    const auto colon = item.find(':');
    if (x == std::string::npos)
      throw std::runtime_error("--cases: " + item + " is not VxP[:server]");
    c.vehicles = std::stoi(item.substr(0, x));
    c.processes = std::stoi(item.substr(x + 1, colon == std::string::npos ? colon : colon - x - 1));
    c.server = colon != std::string::npos && item.substr(colon + 1) == "server";
    if (colon != std::string::npos && !c.server && item.substr(colon + 1) != "simple")
      throw std::runtime_error("--cases: " + item + ": discovery is simple or server");
    if (c.vehicles < 1 || c.processes < 1 || c.vehicles % c.processes != 0)
      throw std::runtime_error("--cases: " + item + ": processes must divide vehicles");
    out.push_back(c);
  }
  return out;
}

bench::Usage total_usage(const gs::AgentProcesses& p) {
  bench::Usage sum;
  for (const auto& c : p.children()) {
    const bench::Usage u = bench::usage(c.pid);
    sum.cpu_s += u.cpu_s;
    sum.rss_mib += u.rss_mib;
  }
  return sum;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j = json::parse(in, nullptr, false);
  return j.is_discarded() ? json() : j;
}

// How long a case waits for every vehicle to be discovered.
constexpr double kDiscoveryLimit_s = 30;

double seconds_since(clock_type::time_point t) {
  return std::chrono::duration<double>(clock_type::now() - t).count();
}

class Bench {
 public:
  Bench(int domain, int server_port, double seconds, std::string dir)
      : domain_(domain), port_(server_port), seconds_(seconds), dir_(std::move(dir)) {}

  json run(const Case& c);

 private:
  std::vector<std::string> discovery_args(const Case& c) const {
    if (!c.server) return {"--discovery", "simple"};
    return {"--discovery", "server", "--discovery-server", "127.0.0.1:" + std::to_string(port_)};
  }
  std::vector<std::string> gs(const Case& c, std::vector<std::string> rest) const {
    std::vector<std::string> argv{bin_ + "/swarm-gs", "--domain", std::to_string(domain_)};
    for (const auto& a : discovery_args(c)) argv.push_back(a);
    argv.insert(argv.end(), rest.begin(), rest.end());
    return argv;
  }
  bool start_server(const Case& c);
  void start_vehicles(const Case& c);
  json command(const Case& c, const std::string& kind);
  void stop(json& out);

  const std::string bin_ = SWARM_BIN_DIR;
  int domain_, port_;
  double seconds_;
  std::string dir_;
  gs::AgentProcesses server_, recorder_, vehicles_;
};

bool Bench::start_server(const Case& c) {
  const std::string ready = dir_ + "/server.ready";
  std::filesystem::remove(ready);
  server_.spawn(gs(c, {"discovery-server", "--listen", "127.0.0.1:" + std::to_string(port_), "--id",
                       "0", "--ready-file", ready}),
                dir_ + "/server.log", {});
  const auto t0 = clock_type::now();
  while (!std::filesystem::exists(ready) && seconds_since(t0) < 10)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return std::filesystem::exists(ready);
}

void Bench::start_vehicles(const Case& c) {
  const int per = c.vehicles / c.processes;
  const int side = static_cast<int>(std::ceil(std::sqrt(per)));
  for (int p = 0; p < c.processes; ++p) {
    const int first = 1 + p * per;
    std::vector<std::string> argv{bin_ + "/swarm-agent",   "--log-level", "warn", "run", "--domain",
                                  std::to_string(domain_), "--json"};
    argv.push_back(per == 1 ? "--id" : "--ids");
    argv.push_back(per == 1 ? std::to_string(first)
                            : std::to_string(first) + "-" + std::to_string(first + per - 1));
    // Each process's vehicles on a grid of their own, the processes side by side.
    argv.insert(argv.end(), {"--start", std::to_string((p % 20) * (side + 1)) + "," +
                                            std::to_string((p / 20) * (side + 1)) + ",0"});
    for (const auto& a : discovery_args(c)) argv.push_back(a);
    const std::string log = dir_ + "/vehicles-" + std::to_string(p);
    vehicles_.spawn(argv, log + ".log", {}, log + ".json");
  }
}

// swarm-gs KIND --agents all --expect V --json: its wall time, and the answers' round trips.
json Bench::command(const Case& c, const std::string& kind) {
  gs::AgentProcesses cmd;
  const std::string out = dir_ + "/" + kind + ".json";
  const auto t0 = clock_type::now();
  cmd.spawn(gs(c, {kind, "--agents", "all", "--expect", std::to_string(c.vehicles), "--json",
                   "--wait", "10", "--timeout", "10"}),
            dir_ + "/" + kind + ".log", {}, out);
  while (cmd.running() && seconds_since(t0) < 60) {
    cmd.reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double wall = seconds_since(t0);
  cmd.stop_all(std::chrono::seconds(5));
  const json answers = read_json(out);
  std::vector<double> rtt;
  int accepted = 0;
  if (answers.is_array()) {
    for (const auto& a : answers) {
      if (a.value("result", "") == "accepted") ++accepted;
      if (a.contains("answer_s") && a["answer_s"].is_number()) rtt.push_back(a["answer_s"]);
    }
  }
  return {{"wall_s", wall},
          {"accepted", accepted},
          {"rtt_p50_s", bench::percentile(rtt, 0.5, -1)},
          {"rtt_max_s", bench::percentile(rtt, 1.0, -1)},
          {"exit_code", cmd.children()[0].exit_code}};
}

json Bench::run(const Case& c) {
  json out{{"vehicles", c.vehicles},
           {"processes", c.processes},
           {"vehicles_per_process", c.vehicles / c.processes},
           {"discovery", c.server ? "server" : "simple"}};
  if (c.server && !start_server(c)) {
    out["error"] = "the Discovery Server did not start (" + dir_ + "/server.log)";
    return out;
  }
  if (const auto e = idl::use_discovery(c.server ? "server" : "simple",
                                        c.server ? "127.0.0.1:" + std::to_string(port_) : "")) {
    out["error"] = e->what();
    return out;
  }
  const std::string file = dir_ + "/swarm.mcap";
  std::filesystem::remove(file);
  recorder_.spawn(gs(c, {"record", file, "--json"}), dir_ + "/recorder.log", {},
                  dir_ + "/recorder.json");
  idl::Participant participant(domain_, "bench_swarm_scale");
  gs::SwarmView view(participant);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the recorder up before the swarm
  const double load0 = [] {
    double l = 0;
    std::ifstream("/proc/loadavg") >> l;
    return l;
  }();
  const auto t0 = clock_type::now();
  start_vehicles(c);
  double discovered_s = -1;
  while (seconds_since(t0) < kDiscoveryLimit_s) {
    view.poll();
    if (view.with_status() == static_cast<std::size_t>(c.vehicles)) {
      discovered_s = seconds_since(t0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  out["discovered"] = view.with_status();
  out["discovered_s"] = discovered_s < 0 ? json() : json(discovered_s);
  // Steady state: CPU, memory, latency over `seconds_`.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  auto* reader = participant.reader(
      participant.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic), "telemetry_reader");
  const bench::Usage u0 = total_usage(vehicles_);
  const double rec0 = bench::usage(recorder_.children()[0].pid).cpu_s;
  const auto s0 = clock_type::now();
  std::vector<double> latency_ms;
  msg::Telemetry t;
  while (seconds_since(s0) < seconds_) {
    while (idl::take_next(reader, t))
      latency_ms.push_back(static_cast<double>(stamp::wall_clock_ns() - t.publish_stamp_ns()) /
                           1e6);
    view.poll();
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  const double wall = seconds_since(s0);
  const bench::Usage u1 = total_usage(vehicles_);
  const double vehicles_cpu = (u1.cpu_s - u0.cpu_s) / wall;
  const double recorder_cpu = (bench::usage(recorder_.children()[0].pid).cpu_s - rec0) / wall;
  const double cores = static_cast<double>(std::thread::hardware_concurrency());
  out["cpu_per_vehicle_pct"] = 100 * vehicles_cpu / c.vehicles;
  out["cpu_vehicles_pct"] = 100 * vehicles_cpu;
  out["cpu_recorder_pct"] = 100 * recorder_cpu;
  out["rss_per_vehicle_mib"] = u1.rss_mib / c.vehicles;
  out["cpu_bound"] = vehicles_cpu + recorder_cpu > 0.85 * cores;
  out["load_before"] = load0;
  out["telemetry_samples"] = latency_ms.size();
  out["telemetry_per_vehicle_hz"] = static_cast<double>(latency_ms.size()) / wall / c.vehicles;
  out["latency_p50_ms"] = bench::percentile(latency_ms, 0.5, -1);
  out["latency_p99_ms"] = bench::percentile(latency_ms, 0.99, -1);
  // Commands to all are measured once all were discovered (before, they fail with too_few).
  if (discovered_s >= 0) {
    out["arm"] = command(c, "arm");
    out["takeoff"] = command(c, "takeoff");
  }
  stop(out);
  out["case_s"] = seconds_since(t0);
  return out;
}

// The vehicles (their --json: loop turns and deadline misses), then the recorder and the server.
void Bench::stop(json& out) {
  vehicles_.stop_all(std::chrono::seconds(20));
  double turns = 0, due = 0, misses = 0, worst = 1;
  int failed = 0;
  for (std::size_t i = 0; i < vehicles_.children().size(); ++i) {
    const auto& child = vehicles_.children()[i];
    if (child.failed()) ++failed;
    const json j = read_json(child.stdout_path);
    if (!j.is_object() || !j.contains("loop_wall_s")) continue;
    const double d = j["loop_wall_s"].get<double>() / j["turn_period_s"].get<double>();
    turns += j["loop_turns"].get<double>();
    due += d;
    misses += j["deadline_misses"].get<double>();
    if (d > 0) worst = std::min(worst, j["loop_turns"].get<double>() / d);
  }
  out["vehicle_processes_failed"] = failed;
  out["loop_turns_per_due"] = due > 0 ? turns / due : 0;
  out["loop_turns_per_due_worst"] = worst;
  out["deadline_misses"] = misses;
  out["deadline_miss_pct"] = turns > 0 ? 100 * misses / turns : 0;
  recorder_.stop_all(std::chrono::seconds(30));
  const json rec = read_json(dir_ + "/recorder.json");
  double messages = 0, lost = 0, telemetry = 0, telemetry_lost = 0;
  for (const auto& t : rec.value("topics", json::array())) {
    messages += t.value("messages", 0.0);
    lost += t.value("lost", 0.0);
    if (t.value("topic", "") == idl::kTelemetryTopic) {
      telemetry = t.value("messages", 0.0);
      telemetry_lost = t.value("lost", 0.0);
    }
  }
  out["recorded_messages"] = messages;
  out["recorded_lost"] = lost;
  out["recorded_loss_pct"] = messages + lost > 0 ? 100 * lost / (messages + lost) : 0;
  out["recorded_telemetry_loss_pct"] =
      telemetry + telemetry_lost > 0 ? 100 * telemetry_lost / (telemetry + telemetry_lost) : 0;
  server_.stop_all(std::chrono::seconds(5));
  std::filesystem::remove(dir_ + "/swarm.mcap");
}

std::string fixed(const json& j, const char* key, int digits) {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, j[key].get<double>());
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Case> cases;
  double seconds = 8;
  try {
    cases = parse_cases(
        "10x1,100x1,1000x1,10x10,50x50,100x100,10x10:server,50x50:server,"
        "100x100:server");
    for (int i = 1; i + 1 < argc; i += 2) {
      const std::string a = argv[i];
      if (a == "--seconds")
        seconds = std::stod(argv[i + 1]);
      else if (a == "--cases")
        cases = parse_cases(argv[i + 1]);
      else
        throw std::runtime_error("unknown option " + a + " (--cases, --seconds)");
    }
    idl::load_qos_profiles();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_swarm_scale: %s\n", e.what());
    return 2;
  }
  const std::string dir = "/tmp/bench_swarm_scale_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  // Domains 21-30 and ports 11860-11869 for benches, apart from the tests.
  const int domain = 21 + static_cast<int>(::getpid() % 10);
  const int port = 11860 + static_cast<int>(::getpid() % 10);
  std::printf("%-16s %10s %9s %7s %8s %8s %7s %7s %7s %7s %8s\n", "case", "discovered", "turns/due",
              "miss%", "cpu%/veh", "rss/veh", "p50 ms", "p99 ms", "arm s", "takeoff", "loss %");
  int status = 0;
  for (const Case& c : cases) {
    json r;
    try {
      Bench bench(domain, port, seconds, dir);
      r = bench.run(c);
    } catch (const std::exception& e) {
      r = {{"vehicles", c.vehicles}, {"processes", c.processes}, {"error", e.what()}};
    }
    r["case"] = c.name();
    if (r.contains("error")) status = 1;
    const std::string discovered = r.contains("discovered_s") && r["discovered_s"].is_number()
                                       ? fixed(r, "discovered_s", 2) + " s"
                                       : std::to_string(r.value("discovered", 0)) + " seen";
    std::printf(
        "%-16s %10s %9s %7s %8s %8s %7s %7s %7s %7s %8s%s\n", c.name().c_str(), discovered.c_str(),
        fixed(r, "loop_turns_per_due", 3).c_str(), fixed(r, "deadline_miss_pct", 2).c_str(),
        fixed(r, "cpu_per_vehicle_pct", 2).c_str(), fixed(r, "rss_per_vehicle_mib", 1).c_str(),
        fixed(r, "latency_p50_ms", 2).c_str(), fixed(r, "latency_p99_ms", 2).c_str(),
        r.contains("arm") ? fixed(r["arm"], "wall_s", 2).c_str() : "-",
        r.contains("takeoff") ? fixed(r["takeoff"], "wall_s", 2).c_str() : "-",
        fixed(r, "recorded_loss_pct", 2).c_str(), r.value("cpu_bound", false) ? "  CPU-bound" : "");
    std::printf("%s\n", r.dump().c_str());
    std::fflush(stdout);
  }
  std::filesystem::remove_all(dir);
  return status;
}
