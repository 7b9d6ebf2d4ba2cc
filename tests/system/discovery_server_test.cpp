// The swarm behind Fast DDS Discovery Servers, with real processes on loopback: a server of ours
// (swarm-gs discovery-server) and Fast DDS's own tool (fast-discovery-server, fastdds-tools) as a
// redundant pair; a vehicle id flown twice is refused as with simple discovery; swarm-gs launch with
// discovery: server starts its servers, flies, records every vehicle and stops them last; bad
// settings are refused by name. Each test has its own servers' ports, so it meets nobody else's
// participants whatever the domain.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using nlohmann::json;
using swarm::test::eventually;
using swarm::test::run_json;
using swarm::test::ScratchDir;
using swarm::test::test_domain;

const std::string kGs = std::string(SWARM_BIN_DIR) + "/swarm-gs";
const std::string kAgent = std::string(SWARM_BIN_DIR) + "/swarm-agent";

// Server ports of this suite (above Fast DDS's default 11811, which a user's server may hold).
constexpr int kPortBase = 11890;

std::string servers(int first_port, int count) {
  std::string out;
  for (int i = 0; i < count; ++i)
    out += (i ? "," : "") + std::string("127.0.0.1:") + std::to_string(first_port + i);
  return out;
}

// swarm-gs discovery-server with that id, up once it has written its ready file.
std::unique_ptr<swarm::test::Child> our_server(const ScratchDir& dir, int domain, int id,
                                               int port) {
  const std::string ready = (dir / ("server-" + std::to_string(id) + ".ready")).string();
  auto s = std::make_unique<swarm::test::Child>(
      std::vector<std::string>{kGs, "--domain", std::to_string(domain), "discovery-server",
                               "--listen", "127.0.0.1:" + std::to_string(port), "--id",
                               std::to_string(id), "--ready-file", ready, "--json"},
      dir / ("server-" + std::to_string(id) + ".json"),
      dir / ("server-" + std::to_string(id) + ".log"));
  EXPECT_TRUE(eventually(10, [&] { return std::filesystem::exists(ready); })) << s->log();
  return s;
}

std::unique_ptr<swarm::test::Child> vehicle(const ScratchDir& dir, int domain,
                                            const std::string& servers, int id,
                                            const std::string& name, double x) {
  return std::make_unique<swarm::test::Child>(
      std::vector<std::string>{kAgent, "run", "--id", std::to_string(id), "--domain",
                               std::to_string(domain), "--start", std::to_string(x) + ",0,0",
                               "--discovery-server", servers, "--json"},
      dir / (name + ".json"), dir / (name + ".log"));
}

// What swarm-gs status --json shows behind these servers, by vehicle id.
std::map<int, json> status_behind(int domain, const std::string& servers) {
  const swarm::test::JsonResult r = run_json(kGs + " --domain " + std::to_string(domain) +
                                             " --discovery-server " + servers + " status --json");
  std::map<int, json> out;
  if (r.json.is_array()) {
    for (const json& v : r.json) out[v["id"].get<int>()] = v;
  }
  return out;
}

// Behind a server a vehicle process hears only of those whose endpoints match its own, and no
// topic has vehicles on both sides: what lets the later process of two flying id 7 hear of the
// earlier is that each claims its ids on a topic of their own.
TEST(DiscoveryServer, AnIdFlownTwiceIsRefusedBehindTheServer) {
  ScratchDir dir("discovery_duplicate");
  const int domain = test_domain(88);
  const std::string list = servers(kPortBase, 1);
  auto server = our_server(dir, domain, 0, kPortBase);
  auto first = vehicle(dir, domain, list, 7, "first", 0);
  ASSERT_TRUE(eventually(10, [&] { return status_behind(domain, list).count(7) > 0; }))
      << first->log();
  auto second = vehicle(dir, domain, list, 7, "second", 3);
  EXPECT_TRUE(eventually(10, [&] {
    const auto seen = status_behind(domain, list);
    return seen.count(7) && seen.at(7)["state"] == "CONFLICT";
  }));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(second->stop(), 0) << second->log();
  EXPECT_EQ(first->stop(), 0) << first->log();
  const json a = first->output(), b = second->output();
  ASSERT_TRUE(a.contains("vehicles") && b.contains("vehicles")) << a << b;
  EXPECT_FALSE(a["vehicles"][0]["duplicate_id"].get<bool>()) << a;
  EXPECT_TRUE(b["vehicles"][0]["duplicate_id"].get<bool>()) << b << second->log();
  EXPECT_EQ(server->stop(), 0) << server->log();
  EXPECT_GE(server->output().value("clients_seen", 0), 2) << server->output();
}

