// Scenario files: the shipped examples load; every mistake a user can make names file, line, key.
#include "swarm/groundstation/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scratch_dir.hpp"
#include "swarm/config/config_reader.hpp"

namespace {

using swarm::gs::load_scenario;
using swarm::gs::MissionStep;
using swarm::gs::Scenario;

const std::string kScenarios = std::string(SWARM_SOURCE_DIR) + "/configs/scenarios/";

// Writes text to a scenario file beside the shipped ones' vehicle folder layout (so relative
// vehicle paths resolve the same way) and returns its path.
std::string write_scenario(const std::string& text) {
  static const swarm::test::ScratchDir dir("scenario_test");
  const auto path = dir / "s.yaml";
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::string& text) {
  try {
    load_scenario(write_scenario(text));
  } catch (const swarm::config::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scenario, ShippedExamplesHaveThreeFiveAndTenVehicles) {
  const Scenario three = load_scenario(kScenarios + "three.yaml");
  const Scenario five = load_scenario(kScenarios + "five.yaml");
  const Scenario ten = load_scenario(kScenarios + "ten.yaml");
  EXPECT_EQ(three.vehicles.size(), 3u);
  EXPECT_EQ(five.vehicles.size(), 5u);
  EXPECT_EQ(ten.vehicles.size(), 10u);
  for (const Scenario* s : {&three, &five, &ten}) {
    ASSERT_FALSE(s->mission.empty()) << s->source;
    EXPECT_EQ(s->mission.front().action, MissionStep::Action::kArm);
    EXPECT_EQ(s->mission.back().action, MissionStep::Action::kDisarm);
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(three.vehicles[0].vehicle_file));
  EXPECT_EQ(three.vehicles[0].controller, "mpc");
  EXPECT_DOUBLE_EQ(ten.speed, 2.0);
}

TEST(Scenario, GridPlacesVehiclesInRowsFromTheOrigin) {
  const Scenario s = load_scenario(kScenarios + "ten.yaml");  // 5 columns, 1 m
  EXPECT_EQ(s.ids(), (std::vector<std::uint16_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_DOUBLE_EQ(s.vehicles[6].start_m[0], 1.0);
  EXPECT_DOUBLE_EQ(s.vehicles[6].start_m[1], 1.0);
  EXPECT_DOUBLE_EQ(s.vehicles[4].start_m[0], 4.0);
  EXPECT_DOUBLE_EQ(s.vehicles[4].start_m[1], 0.0);
}

TEST(Scenario, MissionStepsResolveTargetsAndParameters) {
  const Scenario s = load_scenario(write_scenario(R"(
vehicles:
  - {id: 7, start_m: [0, 0, 0]}
  - {id: 3, start_m: [1, 0, 0]}
  - {id: 5, start_m: [2, 0, 0], controller: pid}
mission:
  - {do: arm, timeout_s: 2}
  - {do: takeoff, agents: "3,5", altitude_m: 1.5, settle_timeout_s: 12}
  - {do: wait, seconds: 2.5}
  - {do: emergency, agents: "7"}
)"));
  EXPECT_EQ(s.ids(), (std::vector<std::uint16_t>{3, 5, 7}));  // sorted
  EXPECT_EQ(s.vehicles[1].controller, "pid");
  EXPECT_EQ(s.vehicles[0].controller, "");
  ASSERT_EQ(s.mission.size(), 4u);
  EXPECT_EQ(s.mission[0].agents, s.ids());  // "all" is every vehicle of the scenario
  EXPECT_DOUBLE_EQ(s.mission[0].ack_timeout_s, 2.0);
  EXPECT_EQ(s.mission[1].agents, (std::vector<std::uint16_t>{3, 5}));
  EXPECT_FLOAT_EQ(s.mission[1].altitude_m, 1.5f);
  EXPECT_DOUBLE_EQ(s.mission[1].settle_timeout_s, 12.0);
  EXPECT_EQ(s.mission[1].text, "takeoff 1.5 m (3,5)");
  EXPECT_EQ(s.mission[1].line, 8);
  EXPECT_DOUBLE_EQ(s.mission[2].seconds, 2.5);
  EXPECT_EQ(s.mission[3].action, MissionStep::Action::kEmergency);
  EXPECT_EQ(swarm::gs::command_kind(s.mission[3].action), swarm::msg::CMD_EMERGENCY_LAND);
}

TEST(Scenario, PlanStepsUseTheCommandLinesVocabulary) {
  const Scenario f = load_scenario(kScenarios + "formations.yaml");
  EXPECT_EQ(f.vehicles.size(), 6u);
  EXPECT_DOUBLE_EQ(f.separation.separation_m, 0.5);
  EXPECT_DOUBLE_EQ(f.separation.margin_m, 0.15);
  const Scenario s = load_scenario(write_scenario(R"(
separation_m: 0.8
separation_margin_m: 0.1
vehicles:
  - {id: 1}
  - {id: 2, start_m: [1, 0, 0]}
mission:
  - {do: formation, shape: circle, radius_m: 2, heading_deg: 90, centre_m: [1, 2, 1.5], lead_s: 3}
  - {do: formation, shape: custom, offsets_m: [0, 0, 0, 1, 0, 0]}
  - {do: trajectory, kind: sine, axis: x, amplitude_m: 0.3, period_s: 12, cycles: 2, governed: true}
  - {do: trajectory, kind: waypoints, waypoints_m: [0, 0, 1, 1, 1, 1], speed_m_s: 0.2}
  - {do: trajectory, kind: file, file: path.csv, allow_partial: true}
  - {do: goto, position_m: [0, 1, 1]}
)"));
  EXPECT_DOUBLE_EQ(s.separation.separation_m, 0.8);
  ASSERT_EQ(s.mission.size(), 6u);
  const MissionStep& c = s.mission[0];
  EXPECT_EQ(c.action, MissionStep::Action::kFormation);
  EXPECT_EQ(c.formation.shape, swarm::gs::FormationSpec::Shape::kCircle);
  EXPECT_DOUBLE_EQ(c.formation.radius_m, 2.0);
  EXPECT_NEAR(c.formation.heading_rad, 3.14159265358979 / 2, 1e-12);
  EXPECT_TRUE(c.centre_given);
  EXPECT_DOUBLE_EQ(c.formation.centre_m.z, 1.5);
  EXPECT_DOUBLE_EQ(c.lead_s, 3.0);
  EXPECT_FALSE(s.mission[1].centre_given);
  EXPECT_EQ(s.mission[1].formation.offsets_m.size(), 2u);
  EXPECT_EQ(s.mission[2].path.kind, swarm::gs::PathSpec::Kind::kSine);
  EXPECT_EQ(s.mission[2].path.axis, 0);
  EXPECT_TRUE(s.mission[2].governed);
  EXPECT_EQ(s.mission[3].path.waypoints_m.size(), 2u);
  EXPECT_DOUBLE_EQ(s.mission[3].path.speed_m_s, 0.2);
  EXPECT_EQ(std::filesystem::path(s.mission[4].path.file).filename(),
            "path.csv");  // beside the scenario
  EXPECT_TRUE(s.mission[4].allow_partial);
  EXPECT_DOUBLE_EQ(s.mission[5].path.to_m.y, 1.0);
  const std::string file = write_scenario("");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: formation}\n"),
            file + ":4: mission[0].shape: required key missing");
  EXPECT_EQ(
      error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: trajectory, kind: waypoints, "
               "waypoints_m: [1, 2]}\n"),
      file + ":4: mission[0].waypoints_m: give x, y, z for each point (a multiple of 3 numbers)");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: goto}\n"),
            file + ":4: mission[0].position_m: required key missing");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: trajectory, kind: line}\n"),
            file + ":4: mission[0].to_m: required key missing");
}

