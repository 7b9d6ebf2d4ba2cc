// What the multi-process tests share: a DDS domain per test case, running the real binaries, and
// finding the swarm processes of a domain.
#pragma once

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "child.hpp"
#include "eventually.hpp"

extern char** environ;

extern "C" char** environ;

namespace swarm::test {

// Starts args[0] (a path) in the background, stdout and stderr appended to `log`, or stdout into
// `stdout_file` (what a --json prints, replaced); -1 if it cannot.
inline pid_t spawn_logged(std::vector<std::string> args, const std::string& log,
                          const std::string& stdout_file = "") {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (stdout_file.empty()) {
    posix_spawn_file_actions_adddup2(&actions, 2, 1);
  } else {
    posix_spawn_file_actions_addopen(&actions, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// A JSON document in a file (what a --json wrote); null if there is none.
inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  nlohmann::json j =
      nlohmann::json::parse(std::string(std::istreambuf_iterator<char>(in), {}), nullptr, false);
  return j.is_discarded() ? nlohmann::json() : j;
}

// A file of JSON lines (swarm-gs launch --progress): each line that is a JSON document, in order.
inline std::vector<nlohmann::json> read_json_lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded()) out.push_back(std::move(j));
  }
  return out;
}

// The first event of this kind in a launch's progress file (null if there is none yet).
inline nlohmann::json progress_event(const std::string& path, const std::string& event) {
  for (nlohmann::json& e : read_json_lines(path)) {
    if (e.is_object() && e.value("event", "") == event) return e;
  }
  return nullptr;
}

// SIGTERM, then waits for it to end.
inline void stop_process(pid_t pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

// One domain per test case, fixed by its slot, so cases that ctest runs side by side never hear
// each other. Slots: swarm_dds_test 0-19, launch_test 20-39, formation_flight_test 40-44, live_view_test 45-49, record_test
// 50-59, radio_flight_test 60-67, tests/mcu/mcu_hil_test 68-69, tests/mcu/mcu_swarm_test 70,
// failsafe_system_test 71-79, security_test 80-87, discovery_server_test 88-91, multi_host_test 92,
// no_abort_test 93, lossy_link_test 94. Domains stay at or below 100: a domain's ports are 7400 + 250 d
// and up, and above 101 they fall in Linux's ephemeral range (32768-60999), where any process's
// outgoing socket may already hold one of them. Slots 70-87 (domains 30-13) share the benches'
// domains 1-30: the benches never run beside the tests (scripts/bench.sh). Domains 1-12 are left
// to tests/idl/participant_test.cpp, which only binds ports.
inline int test_domain(int slot) { return 100 - slot; }

// The whole of a text file (a log, a config); "" if it cannot be read.
inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A shell command line running in the background while a test watches the swarm, what it prints
// collected as it comes; finish() waits for it and gives its exit status (-1 if it did not start
// or did not exit normally).
class BackgroundCommand {
 public:
  explicit BackgroundCommand(const std::string& command)
      : pipe_(::popen(("exec 2>&1; " + command).c_str(), "r")) {
    if (pipe_ == nullptr) return;
    reader_ = std::thread([this] {
      char buf[4096];
      while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe_)) {
        std::lock_guard<std::mutex> lock(mutex_);
        out_.append(buf, n);
      }
    });
  }
  BackgroundCommand(const BackgroundCommand&) = delete;
  BackgroundCommand& operator=(const BackgroundCommand&) = delete;
  ~BackgroundCommand() { finish(); }
  bool started() const { return pipe_ != nullptr; }
  std::string out() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return out_;
  }
  // The reader reads to the end of the output before the stream is closed: closing it while the
  // reader may still call fread on it frees the FILE under the reader (a crash whenever the last
  // output arrives as the test finishes).
  int finish() {
    if (pipe_ == nullptr) return status_;
    if (reader_.joinable()) reader_.join();
    const int s = ::pclose(pipe_);
    pipe_ = nullptr;
    status_ = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    return status_;
  }

 private:
  FILE* pipe_;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::string out_;
  int status_ = -1;
};

// swarm-gs launch of a scenario as a background command: its logs in dir/logs, its progress
// (--progress, watched with progress_event) in dir/progress.jsonl, its report (--json) in
// dir/report.json.
struct LaunchFiles {
  explicit LaunchFiles(const std::filesystem::path& dir)
      : logs((dir / "logs").string()),
        progress((dir / "progress.jsonl").string()),
        report((dir / "report.json").string()) {}
  std::string command(int domain, const std::string& scenario) const {
    return std::string(SWARM_BIN_DIR) + "/swarm-gs --domain " + std::to_string(domain) +
           " launch " + scenario + " --log-dir " + logs + " --progress " + progress + " --json > " +
           report;
  }
  std::string logs, progress, report;
};

struct CommandResult {
  int status;       // exit status, -1 if it did not exit normally
  std::string out;  // stdout and stderr
};

