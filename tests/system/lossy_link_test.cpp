// The swarm over a bad link: the vehicles' host and the ground station's (network namespaces)
// joined only by lossy_link, which loses 20 % of the packets each way and delays the rest by
// 50 ms (netem's job, in user space: this kernel has no sch_netem). Discovery is unicast, through
// a Discovery Server on the ground-station host. Commands are still executed once each and in
// order, and a vehicle killed in flight is still LOST within 1.5 s. This test process joins the
// ground-station host itself and commands and watches from there. Needs root, as the test command
// has.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "namespaces.hpp"
#include "scratch_dir.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/idl/discovery.hpp"
#include "system_test_support.hpp"

namespace {

using namespace swarm;
using namespace std::chrono_literals;
using clock_type = std::chrono::steady_clock;
using swarm::test::run_command;

constexpr const char* kServer = "10.81.0.1:11811";

// The lossy link's device in each host: 10.81.0.1 (gs) and 10.81.0.2 (veh), point to point.
bool address_link(const test::Namespaces& hosts) {
  return run_command(
             "sh -c 'set -e; ip -n " + hosts.ns("gs") +
                 " addr add 10.81.0.1 peer 10.81.0.2 dev lossy0; ip -n " + hosts.ns("veh") +
                 " addr add 10.81.0.2 peer 10.81.0.1 dev lossy0; for n in gs veh; do ip -n " +
                 hosts.prefix() + "-$n link set lossy0 multicast off up; done'",
             30)
             .status == 0;
}

bool enter(const std::string& ns) {
  const int fd = ::open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
  const bool ok = fd >= 0 && ::setns(fd, CLONE_NEWNET) == 0;
  if (fd >= 0) ::close(fd);
  return ok;
}

std::string bin(const std::string& program) { return std::string(SWARM_BIN_DIR) + "/" + program; }

TEST(LossyLink, CommandsAreExecutedOnceEachInOrderAndAKilledVehicleIsLostWithinOneAndAHalfSeconds) {
  ASSERT_EQ(::geteuid(), 0u) << "needs root to make network namespaces";
  const test::Namespaces hosts("lo" + std::to_string(::getpid() % 100000), {"gs", "veh"});
  ASSERT_TRUE(hosts.ok()) << "cannot make network namespaces here: " << hosts.error();
  test::ScratchDir dir("lossy_link");
  const std::string ready = (dir / "link.ready").string();
  test::Child link({bin("lossy_link"), "--ns-a", hosts.ns("gs"), "--ns-b", hosts.ns("veh"),
                    "--loss", "0.2", "--delay-ms", "50", "--seed", "15", "--ready-file", ready},
                   dir / "link.json", dir / "link.log");
  ASSERT_TRUE(test::eventually(10, [&] { return std::filesystem::exists(ready); })) << link.log();
  ASSERT_TRUE(address_link(hosts));
  const std::string domain = std::to_string(test::test_domain(94));
  const std::string server_ready = (dir / "server.ready").string();
  test::Child server(
      {"/usr/bin/env", "ip", "netns", "exec", hosts.ns("gs"), bin("swarm-gs"), "--domain", domain,
       "discovery-server", "--listen", kServer, "--id", "0", "--ready-file", server_ready},
      dir / "server.out", dir / "server.log");
  ASSERT_TRUE(test::eventually(10, [&] { return std::filesystem::exists(server_ready); }))
      << server.log();
  std::vector<std::unique_ptr<test::Child>> vehicles;
  for (int id = 1; id <= 3; ++id) {
    vehicles.push_back(std::make_unique<test::Child>(
        std::vector<std::string>{"/usr/bin/env", "ip", "netns", "exec", hosts.ns("veh"),
                                 bin("swarm-agent"), "run", "--domain", domain, "--id",
                                 std::to_string(id), "--start", std::to_string(id) + ",0,0",
                                 "--discovery-server", kServer, "--json"},
        dir / ("vehicle-" + std::to_string(id) + ".json"),
        dir / ("vehicle-" + std::to_string(id) + ".log")));
  }
  // From here on this process is on the ground-station host, a client of its server.
  ASSERT_TRUE(enter(hosts.ns("gs")));
  ASSERT_FALSE(idl::use_discovery("server", kServer).has_value());
  idl::load_qos_profiles();
  idl::Participant participant(std::stoi(domain), "lossy_link_test");
  gs::SwarmView view(participant);
  gs::Commander commander(participant);
  const auto everyone_ok = [&](std::size_t n) {
    view.poll();
    std::size_t ok = 0;
    for (const auto& [id, v] : view.vehicles()) ok += v.state() == gs::VehicleState::kOk;
    return ok == n;
  };
  ASSERT_TRUE(test::eventually(40, [&] { return everyone_ok(3); }))
      << "the vehicles were not all discovered over the link\n"
      << vehicles[0]->log();

  // Each command to the three, answered by each with the mode it leads to.
  std::vector<std::uint16_t> all{1, 2, 3};
  int sent = 0;
  const auto command = [&](const std::vector<std::uint16_t>& to, msg::CommandKind kind,
                           msg::FlightMode after) {
    ++sent;
    for (const gs::CommandOutcome& o : commander.send(to, kind, 1.0f, 15s)) {
      EXPECT_EQ(o.result, gs::CommandOutcome::Result::kAccepted)
          << "command " << sent << " to vehicle " << o.id << ": " << o.reason;
      EXPECT_EQ(o.mode_after, after) << "command " << sent << " to vehicle " << o.id;
    }
  };
  command(all, msg::CMD_ARM, msg::MODE_ARMED);
  command(all, msg::CMD_TAKEOFF, msg::MODE_TAKEOFF);
  EXPECT_TRUE(test::eventually(20, [&] {
    view.poll();
    for (const auto& [id, v] : view.vehicles())
      if (!v.telemetry || v.telemetry->mode() != msg::MODE_HOLD) return false;
    return true;
  })) << "not every vehicle reached its altitude";
  command(all, msg::CMD_HOLD, msg::MODE_HOLD);

  // Vehicle 3 dies in the air.
  const auto killed = clock_type::now();
  ::kill(vehicles[2]->pid(), SIGKILL);
  ASSERT_TRUE(test::eventually(5, [&] {
    view.poll();
    return view.vehicles().at(3).state() == gs::VehicleState::kLost;
  }));
  const double lost_after = std::chrono::duration<double>(clock_type::now() - killed).count();
  EXPECT_LE(lost_after, 1.5);
  std::printf("vehicle 3 LOST %.3f s after SIGKILL over the lossy link\n", lost_after);

  command({1, 2}, msg::CMD_LAND, msg::MODE_LANDING);
  EXPECT_TRUE(test::eventually(30, [&] {
    view.poll();
    for (const std::uint16_t id : std::vector<std::uint16_t>{1, 2}) {
      const auto& v = view.vehicles().at(id);
      if (!v.telemetry || v.telemetry->mode() != msg::MODE_LANDED) return false;
    }
    return true;
  })) << "vehicles 1 and 2 did not land";
  command({1, 2}, msg::CMD_DISARM, msg::MODE_DISARMED);

  // Once each: every command executed once and none refused, however often it was resent.
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(vehicles[static_cast<std::size_t>(i)]->stop(), 0)
        << vehicles[static_cast<std::size_t>(i)]->log();
    const nlohmann::json j = vehicles[static_cast<std::size_t>(i)]->output();
    ASSERT_TRUE(j.contains("vehicles")) << j;
    EXPECT_EQ(j["vehicles"][0]["commands_executed"], 5) << j;
    EXPECT_EQ(j["vehicles"][0]["commands_refused"], 0) << j;
    std::printf("vehicle %d: %s\n", i + 1, j["vehicles"][0].dump().c_str());
  }
  // And the link really lost about a fifth of what it carried, each way.
  EXPECT_EQ(link.stop(), 0) << link.log();
  const nlohmann::json l = link.output();
  std::printf("link: %s\n", l.dump().c_str());
  for (const char* way : {"a_to_b", "b_to_a"}) {
    ASSERT_TRUE(l.contains(way)) << l;
    const double relayed = l[way]["relayed"], dropped = l[way]["dropped"];
    ASSERT_GT(relayed + dropped, 500) << l;
    EXPECT_NEAR(dropped / (relayed + dropped), 0.2, 0.04) << l;
  }
}

}  // namespace