TEST(Scenario, MistakesNameFileLineAndKey) {
  const std::string file = write_scenario("");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\n  - {id: 1, start_m: [1, 0, 0]}\n"),
            file + ":3: vehicles[1].id: vehicle 1 is already listed on line 2");
  EXPECT_EQ(
      error_of("vehicles:\n  - {id: 1}\n  - {id: 2, start_m: [0.3, 0, 0]}\n"),
      file + ":3: vehicles[1].start_m: 0.30 m from vehicle 1: vehicles start at least 0.5 m apart");
  EXPECT_EQ(error_of("vehicles:\n  - {start_m: [1, 0, 0]}\n"),
            file + ":2: vehicles[0].id: required key missing");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 70000}\n").find(file + ":2: vehicles[0].id:"), 0u);
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1, start_m: [0, 0, -1]}\n"),
            file + ":2: vehicles[0].start_m: z must not be below the ground (0)");
  EXPECT_EQ(error_of("name: x\n"), file + ":1: vehicles: required: a list of vehicles, or grid");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\ngrid: {count: 2}\n"),
            file + ":1: grid: give either vehicles (a list) or grid, not both");
  EXPECT_EQ(error_of("grid: {count: 2, spacing_m: 0.1}\n").find(file + ":1: grid.spacing_m:"), 0u);
  EXPECT_EQ(error_of("grid: {count: 3, first_id: 65534}\n"),
            file + ":1: grid.count: ids would pass 65535");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nspeed: 0\n").find(file + ":3: speed:"), 0u);
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nduration: 5\n"), file + ":3: duration: unknown key");
  EXPECT_EQ(error_of("vehicle: missing.yaml\nvehicles:\n  - {id: 1}\n")
                .find(file + ":1: vehicle: vehicle file"),
            0u);
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: fly}\n")
                .find(file + ":4: mission[0].do: value 'fly'"),
            0u);
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {agents: all}\n"),
            file + ":4: mission[0].do: required key missing");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: land, agents: \"1,4\"}\n"),
            file + ":4: mission[0].agents: vehicle 4 is not in this scenario");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: land, agents: \"1-x\"}\n")
                .find(file + ":4: mission[0].agents:"),
            0u);
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: wait}\n"),
            file + ":4: mission[0].seconds: required key missing");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: takeoff, altitude_m: 0.1}\n"),
            file + ":4: mission[0].altitude_m: 0 (the vehicle's default) or 0.3 to 4 m");
  // A key that only some actions take is unknown on the others.
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\nmission:\n  - {do: arm, seconds: 3}\n"),
            file + ":4: mission[0].seconds: unknown key");
  EXPECT_EQ(error_of("vehicles:\n  - {id: 1}\n  - {id: 2, start_m: [1, 0, 0], controller: "
                     "pid}\nprocesses: one\n")
                .find(file + ":1: processes: one process flies one vehicle file and controller"),
            0u);
}

