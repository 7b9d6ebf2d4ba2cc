// Network namespaces "<prefix>-<name>" for tests that play several hosts on one machine: made
// (with loopback up) by the constructor, after `setup` (a shell script run once they exist), and
// removed on destruction. Needs root.
#pragma once

#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "system_test_support.hpp"

namespace swarm::test {

class Namespaces {
 public:
  Namespaces(std::string prefix, std::vector<std::string> names, const std::string& setup = "")
      : p_(std::move(prefix)), names_(std::move(names)) {
    remove();
    std::string script = "set -e;";
    for (const std::string& n : names_)
      script += " ip netns add " + ns(n) + "; ip -n " + ns(n) + " link set lo up;";
    const CommandResult r = run_command("sh -c '" + script + setup + "'", 30);
    ok_ = r.status == 0;
    error_ = r.out;
  }
  ~Namespaces() { remove(); }
  Namespaces(const Namespaces&) = delete;
  Namespaces& operator=(const Namespaces&) = delete;

  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  const std::string& prefix() const { return p_; }
  std::string ns(const std::string& name) const { return p_ + "-" + name; }
  // The command lines of the processes in that namespace.
  std::vector<std::string> processes(const std::string& name) const {
    const CommandResult r = run_command("ip netns pids " + ns(name), 10);
    std::vector<std::string> out;
    std::istringstream pids(r.out);
    for (std::string pid; pids >> pid;) {
      std::ifstream in("/proc/" + pid + "/cmdline");
      std::string cmdline((std::istreambuf_iterator<char>(in)), {});
      for (char& c : cmdline) c = c == '\0' ? ' ' : c;
      out.push_back(cmdline);
    }
    return out;
  }

 private:
  void remove() {
    std::string script;
    for (const std::string& n : names_) script += "ip netns del " + ns(n) + " 2>/dev/null; ";
    run_command("sh -c '" + script + "ip link del " + p_ + "-br 2>/dev/null; true'", 30);
  }
  std::string p_;
  std::vector<std::string> names_;
  bool ok_ = false;
  std::string error_;
};

}  // namespace swarm::test
