// How every program of the project stops: SIGINT, SIGTERM and SIGHUP are counted, never fatal, so a
// program lands its vehicles, closes its recording and says what it did before it exits; a second
// signal is there for those that act on one (`swarm-gs launch`: stop without waiting). Interrupted
// system calls restart (a write to the terminal must not break a live view), and SIGPIPE is ignored:
// `swarm-gs launch ... | head` must still stop its vehicles when the reader goes away, a failed write
// is an error like any other.
#pragma once

namespace swarm::cli {

// Installs the handlers (again is harmless); the count starts at 0.
void install_stop_signals();
// Signals received since install_stop_signals().
int stop_signals();
inline bool stop_requested() { return stop_signals() > 0; }

}  // namespace swarm::cli
