// Radio vehicles as full members of the swarm, with real processes: swarm-gs launch of a
// `link: xbee` scenario starts the radio emulator, the bridge and agents that speak only XBee
// frames on their ptys; the ground station commands them on DDS as any other vehicle.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using swarm::test::run_command;
using swarm::test::test_domain;

const std::string kGs = std::string(SWARM_BIN_DIR) + "/swarm-gs";
const std::string kConfigs = std::string(SWARM_SOURCE_DIR) + "/configs";

fs::path temp_dir(const std::string& name) {
  static const swarm::test::ScratchDir base("radio_flight_test");
  const auto d = base / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The last row of a CSV as column -> value.
std::map<std::string, std::string> last_row(const fs::path& csv) {
  std::ifstream f(csv);
  std::string header, line, last;
  std::getline(f, header);
  while (std::getline(f, line)) last = line;
  std::map<std::string, std::string> row;
  std::stringstream h(header), v(last);
  for (std::string name, value; std::getline(h, name, ',') && std::getline(v, value, ',');)
    row[name] = value;
  return row;
}

// Flies configs/scenarios/radio.yaml (with `loss` on the air) recorded, and checks what every
// vehicle says it executed: arm, takeoff, two formations (a load and a start each), land, disarm.
void fly_radio_mission(int slot, double loss, const std::string& name) {
  const fs::path dir = temp_dir(name);
  std::string scenario = swarm::test::read_file(kConfigs + "/scenarios/radio.yaml");
  // The modules' own retries would hide the loss; without them every fifth frame is lost, and the
  // bridge's resends and the vehicle's duplicate suppression do the work.
  scenario = std::regex_replace(
      scenario, std::regex("\\n  loss: [0-9.]+"),
      "\n  loss: " + std::to_string(loss) + (loss > 0 ? "\n  mac_retries: 0" : ""));
  // A lossy link also needs a longer lead: every start and its confirmation may take several
  // resends (half the lead is theirs; 30 s simulated at 2x gives each 7.5 s).
  if (loss > 0)
    scenario = std::regex_replace(scenario, std::regex("(do: formation,)"), "$1 lead_s: 30,");
  // And a longer failsafe.link_hold_s: four heartbeats a second, a fifth of them lost, lose three in
  // a row about once a minute per vehicle; two seconds' worth (eight) almost never.
  if (loss > 0) {
    std::string vehicle = swarm::test::read_file(kConfigs + "/vehicles/tricopter-2015.yaml");
    vehicle =
        std::regex_replace(vehicle, std::regex("\\n  link_hold_s: 1 "), "\n  link_hold_s: 2 ");
    std::ofstream(dir / "tricopter-lossy.yaml") << vehicle;
    scenario = std::regex_replace(scenario, std::regex("\\nspeed:"),
                                  "\nvehicle: tricopter-lossy.yaml\nspeed:");
  }
  std::ofstream(dir / "radio.yaml") << scenario;
  const auto r = swarm::test::run_json(kGs + " --domain " + std::to_string(test_domain(slot)) +
                                           " launch --json " + (dir / "radio.yaml").string() +
                                           " --log-dir " + (dir / "logs").string() + " --record " +
                                           (dir / "flight.mcap").string(),
                                       240);
  ASSERT_EQ(r.status, 0) << r.log;
  EXPECT_EQ(r.json["failures"], nlohmann::json::array()) << r.log;
  EXPECT_EQ(r.json["end"], "mission_complete") << r.log;
  std::map<int, nlohmann::json> commands;
  for (const nlohmann::json& c : r.json["commands"]) commands[c["vehicle"].get<int>()] = c;
  ASSERT_EQ(run_command(kGs + " export " + (dir / "flight.mcap").string() + " --csv " +
                        (dir / "csv").string())
                .status,
            0);
  for (int id = 1; id <= 3; ++id) {
    const auto status = last_row(dir / "csv" / ("status_" + std::to_string(id) + ".csv"));
    ASSERT_FALSE(status.empty()) << "no status of vehicle " << id;
    EXPECT_EQ(status.at("link"), "xbee") << id;
    // Exactly once each, however often the bridge had to send it: the vehicle's own count.
    ASSERT_TRUE(commands.count(id)) << r.json.dump(2);
    EXPECT_EQ(commands[id]["executed"], 8) << r.json.dump(2);
    EXPECT_EQ(commands[id]["refused"], 0) << r.json.dump(2);
    // Telemetry and link statistics reached DDS for the radio vehicle too.
    EXPECT_TRUE(fs::exists(dir / "csv" / ("telemetry_" + std::to_string(id) + ".csv"))) << id;
    const auto link = last_row(dir / "csv" / ("link_stats_" + std::to_string(id) + ".csv"));
    ASSERT_FALSE(link.empty()) << id;
    EXPECT_GT(std::stod(link.at("latency_estimate_s")), 0.1) << id;  // the 150 ms link, each way
    if (loss > 0) {
      EXPECT_GT(std::stoi(link.at("retries")), 0) << id;
    }
  }
  // The agents said what the radio did (their --json summaries, in the launch's report): under
  // loss the bridge resent, and a resend of something already executed was answered again, never
  // executed again.
  if (loss > 0) {
    int resends = 0;
    for (int id = 1; id <= 3; ++id) resends += commands[id]["resends_answered"].get<int>();
    EXPECT_GT(resends, 0) << r.json.dump(2);
  }
}

TEST(RadioFlight, ThreeRadioVehiclesTakeOffFlyFormationsAndLand) {
  fly_radio_mission(60, 0.0, "clean");
}

TEST(RadioFlight, UnderTwentyPercentLossEveryCommandIsExecutedExactlyOnce) {
  fly_radio_mission(61, 0.2, "lossy");
}

// The vehicle as `swarm-gs status` sees it: its state and link ("" when it is not there).
std::pair<std::string, std::string> seen(int domain, int id) {
  const auto r = run_command(kGs + " --domain " + std::to_string(domain) +
                             " status --wait 3 --json 2>/dev/null");
  if (r.status != 0 || r.out.find('[') == std::string::npos) return {"", ""};
  for (const auto& v : nlohmann::json::parse(r.out.substr(r.out.find('[')))) {
    if (v["id"] == id) return {v["state"], v["link"]};
  }
  return {"", ""};
}

TEST(RadioFlight, TheBridgeAndTheVehicleSurviveTheRadioGoingAwayAndComingBack) {
  const fs::path dir = temp_dir("unplugged");
  const int domain = test_domain(62);
  const std::string bin = SWARM_BIN_DIR;
  const fs::path links = dir / "radio";
  const auto start_radio = [&] { return swarm::test::start_radio_sim(dir); };
  pid_t radio = start_radio();
  ASSERT_TRUE(fs::exists(links / "coordinator"));
  const pid_t bridge =
      swarm::test::spawn_logged({bin + "/swarm-bridge", "--port", (links / "coordinator").string(),
                                 "--domain", std::to_string(domain), "--json"},
                                dir / "bridge.log", dir / "bridge.json");
  const pid_t agent =
      swarm::test::spawn_logged({bin + "/swarm-agent", "run", "--json", "--id", "1", "--link",
                                 "xbee:" + (links / "vehicle-1").string()},
                                dir / "agent.log", dir / "agent.json");
  std::pair<std::string, std::string> v;
  for (int i = 0; i < 5 && v.first != "OK"; ++i) v = seen(domain, 1);
  EXPECT_EQ(v, std::make_pair(std::string("OK"), std::string("xbee")))
      << swarm::test::read_file(dir / "bridge.log");
  // The radio goes away (a USB module unplugged): the ground station no longer sees the vehicle as
  // OK, and neither the bridge nor the agent gives up.
  swarm::test::stop_process(radio);
  std::this_thread::sleep_for(std::chrono::seconds(4));
  EXPECT_NE(seen(domain, 1).first, "OK");
  radio = start_radio();
  for (int i = 0, done = 0; i < 6 && !done; ++i) {
    v = seen(domain, 1);
    done = v.first == "OK";
  }
  EXPECT_EQ(v, std::make_pair(std::string("OK"), std::string("xbee")))
      << swarm::test::read_file(dir / "bridge.log") << swarm::test::read_file(dir / "agent.log");
  swarm::test::stop_process(agent);
  swarm::test::stop_process(bridge);
  swarm::test::stop_process(radio);
  // The bridge lost its device and opened it again (its own count, --json at its end).
  const nlohmann::json bridged = swarm::test::read_json(dir / "bridge.json");
  ASSERT_TRUE(bridged.is_object()) << swarm::test::read_file(dir / "bridge.log");
  EXPECT_GE(bridged["port_lost"].get<int>(), 1) << bridged.dump(2);
  EXPECT_GE(bridged["reconnects"].get<int>(), 1) << bridged.dump(2);
  int heard = 0;  // packets from vehicle 1, the one flying
  for (const nlohmann::json& counts : bridged["vehicles"]) {
    if (counts["id"] == 1) heard = counts["packets_in"].get<int>();
  }
  EXPECT_GT(heard, 0) << bridged.dump(2);
  // The vehicle found its radio again (its own count).
  const nlohmann::json summary = swarm::test::read_json(dir / "agent.json");
  ASSERT_TRUE(summary.is_object()) << swarm::test::read_file(dir / "agent.log");
  EXPECT_GE(summary["radio"]["reconnects"].get<int>(), 1) << summary.dump(2);
}

}  // namespace