// processes: N groups vehicles of one vehicle file and controller, in id order; a radio vehicle
// flies alone.
TEST(Scenario, ProcessesGroupVehiclesOfOneFileAndController) {
  const Scenario s = load_scenario(
      write_scenario("processes: 2\nvehicles:\n  - {id: 1}\n  - {id: 2, start_m: [1, 0, 0]}\n"
                     "  - {id: 3, start_m: [2, 0, 0]}\n"
                     "  - {id: 4, start_m: [3, 0, 0], controller: pid}\n"
                     "  - {id: 5, start_m: [4, 0, 0], controller: pid}\n"));
  EXPECT_EQ(s.vehicles_per_process, 2u);
  std::vector<std::vector<std::uint16_t>> groups;
  for (const auto& g : swarm::gs::process_groups(s)) {
    groups.emplace_back();
    for (const auto* v : g) groups.back().push_back(v->id);
  }
  EXPECT_EQ(groups, (std::vector<std::vector<std::uint16_t>>{{1, 2}, {3}, {4, 5}}));
  EXPECT_EQ(swarm::gs::dds_processes(s), 3u);
  const std::string file = write_scenario("");
  EXPECT_EQ(error_of("processes: some\nvehicles:\n  - {id: 1}\n"),
            file +
                ":1: processes: \"some\" is neither per-vehicle, one, nor a number of vehicles "
                "per process");
  EXPECT_EQ(error_of("processes: 0\nvehicles:\n  - {id: 1}\n").find(file + ":1: processes:"), 0u);
}

// A host gives a domain about a hundred participants: a swarm larger than that in processes of one
// vehicle is planned in groups, the fewest vehicles per process that fit.
TEST(Scenario, ALargeSwarmIsGroupedToFitTheParticipantsOfAHost) {
  const Scenario s = load_scenario(write_scenario("grid: {count: 200}\n"));
  EXPECT_EQ(swarm::gs::dds_processes(s), 200u);
  EXPECT_EQ(swarm::gs::vehicles_per_process_within(s, 2, 90), 3u);  // 67 + 2; with 2: 100 + 2
  EXPECT_EQ(swarm::gs::vehicles_per_process_within(s, 2, 300), 1u);
  EXPECT_EQ(swarm::gs::vehicles_per_process_within(s, 90, 90), std::nullopt);
}

TEST(Scenario, DiscoveryServerIsAScenarioKey) {
  const Scenario simple = load_scenario(write_scenario("vehicles:\n  - {id: 1}\n"));
  EXPECT_FALSE(simple.discovery.has_value());  // the launcher's own
  const Scenario server = load_scenario(
      write_scenario("discovery: server\ndiscovery_server: 127.0.0.1:11950,127.0.0.1:11951\n"
                     "vehicles:\n  - {id: 1}\n"));
  ASSERT_TRUE(server.discovery.has_value());
  EXPECT_TRUE(server.discovery->server());
  EXPECT_EQ(server.discovery->servers_text(), "127.0.0.1:11950,127.0.0.1:11951");
  const Scenario default_port =
      load_scenario(write_scenario("discovery: server\nvehicles:\n  - {id: 1}\n"));
  EXPECT_EQ(default_port.discovery->servers_text(), "127.0.0.1:11811");
  const std::string file = write_scenario("");
  EXPECT_EQ(error_of("discovery_server: 127.0.0.1\nvehicles:\n  - {id: 1}\n"),
            file + ":1: discovery_server: a server list needs discovery: server");
  EXPECT_EQ(error_of("discovery: server\ndiscovery_server: 127.0.0.1:0\nvehicles:\n  - {id: 1}\n")
                .find(file + ":1: discovery_server: server \"127.0.0.1:0\""),
            0u);
  EXPECT_EQ(
      error_of("discovery: multicast\nvehicles:\n  - {id: 1}\n").find(file + ":1: discovery:"), 0u);
}

}  // namespace
