// swarm-gs launch with real processes: a scenario flies its mission and exits 0; SIGTERM or the end
// of the duration stops every vehicle process; a launcher killed outright leaves no orphans; a
// vehicle that dies or a mission step that is refused makes the launch fail, naming it.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>

#include "system_test_support.hpp"

extern char** environ;

namespace {

using swarm::test::processes_on_domain;
using swarm::test::run_command;
using swarm::test::test_domain;

const std::string kGs = std::string(SWARM_BIN_DIR) + "/swarm-gs";

bool eventually(double timeout_s, const std::function<bool()>& pred) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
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
    dir_ = std::filesystem::temp_directory_path() / ("launch_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const auto path = dir_ / (name + ".yaml");
    std::ofstream(path) << "vehicle: " << SWARM_SOURCE_DIR << "/configs/vehicles/tricopter-2015.yaml\n"
                        << text;
    return path.string();
  }

  // Starts the launcher in the background; its output goes to a file read by output().
  void start_launcher(int domain, const std::vector<std::string>& extra) {
    domain_ = domain;
    out_path_ = (dir_ / ("launcher-" + std::to_string(domain) + ".out")).string();
    std::vector<std::string> args = {kGs, "--domain", std::to_string(domain), "launch"};
    args.insert(args.end(), extra.begin(), extra.end());
    args.insert(args.end(), {"--log-dir", (dir_ / ("logs-" + std::to_string(domain))).string()});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    ASSERT_EQ(::posix_spawn(&launcher_, kGs.c_str(), &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
  }

  std::string output() const {
    std::ifstream in(out_path_);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

  // Exit status of the launcher (waiting up to timeout_s), -1 if it did not exit normally in time.
  int wait_launcher(double timeout_s) {
    int st = 0;
    const bool ended = eventually(timeout_s, [&] { return ::waitpid(launcher_, &st, WNOHANG) == launcher_; });
    if (!ended) return -1;
    launcher_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

  void TearDown() override {
    if (launcher_ > 0) {
      ::kill(launcher_, SIGKILL);
      ::waitpid(launcher_, nullptr, 0);
    }
    // Whatever a failed test left: never leave vehicles flying into the next test.
    for (pid_t p : processes_on_domain("swarm-agent", domain_)) ::kill(p, SIGKILL);
    // A failure shows what the vehicles said too, not only the launcher.
    if (HasFailure() && domain_ != 0) {
      std::error_code ec;
      for (const auto& f : std::filesystem::directory_iterator(dir_ / ("logs-" + std::to_string(domain_)), ec)) {
        std::ifstream in(f.path());
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (text.size() > 4000) text = "..." + text.substr(text.size() - 4000);
        std::printf("---- %s\n%s\n", f.path().filename().c_str(), text.c_str());
      }
    }
  }

  std::filesystem::path dir_;
  std::string out_path_;
  pid_t launcher_ = -1;
  int domain_ = 0;
};

const char* kIdleThree =
    "vehicles:\n"
    "  - {id: 1, start_m: [0, 0, 0]}\n"
    "  - {id: 2, start_m: [1, 0, 0]}\n"
    "  - {id: 3, start_m: [2, 0, 0]}\n";

TEST_F(Launch, ThreeVehicleScenarioFliesItsMissionAndLeavesNothingBehind) {
  domain_ = test_domain(20);
  const auto r = run_command(kGs + " --domain " + std::to_string(domain_) + " launch " +
                             SWARM_SOURCE_DIR + "/configs/scenarios/three.yaml --speed 4");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("all 3 vehicles discovered"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 2/5 takeoff 1.2 m (1-3): done"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 5/5 disarm (1-3): done"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopping: the mission is complete"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no failures"), std::string::npos) << r.out;
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, SigtermStopsEveryVehicleProcessAndExitsCleanly) {
  const std::string s = scenario("idle", kIdleThree);  // no mission: flies until signalled
  start_launcher(test_domain(21), {s});
  ASSERT_TRUE(eventually(20, [&] { return output().find("all 3 vehicles discovered") != std::string::npos; }))
      << output();
  EXPECT_EQ(processes_on_domain("swarm-agent", domain_).size(), 3u);
  ::kill(launcher_, SIGTERM);
  EXPECT_EQ(wait_launcher(15), 0) << output();
  // The launcher waits for its children: none is left once it has exited.
  EXPECT_EQ(agents_left(domain_), "");
  EXPECT_NE(output().find("stopping: stopped by a signal"), std::string::npos) << output();
  EXPECT_NE(output().find("no failures"), std::string::npos) << output();
}

// Ctrl-C (SIGINT) while the vehicles are still starting: a clean stop, not a vehicle failure.
TEST_F(Launch, CtrlCWhileStartingIsACleanStop) {
  const std::string s = scenario("early", kIdleThree);
  start_launcher(test_domain(27), {s});
  ASSERT_TRUE(eventually(10, [&] { return output().find("started 3 vehicles") != std::string::npos; }))
      << output();
  ::kill(launcher_, SIGINT);
  EXPECT_EQ(wait_launcher(15), 0) << output();
  EXPECT_EQ(agents_left(domain_), "");
  EXPECT_EQ(output().find("did not stop cleanly"), std::string::npos) << output();
}

TEST_F(Launch, ALauncherKilledOutrightLeavesNoOrphans) {
  const std::string s = scenario("orphans", kIdleThree);
  start_launcher(test_domain(22), {s});
  ASSERT_TRUE(eventually(20, [&] { return output().find("all 3 vehicles discovered") != std::string::npos; }))
      << output();
  ::kill(launcher_, SIGKILL);
  ::waitpid(launcher_, nullptr, 0);
  launcher_ = -1;
  // Each child got SIGTERM from the kernel when its parent died, and stops on it.
  EXPECT_TRUE(eventually(5, [&] { return processes_on_domain("swarm-agent", domain_).empty(); }))
      << "left: " << agents_left(domain_);
}

TEST_F(Launch, TheDurationCountsFromDiscoveryOnTheScaledClock) {
  const std::string s = scenario("duration", kIdleThree);
  const auto t0 = std::chrono::steady_clock::now();
  start_launcher(test_domain(23), {s, "--duration", "4", "--speed", "2"});
  EXPECT_EQ(wait_launcher(30), 0) << output();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string out = output();
  EXPECT_NE(out.find("stopping: the duration (4 s) has passed"), std::string::npos) << out;
  // 4 simulated seconds of flight after discovery at 2x: at least 2 s of wall clock.
  const std::size_t at = out.find(" s after discovery);");  // in the summary line
  ASSERT_NE(at, std::string::npos) << out;
  const double flown_s = std::stod(out.substr(out.rfind('(', at) + 1));
  EXPECT_GE(flown_s, 4.0) << out;
  EXPECT_LT(flown_s, 4.5) << out;
  EXPECT_GE(wall_s, 2.0);
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, ADurationThatEndsTheMissionEarlyIsAFailure) {
  const std::string s = scenario("short", std::string(kIdleThree) +
                                              "mission:\n"
                                              "  - {do: wait, seconds: 60}\n");
  start_launcher(test_domain(28), {s, "--duration", "1", "--speed", "2"});
  EXPECT_EQ(wait_launcher(30), 1) << output();
  EXPECT_NE(output().find("the duration ended the mission at step 1/1 wait 60 s"), std::string::npos)
      << output();
}

TEST_F(Launch, AVehicleThatDiesFailsTheLaunchAndIsNamed) {
  const std::string s = scenario("dies", kIdleThree);
  start_launcher(test_domain(24), {s});
  ASSERT_TRUE(eventually(20, [&] { return output().find("all 3 vehicles discovered") != std::string::npos; }))
      << output();
  const pid_t victim = swarm::test::agent_pid(domain_, 2);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGKILL);
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const std::string out = output();
  EXPECT_NE(out.find("vehicle 2 (pid " + std::to_string(victim) + ") killed by signal 9"), std::string::npos)
      << out;
  EXPECT_NE(out.find("stopping: a vehicle process ended"), std::string::npos) << out;
  EXPECT_EQ(out.find("vehicle 1 (pid"), std::string::npos) << out;  // the others stopped cleanly
  EXPECT_NE(out.find("1 failure(s)"), std::string::npos) << out;
  EXPECT_EQ(agents_left(domain_), "");
}

// A hung vehicle (SIGSTOP) is LOST; LOST for 3 s it has failed, and the launch with it.
TEST_F(Launch, AVehicleHungMidMissionFailsTheLaunch) {
  const std::string s = scenario("hung", std::string(kIdleThree) +
                                             "mission:\n"
                                             "  - {do: arm}\n"
                                             "  - {do: wait, seconds: 600}\n");
  start_launcher(test_domain(29), {s});
  ASSERT_TRUE(eventually(20, [&] { return output().find("step 2/2 wait 600 s") != std::string::npos; }))
      << output();
  const pid_t victim = swarm::test::agent_pid(domain_, 3);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGSTOP);
  EXPECT_EQ(wait_launcher(30), 1) << output();
  const std::string out = output();
  EXPECT_NE(out.find("vehicle 3 is LOST"), std::string::npos) << out;
  EXPECT_NE(out.find("vehicle 3 has been LOST for 3 s: hung or gone"), std::string::npos) << out;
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
  ASSERT_TRUE(eventually(40, [&] { return output().find("step 3/3 wait 600 s") != std::string::npos; }))
      << output();
  const pid_t victim = swarm::test::agent_pid(domain_, 3);
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGSTOP);
  EXPECT_EQ(wait_launcher(90), 1) << output();
  EXPECT_EQ(agents_left(domain_), "");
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
    const auto r = run_command(kGs + " --domain " + std::to_string(domain_) + " launch " +
                               SWARM_SOURCE_DIR + "/configs/scenarios/" + file + ".yaml --speed 3");
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("all " + std::to_string(count) + " vehicles discovered"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("stopping: the mission is complete"), std::string::npos) << r.out;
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
  const std::string out = output();
  EXPECT_NE(out.find("mission step 2/2 'takeoff 1 m (1-3)' (line 8) failed: vehicle 3 refused: "
                     "takeoff refused: vehicle is disarmed; arm it first"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("stopping: the mission failed"), std::string::npos) << out;
  EXPECT_EQ(agents_left(domain_), "");
}

TEST_F(Launch, ABadScenarioIsRefusedBeforeAnythingStarts) {
  const std::string s = scenario("bad", "vehicles:\n  - {id: 1}\n  - {id: 2}\n");
  domain_ = test_domain(26);
  const auto r = run_command(kGs + " --domain " + std::to_string(domain_) + " launch " + s);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(s + ":4: vehicles[1].start_m: 0.00 m from vehicle 1"), std::string::npos) << r.out;
  EXPECT_EQ(agents_left(domain_), "");
}

}  // namespace

