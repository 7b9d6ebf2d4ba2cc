// No program aborts, whatever DDS does (issue 15: `swarm-gs takeoff` died with "malloc():
// unaligned tcache chunk detected", exit 134, against a swarm still being discovered). Built in the
// sanitizer tree (fuzz preset: ASan and UBSan), the command programs are run against a swarm that
// does not answer, one that answers too slowly, and in a loop, each stopped at a random moment,
// while 40 vehicle processes are being discovered. Every run must end with one of its own exit
// statuses (0, 1, 2) or of the signal it was stopped with, and with no sanitizer report: the
// sanitizers exit with 86 here, so that a report is a status, not a line to search for.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "node_tools.hpp"
#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using namespace std::chrono_literals;
using swarm::test::ScratchDir;

constexpr int kSanitizerExit = 86;

// How a program ended.
struct Ended {
  std::string what;  // the command line, for messages
  bool exited = false;
  int code = -1;      // if it exited
  int signal = 0;     // if a signal ended it
  bool hung = false;  // it had to be killed
  std::string log;
  nlohmann::json out;
};

// Clean: one of the program's own exit statuses, or the stop signal it was sent before it had
// installed its handlers.
::testing::AssertionResult clean(const Ended& e) {
  if (e.exited && e.code >= 0 && e.code <= 2) return ::testing::AssertionSuccess();
  if (!e.exited && !e.hung && (e.signal == SIGINT || e.signal == SIGTERM))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << e.what << ": "
         << (e.hung     ? "did not end within 15 s of SIGINT"
             : e.exited ? (e.code == kSanitizerExit ? "a sanitizer report"
                                                    : "exit status " + std::to_string(e.code))
                        : "killed by signal " + std::to_string(e.signal))
         << "\n"
         << e.log.substr(e.log.size() > 6000 ? e.log.size() - 6000 : 0);
}

class Program {
 public:
  Program(const ScratchDir& dir, const std::string& name, std::vector<std::string> argv)
      : what_(name), out_(dir / (name + ".out")), err_(dir / (name + ".err")) {
    argv.insert(argv.begin(), std::string(SWARM_BIN_DIR) + "/" + argv.front());
    argv.erase(argv.begin() + 1);
    for (const auto& a : argv) what_ += " " + a;
    child_ = std::make_unique<swarm::test::Child>(argv, out_, err_);
  }
  pid_t pid() const { return child_->pid(); }
  bool started() const { return child_->started(); }
  void signal(int s) { ::kill(child_->pid(), s); }

  // Waits until it ends by itself, for at most `run_s`; then SIGINT, and SIGKILL 15 s later.
  Ended end(double run_s) {
    Ended e;
    e.what = what_;
    int st = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(run_s);
    pid_t done = 0;
    while ((done = ::waitpid(child_->pid(), &st, WNOHANG)) == 0 &&
           std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(5ms);
    if (done == 0) {
      ::kill(child_->pid(), SIGINT);
      for (int i = 0; i < 1500 && (done = ::waitpid(child_->pid(), &st, WNOHANG)) == 0; ++i)
        std::this_thread::sleep_for(10ms);
      if (done == 0) {
        e.hung = true;
        ::kill(child_->pid(), SIGKILL);
        ::waitpid(child_->pid(), &st, 0);
      }
    }
    child_->forget();
    e.exited = WIFEXITED(st);
    e.code = e.exited ? WEXITSTATUS(st) : -1;
    e.signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    e.log = swarm::test::read_file(err_);
    e.out = nlohmann::json::parse(swarm::test::read_file(out_), nullptr, false);
    return e;
  }

 private:
  std::string what_;
  std::filesystem::path out_, err_;
  std::unique_ptr<swarm::test::Child> child_;
};

class NoAbort : public ::testing::Test {
 protected:
  void SetUp() override {
    // Every child reports what a sanitizer finds with its own exit status.
    ::setenv("ASAN_OPTIONS", "exitcode=86:detect_leaks=1:new_delete_type_mismatch=0", 1);
    ::setenv("UBSAN_OPTIONS", "exitcode=86:halt_on_error=1:print_stacktrace=1", 1);
  }
  std::vector<std::string> gs(const std::string& cmd, std::vector<std::string> rest) const {
    std::vector<std::string> argv{"swarm-gs", "--domain", std::to_string(domain_), cmd};
    argv.insert(argv.end(), rest.begin(), rest.end());
    return argv;
  }
  // n vehicle processes, one vehicle each, ids from `first`.
  std::vector<std::unique_ptr<Program>> vehicles(int first, int n) {
    std::vector<std::unique_ptr<Program>> out;
    for (int id = first; id < first + n; ++id) {
      out.push_back(std::make_unique<Program>(
          dir_, "vehicle-" + std::to_string(id),
          std::vector<std::string>{
              "swarm-agent", "run", "--domain", std::to_string(domain_), "--id", std::to_string(id),
              "--start", std::to_string(id % 10) + "," + std::to_string(id / 10) + ",0"}));
      EXPECT_TRUE(out.back()->started());
    }
    return out;
  }
  // Whether `swarm-gs status` hears n vehicles within a minute.
  bool heard(std::size_t n) {
    return swarm::test::eventually(60, [&] {
      Program status(dir_, "status", gs("status", {"--json", "--wait", "1"}));
      const Ended e = status.end(30);
      return clean(e) && e.out.is_array() && e.out.size() == n;
    });
  }
  void stop_cleanly(std::vector<std::unique_ptr<Program>>& vs) {
    for (auto& v : vs) v->signal(SIGCONT);
    for (auto& v : vs) v->signal(SIGINT);
    for (auto& v : vs) EXPECT_TRUE(clean(v->end(0)));
  }

