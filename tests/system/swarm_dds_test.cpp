// The swarm on DDS with real processes: agent processes on loopback, commanded by the real swarm-gs
// binary and watched by a ground-station view (SwarmView) in this test process. Each test uses a
// DDS domain of its own so suites can run side by side.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include "swarm/groundstation/heartbeat.hpp"
#include "swarm/groundstation/swarm_view.hpp"

#include "system_test_support.hpp"

extern char** environ;

namespace {

using namespace swarm;
using clock_type = std::chrono::steady_clock;

using test::CommandResult;
int unique_domain(int slot) { return test::test_domain(slot); }

CommandResult gs(int domain, const std::string& args) {
  return test::run_command(std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " +
                           std::to_string(domain) + " " + args);
}

// A command with --json: each vehicle's answer by its id.
struct Answers {
  int status;
  std::map<int, nlohmann::json> of;
  std::string log;
};
Answers gs_json(int domain, const std::string& args) {
  const test::JsonResult r = test::run_json(std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " +
                                            std::to_string(domain) + " " + args + " --json");
  Answers a{r.status, {}, r.log + r.json.dump(2)};
  if (r.json.is_array()) {
    for (const nlohmann::json& v : r.json) a.of[v["vehicle"].get<int>()] = v;
  }
  return a;
}

class Swarm : public ::testing::Test {
 protected:
  void spawn(int id, double speed) {
    spawn_args({"--id", std::to_string(id), "--speed", std::to_string(speed), "--start",
                std::to_string(id) + ",0,0"});
  }

