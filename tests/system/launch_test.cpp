// swarm-gs launch with real processes: a scenario flies its mission and exits 0; SIGTERM or the end
// of the duration stops every vehicle process; a launcher killed outright leaves no orphans; a
// vehicle that dies or a mission step that is refused makes the launch fail, naming it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>
#include <optional>

#include "child.hpp"
#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using nlohmann::json;
using swarm::test::eventually;
using swarm::test::processes_on_domain;
using swarm::test::run_command;
using swarm::test::run_json;
using swarm::test::test_domain;

const std::string kGs = std::string(SWARM_BIN_DIR) + "/swarm-gs";

// The failures of a launch's report of this kind, "" if there are none.
std::vector<json> failures_of(const json& report, const std::string& kind) {
  std::vector<json> out;
  for (const json& f : report.value("failures", json::array())) {
    if (f.value("kind", "") == kind) out.push_back(f);
  }
  return out;
}

// Every step of the report done, in order, each ended after it started.
void expect_every_step_done(const json& report) {
  double last_end = -1;
  for (const json& step : report.at("steps")) {
    EXPECT_EQ(step.value("outcome", ""), "done") << step.dump();
    ASSERT_TRUE(step.at("started_s").is_number() && step.at("ended_s").is_number()) << step.dump();
    EXPECT_GE(step.at("started_s").get<double>(), last_end) << step.dump();
    EXPECT_GE(step.at("ended_s").get<double>(), step.at("started_s").get<double>()) << step.dump();
    last_end = step.at("ended_s").get<double>();
  }
}

std::string agents_left(int domain) {
  std::string out;
  for (pid_t p : processes_on_domain("swarm-agent", domain)) out += std::to_string(p) + " ";
  return out;
}

class Launch : public ::testing::Test {
 protected:
  // A scenario file of this test's own: line 1 names the shipped vehicle file, `text` follows.
  std::string scenario(const std::string& name, const std::string& text) {
    if (!scratch_) {
      scratch_.emplace("launch_test");
      dir_ = scratch_->path();
    }
    const auto path = dir_ / (name + ".yaml");
    std::ofstream(path) << "vehicle: " << SWARM_SOURCE_DIR
                        << "/configs/vehicles/tricopter-2015.yaml\n"
                        << text;
    return path.string();
  }

  // Starts the launcher in the background; its log goes to a file read by output(), its --json
  // report to one read by report(), its --progress to one read by events().
  void start_launcher(int domain, const std::vector<std::string>& extra) {
    domain_ = domain;
    out_path_ = (dir_ / ("launcher-" + std::to_string(domain) + ".out")).string();
    json_path_ = (dir_ / ("launcher-" + std::to_string(domain) + ".json")).string();
    progress_path_ = (dir_ / ("launcher-" + std::to_string(domain) + ".progress")).string();
    std::vector<std::string> args = {kGs,      "--domain",   std::to_string(domain), "launch",
                                     "--json", "--progress", progress_path_};
    args.insert(args.end(), extra.begin(), extra.end());
    args.insert(args.end(), {"--log-dir", (dir_ / ("logs-" + std::to_string(domain))).string()});
    launcher_.emplace(args, json_path_, out_path_);
    ASSERT_TRUE(launcher_->started());
  }

  std::string output() const { return swarm::test::read_file(out_path_); }
  // The launch's progress so far: one event per line.
  std::vector<json> events() const { return swarm::test::read_json_lines(progress_path_); }
  // Whether the progress has an event of this kind that `pred` accepts.
  bool has_event(
      const std::string& kind,
      const std::function<bool(const json&)>& pred = [](const json&) { return true; }) const {
    for (const json& e : events()) {
      if (e.value("event", "") == kind && pred(e)) return true;
    }
    return false;
  }
  // Waits for the mission's step `number` to have `outcome` ("running", "done").
  bool wait_for_step(double timeout_s, int number, const std::string& outcome,
                     const std::string& text) {
    return eventually(timeout_s, [&] {
      return has_event("step", [&](const json& e) {
        return e["step"] == number && e["outcome"] == outcome && e["text"] == text;
      });
    });
  }
  bool wait_for_discovery(double timeout_s) {
    return eventually(timeout_s, [&] { return has_event("discovered"); });
  }
  std::string progress_text() const { return swarm::test::read_file(progress_path_); }
  // The launcher's report once it has exited (null if it printed none).
  json report() const {
    json j = json::parse(swarm::test::read_file(json_path_), nullptr, false);
    return j.is_discarded() ? json() : j;
  }

