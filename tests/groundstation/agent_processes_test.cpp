// The launcher's child processes: started with their output in a log, stopped with SIGTERM, killed
// when they ignore it, reported when they die on their own, and never left behind.
#include "swarm/groundstation/agent_processes.hpp"
#include "scratch_dir.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace {

using swarm::gs::AgentProcesses;
using swarm::gs::ChildProcess;

std::string temp_file(const std::string& name) {
  static const swarm::test::ScratchDir dir("agent_processes_test");
  return (dir / name).string();
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool alive(pid_t pid) { return ::kill(pid, 0) == 0; }

// A shell child of vehicle `id` that runs `on_sigterm` when it gets SIGTERM ("": ignores it), its
// log at temp_file(name + ".log"); true once its trap is in place (it says so in a file), so a stop
// that follows meets it.
bool spawn_trapping_sigterm(AgentProcesses& p, const std::string& name, std::uint16_t id,
                            const std::string& on_sigterm) {
  const std::string ready = temp_file(name + ".ready");
  std::filesystem::remove(ready);
  p.spawn({"/bin/sh", "-c",
           "trap '" + on_sigterm + "' TERM; touch " + ready + "; while :; do sleep 0.05; done"},
          temp_file(name + ".log"), {id});
  for (int i = 0; i < 500 && !std::filesystem::exists(ready); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::filesystem::exists(ready);
}

// Reaps until the child ended or timeout; true if it ended.
bool wait_until_ended(AgentProcesses& p, std::size_t index, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    p.reap();
    if (!p.children()[index].running) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(AgentProcesses, OutputGoesToTheLogAndAnEarlyExitIsAFailure) {
  AgentProcesses p;
  const std::string log = temp_file("echo.log");
  p.spawn({"/bin/sh", "-c", "echo hello; echo oops >&2; exit 3"}, log, {4});
  ASSERT_TRUE(wait_until_ended(p, 0, 5));
  const ChildProcess& c = p.children()[0];
  EXPECT_EQ(c.exit_code, 3);
  EXPECT_TRUE(c.failed());  // it ended without being asked
  EXPECT_EQ(c.describe(), "exited with status 3");
  EXPECT_EQ(read(log), "hello\noops\n");
  EXPECT_EQ(swarm::gs::tail_of_file(log, 1), "oops\n");
  EXPECT_EQ(c.ids, std::vector<std::uint16_t>{4});
}

TEST(AgentProcesses, StopAllEndsEveryChildAndKillsOneThatIgnoresSigterm) {
  AgentProcesses p;
  p.spawn({"/bin/sleep", "60"}, temp_file("sleep.log"), {1});
  ASSERT_TRUE(spawn_trapping_sigterm(p, "stubborn", 2, ""));
  const pid_t sleeper = p.children()[0].pid, stubborn = p.children()[1].pid;
  p.stop_all(std::chrono::milliseconds(300));
  EXPECT_EQ(p.running(), 0u);
  EXPECT_FALSE(alive(sleeper));
  EXPECT_FALSE(alive(stubborn));
  const ChildProcess& a = p.children()[0];
  const ChildProcess& b = p.children()[1];
  EXPECT_EQ(a.signal, SIGTERM);  // sleep dies of the SIGTERM it was asked to stop with: clean
  EXPECT_FALSE(a.failed());
  EXPECT_TRUE(b.killed);
  EXPECT_EQ(b.signal, SIGKILL);
  EXPECT_TRUE(b.failed());
  EXPECT_EQ(b.describe().find("killed by signal 9"), 0u);
}

TEST(AgentProcesses, HurryCutsTheGracePeriodShort) {
  AgentProcesses p;
  ASSERT_TRUE(spawn_trapping_sigterm(p, "hurry", 1, ""));
  const auto t0 = std::chrono::steady_clock::now();
  int asked = 0;
  p.stop_all(std::chrono::seconds(60), [&] { return ++asked > 5; });  // a second Ctrl-C, soon
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  EXPECT_TRUE(p.children()[0].killed);
  EXPECT_EQ(p.running(), 0u);
}

TEST(AgentProcesses, AChildThatStopsCleanlyWhenAskedHasNotFailed) {
  AgentProcesses p;
  ASSERT_TRUE(spawn_trapping_sigterm(p, "clean", 1, "exit 0"));
  p.stop_all(std::chrono::milliseconds(3000));
  EXPECT_EQ(p.children()[0].exit_code, 0);
  EXPECT_FALSE(p.children()[0].failed());
}

TEST(AgentProcesses, AProgramThatCannotRunIsAnErrorNotADeadChild) {
  AgentProcesses p;
  EXPECT_THROW(p.spawn({"/nonexistent/swarm-agent", "run"}, temp_file("x.log"), {1}),
               std::runtime_error);
  EXPECT_THROW(p.spawn({"/bin/true"}, "/nonexistent/dir/x.log", {1}), std::runtime_error);
  EXPECT_TRUE(p.children().empty());
}

TEST(AgentProcesses, ChildrenAreInTheirOwnProcessGroup) {
  AgentProcesses p;
  p.spawn({"/bin/sleep", "60"}, temp_file("group.log"), {1});
  const pid_t pid = p.children()[0].pid;
  EXPECT_EQ(::getpgid(pid), pid);  // a Ctrl-C to the launcher's terminal group misses it
  EXPECT_NE(::getpgid(pid), ::getpgrp());
}

TEST(AgentProcesses, DestroyingTheGroupLeavesNoChildBehind) {
  pid_t pid = 0;
  {
    AgentProcesses p;
    p.spawn({"/bin/sleep", "60"}, temp_file("scope.log"), {1});
    pid = p.children()[0].pid;
    ASSERT_TRUE(alive(pid));
  }
  EXPECT_FALSE(alive(pid));  // reaped, so not even a zombie
}

}  // namespace