// Two servers, each client told of both: ours and Fast DDS's own tool. With ours gone, the other
// still introduces a vehicle that starts afterwards to a ground station that starts after it.
TEST(DiscoveryServer, TheSecondOfTwoServersCarriesOnAlone) {
  ASSERT_EQ(::access("/usr/bin/fast-discovery-server", X_OK), 0)
      << "fast-discovery-server (fastdds-tools) is not installed: run scripts/setup.sh";
  ScratchDir dir("discovery_redundant");
  const int domain = test_domain(89);
  const int port0 = kPortBase + 1, port1 = kPortBase + 2;
  const std::string list = servers(port0, 2);
  auto ours = our_server(dir, domain, 0, port0);
  swarm::test::Child theirs(
      {"/usr/bin/fast-discovery-server", "-i", "1", "-l", "127.0.0.1", "-p", std::to_string(port1)},
      dir / "fast-discovery-server.out", dir / "fast-discovery-server.log");
  ASSERT_TRUE(theirs.started());
  auto one = vehicle(dir, domain, list, 1, "one", 0);
  ASSERT_TRUE(eventually(10, [&] { return status_behind(domain, list).count(1) > 0; }))
      << one->log();
  EXPECT_EQ(ours->stop(), 0) << ours->log();
  auto two = vehicle(dir, domain, list, 2, "two", 2);
  EXPECT_TRUE(eventually(15, [&] {
    const auto seen = status_behind(domain, list);
    return seen.count(1) && seen.count(2) && seen.at(1)["state"] == "OK" &&
           seen.at(2)["state"] == "OK";
  })) << two->log();
  EXPECT_EQ(two->stop(), 0) << two->log();
  EXPECT_EQ(one->stop(), 0) << one->log();
}

// A launch with discovery: server, two servers and two vehicles per process: the report says how
// it discovered, the recording holds every vehicle, and no server outlives the launch.
TEST(DiscoveryServer, ALaunchStartsItsServersAndStopsThemLast) {
  ScratchDir dir("discovery_launch");
  const int domain = test_domain(90);
  const std::string list = servers(kPortBase + 3, 2);
  const std::string scenario = (dir / "four.yaml").string();
  const std::string record = (dir / "four.mcap").string();
  std::ofstream(scenario) << "name: four-behind-servers\n"
                             "vehicle: "
                          << SWARM_SOURCE_DIR << "/configs/vehicles/tricopter-2015.yaml\n"
                          << "speed: 2.0\n"
                             "processes: 2\n"
                             "discovery: server\n"
                             "discovery_server: "
                          << list << "\nrecord: " << record
                          << "\nvehicles:\n"
                             "  - {id: 1, start_m: [0, 0, 0]}\n"
                             "  - {id: 2, start_m: [1, 0, 0]}\n"
                             "  - {id: 3, start_m: [2, 0, 0]}\n"
                             "  - {id: 4, start_m: [3, 0, 0]}\n"
                             "mission:\n"
                             "  - {do: arm}\n"
                             "  - {do: takeoff, altitude_m: 1.0}\n"
                             "  - {do: wait, seconds: 2}\n"
                             "  - {do: land}\n"
                             "  - {do: disarm}\n";
  const swarm::test::LaunchFiles files(dir.path());
  const swarm::test::JsonResult launch =
      run_json(files.command(domain, scenario) + " ; cat " + files.report, 180);
  ASSERT_TRUE(launch.json.is_object()) << launch.log;
  const json& r = launch.json;
  EXPECT_EQ(r["exit_code"], 0) << r.dump(2);
  EXPECT_EQ(r["end"], "mission_complete") << r.dump(2);
  EXPECT_EQ(r["discovery"], "server");
  EXPECT_EQ(r["discovery_servers"], list);
  EXPECT_EQ(r["processes"], 2u);
  EXPECT_TRUE(r["failures"].empty()) << r.dump(2);
  EXPECT_TRUE(swarm::test::processes_on_domain("discovery-server", domain).empty());
  for (int id : {0, 1}) {
    const std::string log =
        swarm::test::read_file(files.logs + "/discovery-server-" + std::to_string(id) + ".log");
    EXPECT_FALSE(log.empty()) << "server " << id << " has no log";
  }
  std::string log;
  EXPECT_EQ(swarm::test::recorded_vehicles(record, &log), (std::set<int>{1, 2, 3, 4})) << log;
}