  // Exit status of the launcher (waiting up to timeout_s), 128 + signal if one ended it, -1 if it
  // is still running.
  int wait_launcher(double timeout_s) { return launcher_->wait(timeout_s); }

  void signal_launcher(int signal) { ::kill(launcher_->pid(), signal); }
  void kill_launcher() {
    signal_launcher(SIGKILL);
    ::waitpid(launcher_->pid(), nullptr, 0);
    launcher_->forget();
  }

  void TearDown() override {
    // Killed outright rather than stopped: a failed test does not wait for a graceful end, and its
    // vehicles get SIGTERM from the kernel as their parent dies.
    if (launcher_ && launcher_->pid() > 0) kill_launcher();
    // Whatever a failed test left: never leave vehicles flying into the next test.
    for (pid_t p : processes_on_domain("swarm-agent", domain_)) ::kill(p, SIGKILL);
    // A failure shows what the vehicles said too, not only the launcher.
    if (HasFailure() && domain_ != 0) {
      std::error_code ec;
      for (const auto& f :
           std::filesystem::directory_iterator(dir_ / ("logs-" + std::to_string(domain_)), ec)) {
        std::ifstream in(f.path());
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (text.size() > 4000) text = "..." + text.substr(text.size() - 4000);
        std::printf("---- %s\n%s\n", f.path().filename().c_str(), text.c_str());
      }
    }
  }

  std::optional<swarm::test::ScratchDir> scratch_;
  std::filesystem::path dir_;
  std::string out_path_;
  std::string json_path_;
  std::string progress_path_;
  // Its stdout (the --json report) in json_path_, its log in out_path_.
  std::optional<swarm::test::Child> launcher_;
  int domain_ = 0;
};

const char* kIdleThree =
    "vehicles:\n"
    "  - {id: 1, start_m: [0, 0, 0]}\n"
    "  - {id: 2, start_m: [1, 0, 0]}\n"
    "  - {id: 3, start_m: [2, 0, 0]}\n";

TEST_F(Launch, ThreeVehicleScenarioFliesItsMissionAndLeavesNothingBehind) {
  domain_ = test_domain(20);
  const auto r = run_json(kGs + " --domain " + std::to_string(domain_) + " launch --json " +
                          SWARM_SOURCE_DIR + "/configs/scenarios/three.yaml --speed 4");
  EXPECT_EQ(r.status, 0) << r.log;
  ASSERT_TRUE(r.json.is_object()) << r.log;
  EXPECT_EQ(r.json["vehicles"], json({1, 2, 3}));
  EXPECT_EQ(r.json["processes"], 3);
  EXPECT_TRUE(r.json["discovered_s"].is_number()) << r.json.dump(2);
  ASSERT_EQ(r.json["steps"].size(), 5u) << r.json.dump(2);
  EXPECT_EQ(r.json["steps"][1]["text"], "takeoff 1.2 m (1-3)");
  expect_every_step_done(r.json);
  EXPECT_EQ(r.json["end"], "mission_complete");
  EXPECT_EQ(r.json["failures"], json::array()) << r.json.dump(2);
  EXPECT_EQ(r.json["landing"]["outcome"], "none_flying");
  EXPECT_EQ(r.json["exit_code"], 0);
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, SigtermStopsEveryVehicleProcessAndExitsCleanly) {
  const std::string s = scenario("idle", kIdleThree);  // no mission: flies until signalled
  start_launcher(test_domain(21), {s});
  ASSERT_TRUE(wait_for_discovery(20)) << output();
  EXPECT_TRUE(has_event("discovered", [](const json& e) {
    return e["vehicles"] == json({1, 2, 3});
  })) << progress_text();
  EXPECT_EQ(processes_on_domain("swarm-agent", domain_).size(), 3u);
  signal_launcher(SIGTERM);
  EXPECT_EQ(wait_launcher(15), 0) << output();
  // The launcher waits for its children: none is left once it has exited.
  EXPECT_EQ(agents_left(domain_), "");
  EXPECT_EQ(report()["end"], "signal")
      << output() << "stdout: " << swarm::test::read_file(json_path_);
  EXPECT_EQ(report()["failures"], json::array()) << output();
  // The progress ends as the report does: stopping on the signal, then the end, exit 0.
  const std::vector<json> e = events();
  ASSERT_GE(e.size(), 4u) << progress_text();
  EXPECT_EQ(e.front()["event"], "started") << progress_text();
  EXPECT_EQ(e.front()["processes"], 3) << progress_text();
  EXPECT_EQ(e[e.size() - 2]["event"], "stopping") << progress_text();
  EXPECT_EQ(e[e.size() - 2]["end"], "signal") << progress_text();
  EXPECT_EQ(e.back()["event"], "end") << progress_text();
  EXPECT_EQ(e.back()["exit_code"], 0) << progress_text();
  for (std::size_t i = 1; i < e.size(); ++i)
    EXPECT_GE(e[i]["wall_s"].get<double>(), e[i - 1]["wall_s"].get<double>()) << progress_text();
}