// Runs a shell line and collects what it wrote on stdout.
inline CommandResult run_shell(const std::string& shell_line) {
  CommandResult r{-1, ""};
  FILE* p = ::popen(shell_line.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
  const int raw = ::pclose(p);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

// The command line, sent SIGTERM after timeout_s (then SIGKILL 5 s later), which gives an exit
// status of 124 or 137.
inline std::string time_limited(const std::string& command_line, int timeout_s) {
  return "timeout -k 5 " + std::to_string(timeout_s) + " " + command_line;
}

// Runs a shell command line and collects what it printed (stdout and stderr), within timeout_s.
inline CommandResult run_command(const std::string& command_line, int timeout_s = 120) {
  return run_shell(time_limited(command_line, timeout_s) + " 2>&1");
}

// What a program's --json printed on stdout (null if it printed no JSON document) and what it
// logged on stderr.
struct JsonResult {
  int status;  // exit status, -1 if it did not exit normally
  nlohmann::json json;
  std::string log;
};

// Runs a shell command line that prints one JSON document on stdout (give it --json). A command
// still running after timeout_s gets SIGTERM (then SIGKILL 5 s later).
inline JsonResult run_json(const std::string& command_line, int timeout_s = 120) {
  char path[] = "/tmp/swarm_json_XXXXXX";
  const int fd = ::mkstemp(path);
  if (fd < 0) return {-1, nullptr, "mkstemp failed"};
  ::close(fd);
  // stderr into the pipe, then stdout into the file.
  const CommandResult r = run_shell(time_limited(command_line, timeout_s) + " 2>&1 >" + path);
  JsonResult out{r.status, nlohmann::json::parse(read_file(path), nullptr, false), r.out};
  if (out.json.is_discarded()) out.json = nullptr;
  ::unlink(path);
  return out;
}

// Every live process (not a zombie) whose command line has `program` and "--domain D".
inline std::vector<pid_t> processes_on_domain(const std::string& program, int domain) {
  std::vector<pid_t> out;
  DIR* proc = ::opendir("/proc");
  if (!proc) return out;
  while (dirent* e = ::readdir(proc)) {
    const std::string name = e->d_name;
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in("/proc/" + name + "/cmdline");
    const std::string cmdline((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    const std::string domain_arg = std::string("--domain") + '\0' + std::to_string(domain) + '\0';
    if (cmdline.find(program) != std::string::npos &&
        cmdline.find(domain_arg) != std::string::npos) {
      out.push_back(static_cast<pid_t>(std::stol(name)));
    }
  }
  ::closedir(proc);
  return out;
}

// The swarm-agent process on the domain that flies vehicle `id` (started with --id ID); -1 if none.
inline pid_t agent_pid(int domain, int id) {
  for (pid_t p : processes_on_domain("swarm-agent", domain)) {
    std::ifstream in("/proc/" + std::to_string(p) + "/cmdline");
    const std::string cmdline((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    if (cmdline.find(std::string("--id") + '\0' + std::to_string(id) + '\0') != std::string::npos)
      return p;
  }
  return -1;
}

// The vehicles a recording holds telemetry of, by `swarm-gs report --json`; the report's log on
// failure in `log`.
inline std::set<int> recorded_vehicles(const std::string& record, std::string* log = nullptr) {
  const JsonResult r =
      run_json(std::string(SWARM_BIN_DIR) + "/swarm-gs report " + record + " --json");
  if (log) *log = r.log + r.json.dump(2);
  std::set<int> out;
  if (!r.json.is_object()) return out;
  for (const nlohmann::json& v : r.json["vehicles"]) {
    if (v.value("samples", 0) > 0) out.insert(v["id"].get<int>());
  }
  return out;
}

// swarm-bridge radio-sim emulating the XBee modules of a coordinator and vehicles 1..vehicles on
// ptys, linked as dir/radio/coordinator and dir/radio/vehicle-N, its log in dir/radio-sim.log.
// Returns its pid once the last link is there (the emulator makes them in that order) or 5 s have
// gone: the caller checks for the links it needs.
inline pid_t start_radio_sim(const std::filesystem::path& dir, int vehicles = 1) {
  const pid_t pid =
      spawn_logged({std::string(SWARM_BIN_DIR) + "/swarm-bridge", "radio-sim", "--vehicles",
                    std::to_string(vehicles), "--links", (dir / "radio").string()},
                   (dir / "radio-sim.log").string());
  const std::filesystem::path last = dir / "radio" / ("vehicle-" + std::to_string(vehicles));
  for (int i = 0; i < 250 && !std::filesystem::exists(last); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pid;
}

// Vehicle `id`'s provisioning record (radio id, key, API mode) for the MCU's flash, written to
// `out` by swarm-agent provision; the command's exit status.
inline int provision(const std::filesystem::path& out, int id = 1) {
  return run_command(std::string(SWARM_BIN_DIR) + "/swarm-agent provision --id " +
                     std::to_string(id) + " --out " + out.string())
      .status;
}

}  // namespace swarm::test
