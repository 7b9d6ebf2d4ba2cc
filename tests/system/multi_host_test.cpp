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
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using nlohmann::json;
using swarm::test::run_command;

// Three namespaces "<prefix>-gs", "-veh", "-radio" at 10.79.0.1-3 on a bridge; removed on
// destruction.
class Hosts {
 public:
  explicit Hosts(std::string prefix) : p_(std::move(prefix)) {
    remove();
    std::string script = "set -e; ip link add " + p_ + "-br type bridge; ip link set " + p_ +
                         "-br up; ip link set " + p_ + "-br multicast off;";
    int i = 1;
    for (const char* n : {"gs", "veh", "radio"}) {
      const std::string ns = p_ + "-" + n, a = p_ + n[0] + "a", b = p_ + n[0] + "b";
      script += "ip netns add " + ns + "; ip link add " + a + " type veth peer name " + b +
                "; ip link set " + a + " netns " + ns + "; ip link set " + b + " master " + p_ +
                "-br multicast off up; ip -n " + ns + " addr add 10.79.0." + std::to_string(i++) +
                "/24 dev " + a + "; ip -n " + ns + " link set " + a + " multicast off up; ip -n " +
                ns + " link set lo up;";
    }
    const swarm::test::CommandResult r = run_command("sh -c '" + script + "'", 30);
    ok_ = r.status == 0;
    error_ = r.out;
  }
  ~Hosts() { remove(); }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  std::string ns(const std::string& host) const { return p_ + "-" + host; }
  // The command lines of the processes in that namespace.
  std::vector<std::string> processes(const std::string& host) const {
    const swarm::test::CommandResult r = run_command("ip netns pids " + ns(host), 10);
    std::vector<std::string> out;
    std::istringstream pids(r.out);
    for (std::string pid; pids >> pid;) {
      std::ifstream in("/proc/" + pid + "/cmdline");
      std::string cmdline((std::istreambuf_iterator<char>(in)), {});
      for (char& c : cmdline) c = c == '\0' ? ' ' : c;
      out.push_back(cmdline);
    }
    return out;
  }

 private:
  void remove() {
    run_command("sh -c 'for n in gs veh radio; do ip netns del " + p_ +
                    "-$n 2>/dev/null; done; ip link del " + p_ + "-br 2>/dev/null; true'",
                30);
  }
  std::string p_;
  bool ok_ = false;
  std::string error_;
};

std::size_t count_with(const std::vector<std::string>& lines, const std::string& what) {
  std::size_t n = 0;
  for (const std::string& l : lines) n += l.find(what) != std::string::npos;
  return n;
}

TEST(MultiHost, ALaunchAcrossThreeHostsWithUnicastDiscoveryRecordsEveryVehicle) {
  // The test command runs as root (README); without, it says so rather than pass unseen.
  ASSERT_EQ(::geteuid(), 0u) << "needs root to make network namespaces";
  const Hosts hosts("sw" + std::to_string(::getpid() % 100000));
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