// Ctrl-C (SIGINT) while the vehicles are still starting: a clean stop, not a vehicle failure.
TEST_F(Launch, CtrlCWhileStartingIsACleanStop) {
  const std::string s = scenario("early", kIdleThree);
  start_launcher(test_domain(27), {s});
  ASSERT_TRUE(eventually(10,
                         [&] {
                           return has_event("started", [](const json& e) {
                             return e["vehicles"] == json({1, 2, 3});
                           });
                         }))
      << output() << progress_text();
  signal_launcher(SIGINT);
  EXPECT_EQ(wait_launcher(15), 0) << output();
  EXPECT_EQ(agents_left(domain_), "");
  EXPECT_EQ(report()["end"], "signal")
      << output() << "stdout: " << swarm::test::read_file(json_path_);
  EXPECT_EQ(report()["failures"], json::array()) << output();
}

TEST_F(Launch, ALauncherKilledOutrightLeavesNoOrphans) {
  const std::string s = scenario("orphans", kIdleThree);
  start_launcher(test_domain(22), {s});
  ASSERT_TRUE(wait_for_discovery(20)) << output();
  kill_launcher();
  // Each child got SIGTERM from the kernel when its parent died, and stops on it.
  EXPECT_TRUE(eventually(5, [&] { return processes_on_domain("swarm-agent", domain_).empty(); }))
      << "left: " << agents_left(domain_);
}

TEST_F(Launch, TheDurationCountsFromDiscoveryOnTheScaledClock) {
  const std::string s = scenario("duration", kIdleThree);
  const auto t0 = std::chrono::steady_clock::now();
  start_launcher(test_domain(23), {s, "--duration", "4", "--speed", "2"});
  EXPECT_EQ(wait_launcher(30), 0) << output();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const json r = report();
  EXPECT_EQ(r["end"], "duration") << output();
  // 4 simulated seconds of flight after discovery at 2x: at least 2 s of wall clock.
  ASSERT_TRUE(r["flown_s"].is_number()) << output();
  EXPECT_GE(r["flown_s"].get<double>(), 4.0) << r.dump(2);
  EXPECT_LT(r["flown_s"].get<double>(), 4.5) << r.dump(2);
  EXPECT_EQ(r["speed"], 2.0);
  EXPECT_GE(wall_s, 2.0);
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, ADurationThatEndsTheMissionEarlyIsAFailure) {
  const std::string s = scenario("short", std::string(kIdleThree) +
                                              "mission:\n"
                                              "  - {do: wait, seconds: 60}\n");
  start_launcher(test_domain(28), {s, "--duration", "1", "--speed", "2"});
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const json r = report();
  EXPECT_EQ(r["end"], "duration") << output();
  ASSERT_EQ(failures_of(r, "duration_ended").size(), 1u) << r.dump(2);
  EXPECT_EQ(r["steps"][0]["outcome"], "running") << r.dump(2);
}

