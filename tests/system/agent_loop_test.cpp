// The vehicles' control loop says when it could not keep time: a process stopped for half a second
// (SIGSTOP, as an overloaded machine would) counts the turn it came back late, and one left alone
// counts none, and each says how many turns it ran in how long.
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
  EXPECT_LE(b["deadline_misses"].get<int>(), 3) << b;  // the turn it came back, not each one lost
  EXPECT_LE(a["deadline_misses"].get<int>(), b["deadline_misses"].get<int>()) << a;
  // Left alone, the loop turns once per period (the vehicle's control period, at most 50 ms) for
  // as long as it runs; stopped for half a second, it lost the turns it was away for.
  const double period = a["turn_period_s"].get<double>();
  ASSERT_GT(period, 0.0) << a;
  ASSERT_LE(period, 0.05) << a;
  const double due_a = a["loop_wall_s"].get<double>() / period;
  const double due_b = b["loop_wall_s"].get<double>() / b["turn_period_s"].get<double>();
  EXPECT_NEAR(a["loop_turns"].get<double>(), due_a, 0.02 * due_a) << a;
  EXPECT_NEAR(b["loop_turns"].get<double>(), due_b - 0.5 / period, 0.02 * due_b + 3) << b;
}

}  // namespace
