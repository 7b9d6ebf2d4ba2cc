// Flight-mode automaton of the flight core.
//
// Every legal mode change is one row of a constexpr table (see flight_modes.cpp); anything else is
// refused and the mode stays as it was. Operator commands and the core's own events (takeoff and
// landing complete, failsafe) go through the same door, so there is exactly one place that decides
// whether the vehicle may change what it is doing.
//
// A request that would lead to the mode the vehicle is already in is accepted as a no-op: commands
// arrive over a lossy radio link and are retransmitted; a duplicate must not look like an error.
#pragma once

#include <cstdint>

namespace swarm::fw {

enum class FlightMode : std::uint8_t {
  kDisarmed,
  kArmed,
  kTakeoff,
  kHold,
  kTracking,
  kLanding,
  kLanded,
  kEmergencyLand,
  kManual,
};
inline constexpr int kFlightModeCount = 9;

enum class ModeRequest : std::uint8_t {
  kArm,
  kDisarm,
  kTakeoff,
  kHold,
  kTrack,
  kLand,
  kEmergencyLand,
  kManualHandover,
  kResumeAuto,
  // Events raised by the core itself, not by an operator:
  kTakeoffComplete,
  kLandingComplete,
  kFailsafe,
};
inline constexpr int kModeRequestCount = 12;

struct ModeTransition {
  bool accepted;
  FlightMode from;
  FlightMode to;       // the mode after the request: equal to `from` when refused or a no-op
  const char* reason;  // static literal, never null: "ok", "already in mode" or why it was refused
};

class FlightModeMachine {
 public:
  explicit FlightModeMachine(FlightMode initial = FlightMode::kDisarmed);

  FlightMode mode() const { return mode_; }

  // Applies the request if the table allows it; otherwise the mode is left unchanged.
  ModeTransition request(ModeRequest r);
  // The answer request() would give, without applying it (e.g. to grey out a ground-station key).
  [[nodiscard]] ModeTransition check(ModeRequest r) const;

  // Takeoff, hold, tracking, landing, emergency land and manual: the motors must keep running.
  bool airborne() const;

 private:
  FlightMode mode_;
};

// "disarmed", "armed", "takeoff", "hold", "tracking", "landing", "landed", "emergency_land",
// "manual"; "unknown" for a value outside the enum.
const char* to_string(FlightMode m);
// "arm", "disarm", "takeoff", "hold", "track", "land", "emergency_land", "manual_handover",
// "resume_auto", "takeoff_complete", "landing_complete", "failsafe"; "unknown" outside the enum.
const char* to_string(ModeRequest r);
// Inverse of to_string(FlightMode). False (and *out untouched) on unknown or null text.
bool parse_flight_mode(const char* text, FlightMode* out);

}  // namespace swarm::fw