TEST_F(Launch, AVehicleThatDiesFailsTheLaunchAndIsNamed) {
  const std::string s = scenario("dies", kIdleThree);
  start_launcher(test_domain(24), {s});
  ASSERT_TRUE(wait_for_discovery(20)) << output();
  const pid_t victim = swarm::test::agent_pid(domain_, 2);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGKILL);
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const json r = report();
  EXPECT_EQ(r["end"], "process_ended") << output();
  // One failure, the victim's; the others stopped cleanly.
  ASSERT_EQ(r["failures"].size(), 1u) << r.dump(2);
  EXPECT_EQ(r["failures"][0]["kind"], "process_ended");
  EXPECT_EQ(r["failures"][0]["vehicles"], json({2}));
  EXPECT_NE(r["failures"][0]["reason"].get<std::string>().find("pid " + std::to_string(victim)),
            std::string::npos);
  EXPECT_EQ(agents_left(domain_), "");
}

// A hung vehicle (SIGSTOP) is LOST; LOST for 3 s it has failed, and the launch with it.
TEST_F(Launch, AVehicleHungMidMissionFailsTheLaunch) {
  const std::string s = scenario("hung", std::string(kIdleThree) +
                                             "mission:\n"
                                             "  - {do: arm}\n"
                                             "  - {do: wait, seconds: 600}\n");
  start_launcher(test_domain(29), {s});
  ASSERT_TRUE(wait_for_step(20, 2, "running", "wait 600 s")) << output() << progress_text();
  const pid_t victim = swarm::test::agent_pid(domain_, 3);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGSTOP);
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const json r = report();
  EXPECT_EQ(r["end"], "vehicle_failed") << output();
  ASSERT_EQ(failures_of(r, "lost").size(), 1u) << r.dump(2);
  EXPECT_EQ(failures_of(r, "lost")[0]["vehicles"], json({3}));
  // The progress said so as it happened.
  EXPECT_TRUE(has_event("failure", [](const json& e) {
    return e["kind"] == "lost" && e["vehicles"] == json({3});
  })) << progress_text();
  EXPECT_EQ(agents_left(domain_), "");  // the stopped one too: the launcher continues it to stop it
}

// A launch that fails with vehicles in the air lands them before it stops their processes (a process
// stopped in the air drops its vehicle): here one vehicle hangs mid-mission, and the recording shows
// the other two on the ground when the launch ends.
TEST_F(Launch, AFailedLaunchLandsTheVehiclesStillFlying) {
  const std::string s = scenario("land-on-failure", std::string(kIdleThree) +
                                                        "mission:\n"
                                                        "  - {do: arm}\n"
                                                        "  - {do: takeoff, altitude_m: 1.0}\n"
                                                        "  - {do: wait, seconds: 600}\n");
  const std::string file = (dir_ / "land-on-failure.mcap").string();
  std::filesystem::remove(file);
  start_launcher(test_domain(34), {s, "--speed", "4", "--record", file});
  ASSERT_TRUE(wait_for_step(40, 3, "running", "wait 600 s")) << output() << progress_text();
  const pid_t victim = swarm::test::agent_pid(domain_, 3);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGSTOP);
  EXPECT_EQ(wait_launcher(90), 1) << output();
  EXPECT_EQ(agents_left(domain_), "");
  const json r = report();
  EXPECT_EQ(r["landing"]["outcome"], "landed") << r.dump(2);
  EXPECT_EQ(r["landing"]["flying"], json({1, 2})) << r.dump(2);
  EXPECT_EQ(r["landing"]["still_flying"], json::array()) << r.dump(2);
  EXPECT_TRUE(has_event("landing", [](const json& e) {
    return e["outcome"] == "landed" && e["flying"] == json({1, 2});
  })) << progress_text();
  const std::string csv = (dir_ / "land-on-failure-csv").string();
  ASSERT_EQ(run_command(kGs + " export " + file + " --csv " + csv).status, 0);
  for (int id : {1, 2}) {
    std::ifstream in(csv + "/telemetry_" + std::to_string(id) + ".csv");
    std::string header, line, last;
    std::getline(in, header);
    double top = 0;
    std::size_t z_column = 0, mode_column = 0, k = 0;
    for (std::stringstream h(header); std::getline(h, line, ','); ++k) {
      if (line == "position_z_m") z_column = k;
      if (line == "mode") mode_column = k;
    }
    while (std::getline(in, line)) {
      last = line;
      std::stringstream row(line);
      std::string cell;
      for (std::size_t c = 0; std::getline(row, cell, ','); ++c) {
        if (c == z_column) top = std::max(top, std::stod(cell));
      }
    }
    std::vector<std::string> cells;
    std::stringstream row(last);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    ASSERT_GT(cells.size(), std::max(z_column, mode_column)) << last;
    EXPECT_GT(top, 0.9) << "vehicle " << id << " never flew";
    EXPECT_EQ(cells[mode_column], "landed") << "vehicle " << id;
    EXPECT_LT(std::stod(cells[z_column]), 0.15) << "vehicle " << id;
  }
}

