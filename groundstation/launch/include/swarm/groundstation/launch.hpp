// A launch: a scenario's vehicles started (processes, the radio emulator and bridge, MCU images
// under QEMU, the recorder), discovered, flown through the mission, shown live, landed and
// stopped cleanly at the end, on a failure, on Ctrl-C or on SIGTERM. What it did is a report, for
// `swarm-gs launch --json` and for the tests, which read it instead of the log.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "swarm/groundstation/mission.hpp"
#include "swarm/groundstation/scenario.hpp"

namespace swarm::gs {

struct LaunchOptions {
  double duration_s = -1;     // -1: the scenario's
  double speed = -1;          // -1: the scenario's
  std::string agent_bin;      // "": the swarm-agent beside this program
  std::string log_dir;        // "": $TMPDIR/swarm-launch/NAME-PID
  double refresh_s = 0.5;     // live view on a terminal
  double grace_s = 5;         // a vehicle process's time to stop after SIGTERM
  std::string record;         // overrides the scenario's record:
  bool no_land = false;       // stop the vehicles' processes without landing those in the air
  bool quiet_stdout = false;  // stdout is kept for the report: the live view goes to stderr
  // "": none. Else the launch's progress as it happens, one JSON object per line, written and
  // flushed at each event: {"event": "started" | "discovered" | "step" | "failure" | "failsafe" |
  // "stopping" | "landing" | "end", "wall_s": ..., "sim_s": ..., and the event's data} (see
  // launch_report.cpp). Replaced if it exists.
  std::string progress_file;
};

// Why the launch stopped.
enum class LaunchEnd {
  kNotStarted,  // refused before anything started (the report's failures say why)
  kMissionComplete,
  kDuration,  // its duration passed
  kSignal,
  kProcessEnded,  // a vehicle process ended
  kRadioEnded,    // the radio emulator or the bridge ended
  kRecorderEnded,
  kDiscoveryFailed,
  kVehicleFailed,  // LOST too long, CONFLICT, ... (see failures)
  kMissionFailed,
};
const char* to_string(LaunchEnd end);

// What went wrong, as data: the kind, the vehicles it concerns (none: the launch itself) and the
// message the log shows.
struct LaunchFailure {
  enum class Kind {
    kSetup,          // bad input or a start that failed before the swarm ran
    kProcessEnded,   // a vehicle process ended on its own
    kNotDiscovered,  // a vehicle not discovered (or the recorder not ready) in time
    kConflict,       // another process flies this id
    kLost,           // LOST longer than the launch tolerates
    kMission,        // a mission step failed (its record in `steps` says which and why)
    kDurationEnded,  // the duration ended the mission before its end
    kRadioEnded,
    kRecorderEnded,
    kNotLanded,    // in the air (or refusing to land) after the landing at the end
    kUncleanStop,  // a process did not stop cleanly at the end
  };
  Kind kind;
  std::vector<std::uint16_t> vehicles;
  std::string reason;
};
const char* to_string(LaunchFailure::Kind kind);

// A failsafe a vehicle's status reported, as it first appeared.
struct LaunchFailsafe {
  std::uint16_t vehicle = 0;
  std::string failsafe;  // VehicleView::failsafe_text()
  double t_s = 0;        // swarm clock from the launch
};

// How the vehicles in the air at the end were brought down.
struct LaunchLanding {
  enum class Outcome { kNoneFlying, kLanded, kSkippedNoLand, kSkippedSignal, kTimedOut };
  Outcome outcome = Outcome::kNoneFlying;
  std::vector<std::uint16_t> flying;        // in the air when the launch ended
  std::vector<std::uint16_t> still_flying;  // in the air when their processes were stopped
};
const char* to_string(LaunchLanding::Outcome outcome);

// What a vehicle did with the commands it was sent, as its process said when it stopped.
struct VehicleCommands {
  std::uint16_t vehicle = 0;
  std::uint32_t executed = 0;
  std::uint32_t refused = 0;
  std::uint32_t resends_answered = 0;  // repeats answered again, not executed again
};

struct LaunchReport {
  std::string scenario;
  int domain = 0;
  std::vector<std::uint16_t> vehicles;
  std::size_t processes = 0;             // vehicle processes (QEMU and its HIL plant count as two)
  std::size_t vehicles_per_process = 1;  // as planned for the host
  std::string discovery = "simple";      // or "server"
  std::string discovery_servers;         // the servers' list, with discovery "server"
  std::string log_dir;
  std::string record;  // "": not recorded
  double speed = 1;
  LaunchEnd end = LaunchEnd::kNotStarted;
  std::string end_text;                // the same in words
  std::optional<double> discovered_s;  // wall time from the start until every vehicle was OK
  double simulated_s = 0;              // swarm clock at the end
  double flown_s = 0;                  // swarm clock from discovery to the end
  double wall_s = 0;
  std::vector<StepRecord> steps;  // the mission, every step (those not reached pending)
  std::vector<LaunchFailure> failures;
  std::vector<LaunchFailsafe> failsafes;
  LaunchLanding landing;
  std::vector<VehicleCommands>
      commands;       // of every simulated vehicle whose process stopped cleanly
  int exit_code = 0;  // 0, 1 (it failed) or 2 (bad input)
};

// The report as JSON (`swarm-gs launch --json`).
nlohmann::json to_json(const LaunchReport& report);
// Parts of it, as they are in the report (and in the progress file's events).
nlohmann::json to_json(const StepRecord& step);
nlohmann::json to_json(const LaunchFailure& failure);
nlohmann::json to_json(const LaunchFailsafe& failsafe);
nlohmann::json to_json(const LaunchLanding& landing);

// Runs the launch to its end; returns its report (exit_code: what the program exits with).
LaunchReport run_launch(const LaunchOptions& options, const Scenario& scenario, int domain);

}  // namespace swarm::gs
