// The vehicles' control loop says when it could not keep time: a process stopped for half a second
// (SIGSTOP, as an overloaded machine would) counts the turn it came back late and the half second
// it lost, and each says how many turns it ran in how long. Other tests load the machine as this
// one runs, so the process left alone is the measure of what that load alone costs.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

std::unique_ptr<swarm::test::Child> fleet(const swarm::test::ScratchDir& dir,
                                          const std::string& name, const std::string& server) {
  // A client of a server nobody runs: it meets no one, and no one meets it.
  return std::make_unique<swarm::test::Child>(
      std::vector<std::string>{std::string(SWARM_BIN_DIR) + "/swarm-agent", "run", "--ids", "1-20",
                               "--discovery-server", server, "--json"},
      dir / (name + ".json"), dir / (name + ".log"));
}

TEST(AgentLoop, ATurnThatStartsAPeriodLateIsCountedAsADeadlineMiss) {
  swarm::test::ScratchDir dir("agent_loop");
  auto calm = fleet(dir, "calm", "127.0.0.1:11881");
  auto stopped = fleet(dir, "stopped", "127.0.0.1:11882");
  ASSERT_TRUE(calm->started() && stopped->started());
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ::kill(stopped->pid(), SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ::kill(stopped->pid(), SIGCONT);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(stopped->stop(), 0) << stopped->log();
  EXPECT_EQ(calm->stop(), 0) << calm->log();
  const nlohmann::json a = calm->output(), b = stopped->output();
  ASSERT_TRUE(a.contains("loop_turns") && b.contains("loop_turns")) << a << b;
  EXPECT_GT(a["loop_turns"].get<int>(), 100) << a;
  EXPECT_GE(b["deadline_misses"].get<int>(), 1) << b;
  // The turn it came back, not each one lost (the load may cost both processes a few more).
  EXPECT_LE(b["deadline_misses"].get<int>(), a["deadline_misses"].get<int>() + 3) << a << b;
  const double period = a["turn_period_s"].get<double>();
  ASSERT_GT(period, 0.0) << a;
  ASSERT_LE(period, 0.05) << a;  // the vehicle's control period, at most 50 ms
  EXPECT_GE(b["late_s"].get<double>(), 0.5 - period) << b;
  EXPECT_LT(a["late_s"].get<double>(), b["late_s"].get<double>()) << a << b;
  // The loop turns once per period for as long as it runs, except for the time its late turns
  // lost: every turn is accounted for.
  for (const nlohmann::json* j : {&a, &b}) {
    const double due = ((*j)["loop_wall_s"].get<double>() - (*j)["late_s"].get<double>()) / period;
    EXPECT_NEAR((*j)["loop_turns"].get<double>(), due, 0.02 * due + 2) << *j;
  }
}

}  // namespace