TEST_F(Launch, ShippedFiveTenAndFormationScenariosFly) {
  for (const auto& [file, slot, count] :
       {std::tuple{"five", 30, 5}, std::tuple{"ten", 31, 10}, std::tuple{"formations", 32, 6}}) {
    domain_ = test_domain(slot);
    const auto r = run_json(kGs + " --domain " + std::to_string(domain_) + " launch --json " +
                            SWARM_SOURCE_DIR + "/configs/scenarios/" + file + ".yaml --speed 3");
    EXPECT_EQ(r.status, 0) << r.log;
    ASSERT_TRUE(r.json.is_object()) << r.log;
    EXPECT_EQ(r.json["vehicles"].size(), static_cast<std::size_t>(count)) << file;
    EXPECT_TRUE(r.json["discovered_s"].is_number()) << file;
    EXPECT_EQ(r.json["end"], "mission_complete") << r.log;
    expect_every_step_done(r.json);
    EXPECT_EQ(agents_left(domain_), "");
  }
}

TEST_F(Launch, ARefusedMissionStepFailsWithTheVehiclesReason) {
  const std::string s = scenario("refused", std::string(kIdleThree) +
                                                "mission:\n"
                                                "  - {do: arm, agents: \"1,2\"}\n"
                                                "  - {do: takeoff, altitude_m: 1.0}\n");
  start_launcher(test_domain(25), {s, "--speed", "4"});
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const json r = report();
  EXPECT_EQ(r["end"], "mission_failed") << output();
  ASSERT_EQ(r["steps"].size(), 2u) << r.dump(2);
  EXPECT_EQ(r["steps"][0]["outcome"], "done");
  const json& step = r["steps"][1];
  EXPECT_EQ(step["outcome"], "failed");
  EXPECT_EQ(step["line"], 8);
  ASSERT_EQ(step["problems"].size(), 1u) << step.dump(2);
  EXPECT_EQ(step["problems"][0]["vehicle"], 3);
  EXPECT_EQ(step["problems"][0]["problem"], "refused");
  // The vehicle's own reason, as it gave it.
  EXPECT_EQ(step["problems"][0]["reason"], "takeoff refused: vehicle is disarmed; arm it first");
  ASSERT_EQ(failures_of(r, "mission").size(), 1u) << r.dump(2);
  EXPECT_EQ(failures_of(r, "mission")[0]["vehicles"], json({3}));
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, ABadScenarioIsRefusedBeforeAnythingStarts) {
  const std::string s = scenario("bad", "vehicles:\n  - {id: 1}\n  - {id: 2}\n");
  domain_ = test_domain(26);
  const auto r = run_json(kGs + " --domain " + std::to_string(domain_) + " launch --json " + s);
  EXPECT_EQ(r.status, 2) << r.log;
  ASSERT_EQ(failures_of(r.json, "setup").size(), 1u) << r.log;
  // The error names the file, the line and the key.
  const std::string reason = failures_of(r.json, "setup")[0]["reason"];
  EXPECT_EQ(reason.rfind(s + ":4: vehicles[1].start_m: 0.00 m from vehicle 1", 0), 0u) << reason;
  EXPECT_EQ(r.json["end"], "not_started");
  EXPECT_EQ(agents_left(domain_), "");
}

}  // namespace

