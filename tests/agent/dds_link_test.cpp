// What the vehicles' DDS link does when Fast DDS refuses a sample: with keyed topics that hold four
// vehicles, a fleet of six has two of each topic's samples refused, and the link counts them by
// topic instead of dropping them unsaid. The instance limit itself is named with its profile.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "scratch_dir.hpp"
#include "swarm/agent/fleet_link.hpp"
#include "swarm/agent/peer_watch.hpp"

namespace swarm::agent {
namespace {

// The shipped QoS file with every max_instances at 4: loaded once for the whole test program.
std::string four_instance_profiles() {
  static const test::ScratchDir dir("dds_link_test");
  static const std::string path = [&] {
    std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/configs/dds/swarm_qos.xml");
    const std::string shipped{std::istreambuf_iterator<char>(in), {}};
    const std::string four =
        std::regex_replace(shipped, std::regex("<max_instances>1000</max_instances>"),
                           "<max_instances>4</max_instances>");
    const std::string p = (dir / "four.xml").string();
    std::ofstream(p) << four;
    ::setenv("SWARM_QOS_FILE", p.c_str(), 1);
    idl::load_qos_profiles();
    return p;
  }();
  return path;
}

TEST(InstanceLimit, TheSmallestProfileIsNamedWithItsFile) {
  const std::string file = four_instance_profiles();
  EXPECT_FALSE(idl::instance_limit_error(4, {"status_writer", "telemetry_reader"}).has_value());
  const auto e = idl::instance_limit_error(5, {"status_writer", "telemetry_reader"});
  ASSERT_TRUE(e.has_value());
  EXPECT_NE(e->find("5 vehicles, but a keyed topic holds at most 4 (max_instances of QoS profile "
                    "status_writer in " +
                    file),
            std::string::npos)
      << *e;
  EXPECT_THROW(idl::instance_limit_error(1, {"no_such_profile"}), idl::DdsError);
}

TEST(DdsLink, SamplesFastDdsRefusesAreCountedByTopic) {
  four_instance_profiles();
  // A client of a server nobody runs: this participant meets no one else's.
  idl::set_process_discovery(idl::discovery_config("server", "127.0.0.1:11899", "test"));
  idl::Participant participant(0, "dds_link_test");
  PeerWatch peers({1, 2, 3, 4, 5, 6}, 0);
  DdsLink link(participant, peers);
  for (std::uint16_t id = 1; id <= 6; ++id) {
    msg::Status s;
    s.vehicle_id(id);
    link.send_status(s);
    msg::Telemetry t;
    t.vehicle_id(id);
    link.send_telemetry(t);
  }
  const auto failed = link.failed_writes();
  EXPECT_EQ(failed.at("swarm/status"), 2u);
  EXPECT_EQ(failed.at("swarm/telemetry"), 2u);
  EXPECT_EQ(failed.count("swarm/command_ack"), 0u);
}

// What a program prints with --json, run with the four-instance profiles.
nlohmann::json json_of(const std::string& command, int& status) {
  const std::string out =
      (std::filesystem::path(four_instance_profiles()).parent_path() / "out.json").string();
  const int raw = std::system((command + " > " + out + " 2>/dev/null").c_str());
  status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(out);
  return nlohmann::json::parse(in, nullptr, false);
}

// Refused before they start, naming the file: a fleet process of five, and a launch of five.
TEST(InstanceLimit, ProgramsRefuseMoreVehiclesThanTheProfilesHold) {
  const std::string file = four_instance_profiles();
  int status = 0;
  const nlohmann::json run =
      json_of(std::string(SWARM_BIN_DIR) + "/swarm-agent run --ids 1-5 --domain 0 --json", status);
  EXPECT_EQ(status, 2);
  EXPECT_EQ(run["error"]["kind"], "instance_limit") << run;
  EXPECT_EQ(run["error"]["option"], "--ids") << run;
  EXPECT_EQ(run["error"]["file"], file) << run;
  const std::string scenario = (std::filesystem::path(file).parent_path() / "five.yaml").string();
  std::ofstream(scenario) << "grid: {count: 5}\n";
  const nlohmann::json launch = json_of(
      std::string(SWARM_BIN_DIR) + "/swarm-gs --domain 0 launch " + scenario + " --json", status);
  EXPECT_EQ(status, 2);
  EXPECT_EQ(launch["end"], "not_started") << launch;
  EXPECT_EQ(launch["processes"], 0) << launch;
  ASSERT_EQ(launch["failures"].size(), 1u) << launch;
  EXPECT_EQ(launch["failures"][0]["kind"], "setup") << launch;
}

}  // namespace
}  // namespace swarm::agent