namespace {

// The plan commands against a launched swarm: a dry run prints the plan and sends nothing, a goto
// is flown, an unsafe formation and a too fast or broken trajectory file are refused with the
// reason (the file's lines named), a vehicle that is not ready stops the start (or, with
// --allow-partial, is left out).
TEST_F(Launch, PlanCommandsFlyOrRefuseWithTheReason) {
  const std::string s = scenario("plans", std::string(kIdleThree) +
                                              "speed: 3\n"
                                              "mission:\n"
                                              "  - {do: arm}\n"
                                              "  - {do: takeoff, agents: \"1,2\", altitude_m: 1.0}\n");
  start_launcher(test_domain(33), {s, "--duration", "600"});
  ASSERT_TRUE(eventually(30, [&] { return output().find("step 2/2 takeoff 1 m (1-2): done") != std::string::npos; }))
      << output();
  const std::string gs = kGs + " --domain " + std::to_string(domain_) + " ";
  const auto dry = run_command(gs + "formation line --spacing 1.0 --heading 90 --dry-run --agents 1,2");
  EXPECT_EQ(dry.status, 0) << dry.out;
  EXPECT_NE(dry.out.find("plan for vehicles 1-2:"), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("minimum separation"), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("duration"), std::string::npos) << dry.out;
  EXPECT_EQ(dry.out.find("started"), std::string::npos) << dry.out;

  const auto go = run_command(gs + "goto 1,0.6,1.3 --agents 2");
  EXPECT_EQ(go.status, 0) << go.out;
  EXPECT_NE(go.out.find("done: every vehicle has flown its path and holds"), std::string::npos) << go.out;

  // Vehicle 3 is still on the ground: it refuses, and nobody starts.
  const auto not_ready = run_command(gs + "trajectory line --to 1.2,0.3,1.0 --agents 1-3");
  EXPECT_EQ(not_ready.status, 1) << not_ready.out;
  EXPECT_NE(not_ready.out.find("not every vehicle is ready: vehicle 3 refused: vehicle is armed, not flying: take off first"),
            std::string::npos)
      << not_ready.out;
  const auto partial = run_command(gs + "trajectory line --to 1.2,0.3,1.0 --allow-partial --agents 1-3");
  EXPECT_EQ(partial.status, 0) << partial.out;
  EXPECT_NE(partial.out.find("left out: vehicle 3 refused"), std::string::npos) << partial.out;
  EXPECT_NE(partial.out.find("started: 2 vehicles"), std::string::npos) << partial.out;

  const auto tight = run_command(gs + "formation line --spacing 0.55 --agents 1-3");
  EXPECT_EQ(tight.status, 1) << tight.out;
  EXPECT_NE(tight.out.find("refused: the formation's slots"), std::string::npos) << tight.out;

  const std::string fast = (dir_ / "fast.csv").string();
  std::ofstream(fast) << "t,x,y,z\n0,0,0,1\n1,0.1,0,1\n2,1.5,0,1\n";
  const auto too_fast = run_command(gs + "trajectory file --file " + fast + " --agents 1");
  EXPECT_EQ(too_fast.status, 1) << too_fast.out;
  EXPECT_NE(too_fast.out.find(fast + ": lines 3-4 (t 1.00-2.00 s): speed 1.40 m/s along x exceeds the limit 0.35 m/s"),
            std::string::npos)
      << too_fast.out;

  const std::string broken = (dir_ / "broken.csv").string();
  std::ofstream(broken) << "t,x,y,z\n0,0,0,1\n1,0.1,zero,1\n";
  const auto bad = run_command(gs + "trajectory file --file " + broken + " --agents 1");
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_NE(bad.out.find(broken + ":3:"), std::string::npos) << bad.out;
  ::kill(launcher_, SIGTERM);
  EXPECT_EQ(wait_launcher(15), 0) << output();
}

}  // namespace