namespace {

// The plan commands against a launched swarm: a dry run prints the plan and sends nothing, a goto
// is flown, an unsafe formation and a too fast or broken trajectory file are refused with the
// reason (the file's lines named), a vehicle that is not ready stops the start (or, with
// --allow-partial, is left out).
TEST_F(Launch, PlanCommandsFlyOrRefuseWithTheReason) {
  const std::string s =
      scenario("plans", std::string(kIdleThree) +
                            "speed: 3\n"
                            "mission:\n"
                            "  - {do: arm}\n"
                            "  - {do: takeoff, agents: \"1,2\", altitude_m: 1.0}\n");
  start_launcher(test_domain(33), {s, "--duration", "600"});
  ASSERT_TRUE(wait_for_step(30, 2, "done", "takeoff 1 m (1-2)")) << output() << progress_text();
  const std::string gs = kGs + " --domain " + std::to_string(domain_) + " ";
  // Each command's --json: its targets, its plan, what became of it and why.
  const auto dry =
      run_json(gs + "formation line --spacing 1.0 --heading 90 --dry-run --agents 1,2 --json");
  EXPECT_EQ(dry.status, 0) << dry.log;
  ASSERT_TRUE(dry.json.is_object()) << dry.log;
  EXPECT_EQ(dry.json["command"], "formation");
  EXPECT_EQ(dry.json["outcome"], "planned") << dry.json.dump(2);
  EXPECT_EQ(dry.json["targets"], json({1, 2}));
  const json& plan = dry.json["plan"];
  ASSERT_EQ(plan["vehicles"].size(), 2u) << plan.dump(2);
  // Two slots 1 m apart: the vehicles end 1 m apart, and never come closer than the plan keeps.
  const json& a = plan["vehicles"][0]["to_m"];
  const json& b = plan["vehicles"][1]["to_m"];
  EXPECT_NEAR(
      std::hypot(a[0].get<double>() - b[0].get<double>(), a[1].get<double>() - b[1].get<double>()),
      1.0, 1e-6)
      << plan.dump(2);
  EXPECT_GE(plan["min_separation_m"].get<double>(), plan["required_separation_m"].get<double>())
      << plan.dump(2);
  EXPECT_GT(plan["duration_s"].get<double>(), 0) << plan.dump(2);
  EXPECT_EQ(dry.json["flying"], json::array()) << "a dry run sends nothing";

  const auto go = run_json(gs + "goto 1,0.6,1.3 --agents 2 --json");
  EXPECT_EQ(go.status, 0) << go.log;
  EXPECT_EQ(go.json["outcome"], "done") << go.json.dump(2);
  EXPECT_EQ(go.json["flying"], json({2})) << go.json.dump(2);
  EXPECT_EQ(go.json["unfinished"], json::array()) << go.json.dump(2);
  ASSERT_EQ(go.json["plan"]["vehicles"].size(), 1u) << go.json.dump(2);
  const json& to = go.json["plan"]["vehicles"][0]["to_m"];
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(to[axis].get<double>(), (std::array<double, 3>{1.0, 0.6, 1.3})[axis], 1e-6)
        << go.json.dump(2);
  }

