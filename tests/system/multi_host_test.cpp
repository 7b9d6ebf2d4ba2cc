// A swarm across three hosts: network namespaces joined by veth pairs on a bridge, with no multicast
// anywhere (the interfaces have it off), so only unicast discovery through a Discovery Server can
// work. The ground-station host runs the launch, its Discovery Server and the recorder; the vehicle
// host the vehicles on DDS; the radio host the radio emulator, the bridge and a radio vehicle. The
// launch flies a formation there, and the recording holds every vehicle. Needs root (it makes
// namespaces and links), as the test command has.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "namespaces.hpp"
#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using nlohmann::json;
using swarm::test::run_command;

// Three namespaces "<prefix>-gs", "-veh", "-radio" at 10.79.0.1-3 on a bridge, multicast off.
std::string bridge_script(const std::string& p) {
  std::string script = " ip link add " + p + "-br type bridge; ip link set " + p +
                       "-br up; ip link set " + p + "-br multicast off;";
  int i = 1;
  for (const char* n : {"gs", "veh", "radio"}) {
    const std::string ns = p + "-" + n, a = p + n[0] + "a", b = p + n[0] + "b";
    script += "ip link add " + a + " type veth peer name " + b + "; ip link set " + a + " netns " +
              ns + "; ip link set " + b + " master " + p + "-br multicast off up; ip -n " + ns +
              " addr add 10.79.0." + std::to_string(i++) + "/24 dev " + a + "; ip -n " + ns +
              " link set " + a + " multicast off up;";
  }
  return script;
}

std::size_t count_with(const std::vector<std::string>& lines, const std::string& what) {
  std::size_t n = 0;
  for (const std::string& l : lines) n += l.find(what) != std::string::npos;
  return n;
}

TEST(MultiHost, ALaunchAcrossThreeHostsWithUnicastDiscoveryRecordsEveryVehicle) {
  // The test command runs as root (README); without, it says so rather than pass unseen.
  ASSERT_EQ(::geteuid(), 0u) << "needs root to make network namespaces";
  const std::string prefix = "sw" + std::to_string(::getpid() % 100000);
  const swarm::test::Namespaces hosts(prefix, {"gs", "veh", "radio"}, bridge_script(prefix));
  ASSERT_TRUE(hosts.ok()) << "cannot make network namespaces here: " << hosts.error();
  swarm::test::ScratchDir dir("multi_host");
  const std::string scenario = (dir / "three-hosts.yaml").string();
  const std::string record = (dir / "three-hosts.mcap").string();
  std::ofstream(scenario) << "name: three-hosts\nvehicle: " << SWARM_SOURCE_DIR
                          << "/configs/vehicles/tricopter-2015.yaml\n"
                             "discovery: server\n"
                             "discovery_server: 10.79.0.1:11811\n"
                             "run_vehicles_with: ip netns exec "
                          << hosts.ns("veh") << "\nrun_radio_with: ip netns exec "
                          << hosts.ns("radio") << "\nrecord: " << record
                          << "\nvehicles:\n"
                             "  - {id: 1, start_m: [0, 0, 0]}\n"
                             "  - {id: 2, start_m: [1, 0, 0]}\n"
                             "  - {id: 3, start_m: [2, 0, 0]}\n"
                             "  - {id: 4, start_m: [3, 0, 0], link: xbee}\n"
                             "mission:\n"
                             "  - {do: arm}\n"
                             "  - {do: takeoff, altitude_m: 1.0}\n"
                             "  - {do: formation, shape: line, spacing_m: 1.5}\n"
                             "  - {do: land}\n"
                             "  - {do: disarm}\n";
  const swarm::test::LaunchFiles files(dir.path());
  swarm::test::BackgroundCommand launch("ip netns exec " + hosts.ns("gs") + " " +
                                        files.command(swarm::test::test_domain(92), scenario));
  ASSERT_TRUE(launch.started());
  // While it flies: each process on the host it belongs to.
  std::vector<std::string> gs, veh, radio;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline &&
         swarm::test::progress_event(files.progress, "started").is_null()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  gs = hosts.processes("gs");
  veh = hosts.processes("veh");
  radio = hosts.processes("radio");
  const int status = launch.finish();
  EXPECT_EQ(count_with(veh, "swarm-agent run"), 3u) << launch.out();
  EXPECT_EQ(count_with(radio, "swarm-agent run"), 1u);
  EXPECT_EQ(count_with(radio, "radio-sim"), 1u);
  EXPECT_EQ(count_with(radio, "swarm-bridge"), 2u);  // the emulator and the bridge
  EXPECT_EQ(count_with(gs, " discovery-server --listen 10.79.0.1:11811"), 1u);
  EXPECT_EQ(count_with(gs, " record "), 1u);
  EXPECT_EQ(count_with(gs, "swarm-agent"), 0u);

  const json r = swarm::test::read_json(files.report);
  EXPECT_EQ(status, 0) << launch.out();
  EXPECT_EQ(r["end"], "mission_complete") << r.dump(2);
  EXPECT_EQ(r["discovery"], "server");
  EXPECT_TRUE(r["failures"].empty()) << r.dump(2);
  std::string log;
  EXPECT_EQ(swarm::test::recorded_vehicles(record, &log), (std::set<int>{1, 2, 3, 4})) << log;
}

}  // namespace