  ScratchDir dir_{"no_abort"};
  int domain_ = swarm::test::test_domain(93);
};

TEST_F(NoAbort, ASwarmThatDoesNotAnswer) {
  auto swarm = vehicles(1, 3);
  ASSERT_TRUE(heard(3));
  for (auto& v : swarm) v->signal(SIGSTOP);
  Program arm(dir_, "arm", gs("arm", {"--agents", "1-3", "--timeout", "2", "--json"}));
  const Ended a = arm.end(60);
  EXPECT_TRUE(clean(a));
  EXPECT_EQ(a.code, 1) << a.log;
  ASSERT_TRUE(a.out.is_array()) << a.log;
  for (const auto& answer : a.out) EXPECT_EQ(answer["result"], "no_answer") << a.out;
  // Stopped vehicles publish no status: nobody is heard for "all".
  Program all(dir_, "takeoff", gs("takeoff", {"--agents", "all", "--wait", "2", "--json"}));
  const Ended t = all.end(60);
  EXPECT_TRUE(clean(t));
  EXPECT_EQ(t.code, 1) << t.log;
  ASSERT_TRUE(t.out.contains("error")) << t.out;
  EXPECT_EQ(t.out["error"].value("kind", ""), "no_vehicles") << t.out;
  stop_cleanly(swarm);
}

TEST_F(NoAbort, ASwarmThatAnswersTooSlowly) {
  auto swarm = vehicles(1, 3);
  ASSERT_TRUE(heard(3));
  // The vehicles run a tenth of the time, in slices of 50 ms: their answers come late or not at
  // all within the commands' timeouts.
  std::atomic<bool> slow{true};
  std::thread throttle([&] {
    while (slow) {
      for (auto& v : swarm) v->signal(SIGSTOP);
      std::this_thread::sleep_for(450ms);
      for (auto& v : swarm) v->signal(SIGCONT);
      std::this_thread::sleep_for(50ms);
    }
  });
  for (const char* kind : {"arm", "disarm", "arm", "disarm"}) {
    Program p(dir_, kind, gs(kind, {"--agents", "1-3", "--timeout", "1", "--json"}));
    const Ended e = p.end(60);
    EXPECT_TRUE(clean(e));
    ASSERT_TRUE(e.out.is_array()) << e.log;
    for (const auto& answer : e.out) {
      const std::string r = answer["result"];
      EXPECT_TRUE(r == "accepted" || r == "no_answer" || r == "refused") << e.out;
    }
  }
  slow = false;
  throttle.join();
  for (auto& v : swarm) v->signal(SIGCONT);
  // At their pace again, they answer, each once.
  Program arm(dir_, "arm", gs("arm", {"--agents", "1-3", "--timeout", "10", "--json"}));
  const Ended a = arm.end(60);
  EXPECT_TRUE(clean(a));
  ASSERT_TRUE(a.out.is_array()) << a.log;
  EXPECT_EQ(a.out.size(), 3u);
  for (const auto& answer : a.out) EXPECT_NE(answer["result"], "no_answer") << a.out;
  stop_cleanly(swarm);
}

// Discovery in full swing for as long as the loop runs: before each command two of the 40 vehicle
// processes go (one stopped, one killed: its writers' liveliness lapses a second later) and two
// new ones take their ids.
TEST_F(NoAbort, CommandsStoppedAtAnyMomentWhileFortyVehicleProcessesAreDiscovered) {
  constexpr int kFirst = 11, kVehicles = 40;
  auto swarm = vehicles(kFirst, kVehicles);
  const std::vector<std::vector<std::string>> commands = {
      gs("arm", {"--agents", "all", "--wait", "2", "--settle", "0.3", "--json"}),
      gs("status", {"--json", "--wait", "1"}),
      gs("takeoff", {"--agents", "all", "--wait", "2", "--settle", "0.3", "--json"}),
      gs("watch", {"--duration", "2"}),
      gs("record", {(dir_ / "loop.mcap").string(), "--force", "--duration", "2"}),
      gs("formation", {"grid", "--spacing", "1.2", "--agents", "all", "--wait", "2", "--dry-run"}),
      gs("land", {"--agents", "11-50", "--timeout", "1", "--json"}),
      gs("heartbeat", {})};
  std::mt19937 random(15);
  std::uniform_real_distribution<double> after(0.05, 2.5);
  std::uniform_int_distribution<int> which(0, kVehicles - 1);
  const auto until = std::chrono::steady_clock::now() + 40s;
  int runs = 0;
  while (std::chrono::steady_clock::now() < until) {
    const int stopped = which(random),
              killed = (stopped + 1 + which(random) % (kVehicles - 1)) % kVehicles;
    swarm[static_cast<std::size_t>(stopped)]->signal(SIGINT);
    swarm[static_cast<std::size_t>(killed)]->signal(SIGKILL);
    const auto& argv = commands[static_cast<std::size_t>(runs) % commands.size()];
    Program p(dir_, "loop-" + std::to_string(runs % 4), argv);
    ASSERT_TRUE(p.started());
    const Ended e = p.end(after(random));
    EXPECT_TRUE(clean(e)) << "run " << runs;
    EXPECT_TRUE(clean(swarm[static_cast<std::size_t>(stopped)]->end(10)));
    swarm[static_cast<std::size_t>(killed)]->end(10);
    for (const int i : {stopped, killed}) {
      swarm[static_cast<std::size_t>(i)] = std::move(vehicles(kFirst + i, 1).front());
    }
    ++runs;
  }
  EXPECT_GE(runs, 12);
  stop_cleanly(swarm);
}

// The live view under the sanitizers: swarm-gs serve while three vehicles are discovered, with a
// Foxglove client reading everything and one that stops reading (dropped), the vehicles stopped
// (LOST) while it serves, then SIGINT: a clean end.
TEST_F(NoAbort, TheLiveViewWhileVehiclesComeGoAndAClientStalls) {
  const std::string client =
      swarm::test::node_tool("live-view", "foxglove-client.mjs", "@foxglove/ws-protocol");
  ASSERT_NE(client, "") << swarm::test::missing_tool("live-view");
  const std::string ready = (dir_ / "serve.ready").string();
  Program serve(dir_, "serve",
                gs("serve", {"--port", "0", "--http-port", "0", "--ready-file", ready,
                             "--max-queued-mb", "0.2", "--json"}));
  auto swarm = vehicles(1, 3);
  nlohmann::json where;
  ASSERT_TRUE(swarm::test::eventually(30, [&] {
    where = nlohmann::json::parse(swarm::test::read_file(ready), nullptr, false);
    return where.is_object();
  })) << "serve did not start";
  auto node = [&](const std::string& name, const std::string& mode) {
    std::vector<std::string> argv = {"/usr/bin/env", swarm::test::node_program(),
                                     client,         where["foxglove_url"],
                                     "--seconds",    "6"};
    if (!mode.empty()) argv.push_back(mode);
    return std::make_unique<swarm::test::Child>(argv, dir_ / (name + ".json"),
                                                dir_ / (name + ".log"));
  };
  auto reader = node("reader", ""), stalled = node("stalled", "--stall");
  ASSERT_TRUE(heard(3));
  for (auto& v : swarm) v->signal(SIGSTOP);
  EXPECT_GE(reader->wait(60), 0);
  EXPECT_GE(stalled->wait(60), 0);
  EXPECT_GT(reader->output()["messages"].value("swarm/telemetry", 0), 0) << reader->log();
  serve.signal(SIGINT);
  const Ended e = serve.end(30);
  EXPECT_TRUE(clean(e));
  EXPECT_EQ(e.code, 0) << e.log;
  stop_cleanly(swarm);
}

}  // namespace