// A launch whose server cannot listen (its port held by another program) says so and flies
// nothing; bad settings are refused with the option, variable or key that holds them.
TEST(DiscoveryServer, BadSettingsAreRefusedByName) {
  ScratchDir dir("discovery_bad");
  const int domain = test_domain(91);
  const std::string gs = kGs + " --domain " + std::to_string(domain);

  swarm::test::JsonResult r = run_json(gs + " --discovery-server 127.0.0.1:0 status --json");
  EXPECT_EQ(r.status, 2) << r.log;
  EXPECT_EQ(r.json["error"]["kind"], "discovery") << r.json;
  EXPECT_EQ(r.json["error"]["option"], "--discovery") << r.json;
  r = run_json("env SWARM_DISCOVERY_SERVER=no-such-host.invalid " + kAgent +
               " run --id 1 --domain " + std::to_string(domain) + " --json");
  EXPECT_EQ(r.status, 2) << r.log;
  EXPECT_EQ(r.json["error"]["option"], "SWARM_DISCOVERY_SERVER") << r.json;

  const int port = kPortBase + 5;
  const int held = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(held, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(held, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  const std::string scenario = (dir / "held.yaml").string();
  std::ofstream(scenario) << "discovery: server\ndiscovery_server: 127.0.0.1:" << port
                          << "\nvehicles:\n  - {id: 1, start_m: [0, 0, 0]}\n";
  const swarm::test::LaunchFiles files(dir.path());
  r = run_json(files.command(domain, scenario) + " ; cat " + files.report, 60);
  ::close(held);
  ASSERT_TRUE(r.json.is_object()) << r.log;
  EXPECT_EQ(r.json["exit_code"], 1) << r.json.dump(2);
  EXPECT_EQ(r.json["end"], "not_started") << r.json.dump(2);
  EXPECT_TRUE(swarm::test::processes_on_domain("swarm-agent", domain).empty());

  std::ofstream(scenario) << "discovery_server: 127.0.0.1:" << port
                          << "\nvehicles:\n  - {id: 1, start_m: [0, 0, 0]}\n";
  r = run_json(gs + " launch " + scenario + " --json");
  EXPECT_EQ(r.status, 2) << r.log;
  EXPECT_EQ(r.json["error"]["key"], "discovery_server") << r.json;
  std::ofstream(scenario) << "processes: some\nvehicles:\n  - {id: 1, start_m: [0, 0, 0]}\n";
  r = run_json(gs + " launch " + scenario + " --json");
  EXPECT_EQ(r.status, 2) << r.log;
  EXPECT_EQ(r.json["error"]["key"], "processes") << r.json;
}

}  // namespace
