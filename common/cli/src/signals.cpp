#include "swarm/cli/signals.hpp"

#include <signal.h>

#include <atomic>

namespace swarm::cli {

namespace {

std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "counted from a signal handler");

void on_signal(int) { g_signals.fetch_add(1); }

}  // namespace

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sa.sa_flags = SA_RESTART;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(s, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
}

int stop_signals() { return g_signals.load(); }

}  // namespace swarm::cli
