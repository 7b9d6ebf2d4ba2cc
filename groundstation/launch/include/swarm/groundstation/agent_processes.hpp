// The processes a launch starts and must stop. Each child runs in a process group of its own (it
// and whatever it starts are signalled together), so a Ctrl-C on the terminal reaches only the
// launcher, which then stops the children in order; each child also gets SIGTERM when the launcher
// dies, so even a launcher killed with SIGKILL leaves no orphans. A child's stdout and stderr go to
// its log file.
#pragma once

#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace swarm::gs {

struct ChildProcess {
  std::vector<std::uint16_t> ids;  // the vehicles it flies
  pid_t pid = -1;
  std::string log_path;
  std::string stdout_path;  // where its stdout went, if not into the log
  bool running = true;
  bool stopping = false;  // the launcher asked it to stop
  bool killed = false;    // it did not stop within the grace period and was killed
  int exit_code = -1;     // when it exited normally
  int signal = 0;         // when a signal ended it

  // A child failed if it ended on its own, or did not end cleanly when asked: asked with SIGTERM,
  // it must exit 0 or die of that SIGTERM (as a child still starting up does), not need a SIGKILL.
  bool failed() const {
    return !running && (!stopping || killed || !(exit_code == 0 || signal == SIGTERM));
  }
  // "exited with status 2", "killed by signal 9 (Killed)", "running".
  std::string describe() const;
};

class AgentProcesses {
 public:
  AgentProcesses() = default;
  AgentProcesses(const AgentProcesses&) = delete;
  AgentProcesses& operator=(const AgentProcesses&) = delete;
  // Stops whatever is still running (SIGTERM, then SIGKILL after a short grace).
  ~AgentProcesses();

  // Starts argv[0] (a path) with argv, its stderr into log_path and its stdout there too, or into
  // stdout_path (what a --json prints). Throws std::runtime_error naming the program or the file
  // that cannot be used (a failed exec is reported here, not as a child that dies).
  const ChildProcess& spawn(const std::vector<std::string>& argv, const std::string& log_path,
                            std::vector<std::uint16_t> ids, const std::string& stdout_path = "");

  // Collects children that have ended; returns the indices of those that ended since the last call.
  std::vector<std::size_t> reap();

  // SIGTERM to every running child, waits up to `grace` for all to end, then SIGKILL for the rest;
  // also as soon as `hurry` (if given) returns true, e.g. on a second Ctrl-C.
  void stop_all(std::chrono::milliseconds grace, const std::function<bool()>& hurry = nullptr);
  // SIGKILL to every running child now (a second Ctrl-C).
  void kill_all();

  const std::vector<ChildProcess>& children() const { return children_; }
  std::size_t running() const;

 private:
  std::vector<ChildProcess> children_;
};

// The last `lines` lines of a text file ("" if it cannot be read): what a dead child said last.
std::string tail_of_file(const std::string& path, std::size_t lines);

}  // namespace swarm::gs