  void spawn_args(const std::vector<std::string>& extra) {
    const std::string bin = std::string(SWARM_BIN_DIR) + "/swarm-agent";
    std::vector<std::string> args = {bin,           "run", "--domain", std::to_string(domain_),
                                     "--log-level", "warn"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(::posix_spawn(&pid, bin.c_str(), nullptr, nullptr, argv.data(), environ), 0);
    pids_.push_back(pid);
  }

  void start(int domain, int count, double speed) {
    domain_ = domain;
    for (int id = 1; id <= count; ++id) spawn(id, speed);
    participant_ = std::make_unique<idl::Participant>(domain, "system test");
    view_ = std::make_unique<gs::SwarmView>(*participant_);
    // The test is the operator's ground station: its heartbeat keeps armed vehicles flying between
    // the one-shot commands it runs (a swarm without one: failsafe_system_test.cpp).
    heartbeat_ = std::make_unique<gs::HeartbeatPublisher>(*participant_);
    ASSERT_TRUE(wait_for(10, [&] {
      return view_->with_status() == static_cast<std::size_t>(count);
    })) << "not every agent was discovered";
  }

  void TearDown() override {
    for (pid_t p : pids_) ::kill(p, SIGCONT);
    for (pid_t p : pids_) ::kill(p, SIGTERM);
    for (pid_t p : pids_) {
      int st = 0;
      for (int i = 0; i < 100 && ::waitpid(p, &st, WNOHANG) == 0; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (::waitpid(p, &st, WNOHANG) == 0) {
        ::kill(p, SIGKILL);
        ::waitpid(p, &st, 0);
      }
    }
  }

  // Polls the view until pred() holds or timeout_s passes; true if it held.
  bool wait_for(double timeout_s, const std::function<bool()>& pred) {
    return swarm::test::eventually(timeout_s, [&] {
      view_->poll();
      return pred();
    });
  }

  const gs::VehicleView& vehicle(std::uint16_t id) { return view_->vehicles().at(id); }

  int domain_ = 0;
  std::vector<pid_t> pids_;
  std::unique_ptr<idl::Participant> participant_;
  std::unique_ptr<gs::SwarmView> view_;
  std::unique_ptr<gs::HeartbeatPublisher> heartbeat_;
};

bool all_of(const std::map<std::uint16_t, gs::VehicleView>& vehicles,
            const std::function<bool(const gs::VehicleView&)>& f) {
  for (const auto& [id, v] : vehicles) {
    if (!f(v)) return false;
  }
  return !vehicles.empty();
}

TEST_F(Swarm, TakeoffHoldAndLandThreeVehicles) {
  idl::load_qos_profiles();
  start(unique_domain(0), 3, 4.0);
  ASSERT_EQ(gs(domain_, "arm").status, 0);
  Answers takeoff = gs_json(domain_, "takeoff --altitude 1.2");
  ASSERT_EQ(takeoff.status, 0) << takeoff.log;
  ASSERT_EQ(takeoff.of.size(), 3u) << takeoff.log;
  EXPECT_EQ(takeoff.of[3]["result"], "accepted") << takeoff.log;
  EXPECT_EQ(takeoff.of[3]["mode_after"], "takeoff") << takeoff.log;
  // Every vehicle reaches the altitude within 5 cm and completes its takeoff (hold).
  const bool up = wait_for(20, [&] {
    return all_of(view_->vehicles(), [](const gs::VehicleView& v) {
      return v.telemetry && v.telemetry->mode() == msg::MODE_HOLD &&
             std::fabs(v.telemetry->position_m().z() - 1.2f) < 0.05f;
    });
  });
  ASSERT_TRUE(up) << gs(domain_, "status").out;
  // Each holds where it took off.
  for (std::uint16_t id = 1; id <= 3; ++id) {
    EXPECT_NEAR(vehicle(id).telemetry->position_m().x(), id, 0.1);
  }
  EXPECT_EQ(gs(domain_, "hold --agents 1-3").status, 0);
  const CommandResult land = gs(domain_, "land --agents all");
  ASSERT_EQ(land.status, 0) << land.out;
  EXPECT_TRUE(wait_for(30, [&] {
    return all_of(view_->vehicles(), [](const gs::VehicleView& v) {
      return v.telemetry && v.telemetry->mode() == msg::MODE_LANDED;
    });
  })) << gs(domain_, "status").out;
  EXPECT_EQ(gs(domain_, "disarm").status, 0);
}

TEST_F(Swarm, RefusedCommandReturnsItsReason) {
  idl::load_qos_profiles();
  start(unique_domain(1), 2, 2.0);
  Answers r = gs_json(domain_, "takeoff --agents 1,2");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.of[1]["result"], "refused") << r.log;
  // The vehicle's own reason.
  EXPECT_EQ(r.of[1]["reason"], "takeoff refused: vehicle is disarmed; arm it first") << r.log;
  EXPECT_EQ(r.of[1]["mode_after"], "disarmed") << r.log;
  // A vehicle that does not exist does not answer, and is named.
  Answers missing = gs_json(domain_, "arm --agents 2,9 --timeout 3");
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(missing.of[2]["result"], "accepted") << missing.log;
  EXPECT_EQ(missing.of[2]["mode_after"], "armed") << missing.log;
  EXPECT_EQ(missing.of[9]["result"], "no_answer") << missing.log;
  // The round trip from the first send to the answer, within the command's timeout; none without.
  ASSERT_TRUE(missing.of[2]["answer_s"].is_number()) << missing.log;
  EXPECT_GE(missing.of[2]["answer_s"].get<double>(), 0.0) << missing.log;
  EXPECT_LT(missing.of[2]["answer_s"].get<double>(), 3.0) << missing.log;
  EXPECT_TRUE(missing.of[9]["answer_s"].is_null()) << missing.log;
  EXPECT_EQ(gs(domain_, "arm --agents 1-x").status, 2);
}

TEST_F(Swarm, KilledVehicleIsLostWithinOneAndAHalfSecondsOthersFlyOn) {
  idl::load_qos_profiles();
  start(unique_domain(2), 3, 1.0);
  ASSERT_TRUE(wait_for(3, [&] {
    return all_of(view_->vehicles(),
                  [](const gs::VehicleView& v) { return v.state() == gs::VehicleState::kOk; });
  }));
  const auto killed = clock_type::now();
  ::kill(pids_[1], SIGKILL);
  ASSERT_TRUE(wait_for(3, [&] { return vehicle(2).state() == gs::VehicleState::kLost; }));
  const double lost_after = std::chrono::duration<double>(clock_type::now() - killed).count();
  EXPECT_LE(lost_after, 1.5);
  std::printf("vehicle 2 LOST %.3f s after SIGKILL\n", lost_after);
  // The others are still alive and still sending telemetry.
  const auto seen_1 = vehicle(1).last_seen;
  wait_for(0.5, [] { return false; });
  EXPECT_EQ(vehicle(1).state(), gs::VehicleState::kOk);
  EXPECT_EQ(vehicle(3).state(), gs::VehicleState::kOk);
  EXPECT_GT(vehicle(1).last_seen, seen_1);
}

TEST_F(Swarm, StoppedVehicleIsLostAndReturnsAfterSigcont) {
  idl::load_qos_profiles();
  start(unique_domain(3), 2, 1.0);
  ASSERT_TRUE(wait_for(3, [&] { return vehicle(1).state() == gs::VehicleState::kOk; }));
  const auto stopped = clock_type::now();
  ::kill(pids_[0], SIGSTOP);
  ASSERT_TRUE(wait_for(3, [&] { return vehicle(1).state() == gs::VehicleState::kLost; }));
  const double lost_after = std::chrono::duration<double>(clock_type::now() - stopped).count();
  EXPECT_LE(lost_after, 1.5);
  std::printf("vehicle 1 LOST %.3f s after SIGSTOP\n", lost_after);
  EXPECT_EQ(vehicle(2).state(), gs::VehicleState::kOk);
  ::kill(pids_[0], SIGCONT);
  EXPECT_TRUE(wait_for(3, [&] { return vehicle(1).state() == gs::VehicleState::kOk; }));
}

TEST_F(Swarm, WatchShowsAVehicleGoingLost) {
  idl::load_qos_profiles();
  start(unique_domain(6), 2, 1.0);
  const std::string cmd = std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " +
                          std::to_string(domain_) + " watch --duration 4 --refresh 0.5 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pids_[1], SIGKILL);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  EXPECT_EQ(::pclose(p), 0);
  // Several frames, and the last one (printed at the end) has vehicle 2 LOST, vehicle 1 OK.
  std::size_t frames = 0;
  for (std::size_t at = out.find("swarm on domain"); at != std::string::npos;
       at = out.find("swarm on domain", at + 1)) {
    ++frames;
  }
  EXPECT_GE(frames, 6u) << out;
  const std::string last = out.substr(out.rfind("   id mode"));
  EXPECT_NE(last.find("    1 disarmed        OK"), std::string::npos) << out;
  EXPECT_NE(last.find("    2 disarmed        LOST"), std::string::npos) << out;
  EXPECT_NE(out.find("    2 disarmed        OK"), std::string::npos) << "never seen alive:\n"
                                                                     << out;
}

TEST_F(Swarm, ManyVehiclesShareOneProcess) {
  idl::load_qos_profiles();
  domain_ = unique_domain(7);
  spawn_args({"--ids", "1-20"});
  participant_ = std::make_unique<idl::Participant>(domain_, "system test");
  view_ = std::make_unique<gs::SwarmView>(*participant_);
  ASSERT_TRUE(wait_for(10, [&] { return view_->with_status() == 20; }));
  ASSERT_TRUE(wait_for(3, [&] { return vehicle(6).telemetry.has_value(); }));
  Answers arm = gs_json(domain_, "arm --agents 1-20");
  EXPECT_EQ(arm.status, 0) << arm.log;
  EXPECT_EQ(arm.of.size(), 20u) << arm.log;
  EXPECT_EQ(arm.of[20]["result"], "accepted") << arm.log;
  // On a grid from the start position, 1 m apart.
  EXPECT_NEAR(vehicle(6).telemetry->position_m().x(), 0.0, 0.05);
  EXPECT_NEAR(vehicle(6).telemetry->position_m().y(), 1.0, 0.05);
  // One control loop, one liveliness: stopping the process loses all twenty.
  ::kill(pids_[0], SIGSTOP);
  EXPECT_TRUE(wait_for(3, [&] {
    return all_of(view_->vehicles(),
                  [](const gs::VehicleView& v) { return v.state() == gs::VehicleState::kLost; });
  }));
}

// Keyed topics hold every vehicle: Fast DDS's default resource limits stop at 10 instances.
TEST_F(Swarm, TwelveVehiclesAreAllSeen) {
  idl::load_qos_profiles();
  start(unique_domain(5), 12, 1.0);  // start() asserts that all twelve report their status
  EXPECT_TRUE(wait_for(3, [&] {
    return view_->vehicles().size() == 12 &&
           all_of(view_->vehicles(),
                  [](const gs::VehicleView& v) { return v.telemetry.has_value(); });
  }));
}

TEST_F(Swarm, SecondVehicleWithAnIdInUseRefusesToFly) {
  idl::load_qos_profiles();
  start(unique_domain(4), 1, 1.0);
  wait_for(1.0, [] { return false; });  // the first one has flown a while
  spawn(1, 1.0);                        // same id, second process
  EXPECT_TRUE(wait_for(5, [&] { return vehicle(1).state() == gs::VehicleState::kConflict; }));
  EXPECT_TRUE(wait_for(5, [&] {
    return vehicle(1).status && (vehicle(1).status->health() & msg::kHealthDuplicateId);
  })) << "the newcomer never flagged the duplicate";
  const test::JsonResult status =
      test::run_json(std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " + std::to_string(domain_) +
                     " status --json");
  ASSERT_TRUE(status.json.is_array()) << status.log;
  ASSERT_EQ(status.json.size(), 1u) << status.json.dump(2);
  EXPECT_EQ(status.json[0]["state"], "CONFLICT") << status.json.dump(2);
}

// "all" is the swarm, not whoever was heard in the first two seconds: a command given while eight
// vehicle processes are still starting waits until discovery has settled and reaches all eight.
TEST_F(Swarm, AllMeansEveryVehicleOnceDiscoveryHasSettled) {
  idl::load_qos_profiles();
  domain_ = unique_domain(8);
  for (int id = 1; id <= 8; ++id) spawn(id, 1.0);
  Answers arm = gs_json(domain_, "arm --agents all --expect 8 --wait 60");
  EXPECT_EQ(arm.status, 0) << arm.log;
  ASSERT_EQ(arm.of.size(), 8u) << arm.log;
  for (const auto& [id, answer] : arm.of) EXPECT_EQ(answer["result"], "accepted") << arm.log;
  // --expect: fewer heard is a failure, and no one is commanded.
  const test::JsonResult takeoff =
      test::run_json(std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " + std::to_string(domain_) +
                     " takeoff --agents all --expect 9 --wait 5 --json");
  EXPECT_EQ(takeoff.status, 1) << takeoff.log;
  EXPECT_EQ(takeoff.json["error"]["kind"], "too_few_vehicles") << takeoff.json;
  EXPECT_EQ(takeoff.json["error"]["heard"].size(), 8u) << takeoff.json;
  EXPECT_EQ(takeoff.json["error"]["expected"], 9) << takeoff.json;
}

}  // namespace