  // Vehicle 3 is still on the ground: it refuses, and nobody starts.
  const auto not_ready = run_json(gs + "trajectory line --to 1.2,0.3,1.0 --agents 1-3 --json");
  EXPECT_EQ(not_ready.status, 1) << not_ready.log;
  EXPECT_EQ(not_ready.json["outcome"], "not_started") << not_ready.json.dump(2);
  EXPECT_EQ(not_ready.json["flying"], json::array()) << not_ready.json.dump(2);
  const json& why = not_ready.json["error"];
  EXPECT_EQ(why["kind"], "not_ready") << why.dump(2);
  ASSERT_EQ(why["problems"].size(), 1u) << why.dump(2);
  EXPECT_EQ(why["problems"][0]["vehicle"], 3) << why.dump(2);
  EXPECT_EQ(why["problems"][0]["problem"], "refused") << why.dump(2);
  EXPECT_NE(why["problems"][0]["reason"], "") << why.dump(2);  // the vehicle's own
  const auto partial =
      run_json(gs + "trajectory line --to 1.2,0.3,1.0 --allow-partial --agents 1-3 --json");
  EXPECT_EQ(partial.status, 0) << partial.log;
  EXPECT_EQ(partial.json["outcome"], "done") << partial.json.dump(2);
  EXPECT_EQ(partial.json["flying"], json({1, 2})) << partial.json.dump(2);
  ASSERT_EQ(partial.json["left_out"].size(), 1u) << partial.json.dump(2);
  EXPECT_EQ(partial.json["left_out"][0]["vehicle"], 3) << partial.json.dump(2);
  EXPECT_EQ(partial.json["left_out"][0]["problem"], "refused") << partial.json.dump(2);

  // Slots 0.55 m apart are closer than the separation and its margin (0.5 + 0.15 m).
  const auto tight = run_json(gs + "formation line --spacing 0.55 --agents 1-3 --json");
  EXPECT_EQ(tight.status, 1) << tight.log;
  EXPECT_EQ(tight.json["outcome"], "refused") << tight.json.dump(2);
  EXPECT_EQ(tight.json["error"]["kind"], "unsafe") << tight.json.dump(2);
  EXPECT_NEAR(tight.json["error"]["distance_m"].get<double>(), 0.55, 1e-9) << tight.json.dump(2);
  EXPECT_NEAR(tight.json["error"]["required_m"].get<double>(), 0.65, 1e-9) << tight.json.dump(2);
  EXPECT_TRUE(tight.json["plan"].is_null()) << tight.json.dump(2);

  const std::string fast = (dir_ / "fast.csv").string();
  std::ofstream(fast) << "t,x,y,z\n0,0,0,1\n1,0.1,0,1\n2,1.5,0,1\n";
  const auto too_fast = run_json(gs + "trajectory file --file " + fast + " --agents 1 --json");
  EXPECT_EQ(too_fast.status, 1) << too_fast.log;
  const json& limit = too_fast.json["error"];
  EXPECT_EQ(limit["kind"], "limits") << too_fast.json.dump(2);
  EXPECT_EQ(limit["file"], fast) << too_fast.json.dump(2);
  // Lines 3-4 (t 1-2 s) of the file: 1.4 m/s along x, the vehicle allows 0.35 m/s.
  EXPECT_EQ(limit["limit"]["kind"], "speed") << limit.dump(2);
  EXPECT_EQ(limit["limit"]["axis"], "x") << limit.dump(2);
  EXPECT_EQ(limit["limit"]["lines"], json({3, 4})) << limit.dump(2);
  EXPECT_NEAR(limit["limit"]["value"].get<double>(), 1.4, 1e-9) << limit.dump(2);
  EXPECT_NEAR(limit["limit"]["limit"].get<double>(), 0.35, 1e-6) << limit.dump(2);

  const std::string broken = (dir_ / "broken.csv").string();
  std::ofstream(broken) << "t,x,y,z\n0,0,0,1\n1,0.1,zero,1\n";
  const auto bad = run_json(gs + "trajectory file --file " + broken + " --agents 1 --json");
  EXPECT_EQ(bad.status, 2) << bad.log;
  EXPECT_EQ(bad.json["error"]["kind"], "bad_file") << bad.json.dump(2);
  EXPECT_EQ(bad.json["error"]["file"], broken) << bad.json.dump(2);
  EXPECT_EQ(bad.json["error"]["line"], 3) << bad.json.dump(2);
  signal_launcher(SIGTERM);
  EXPECT_EQ(wait_launcher(15), 0) << output();
}

}  // namespace
