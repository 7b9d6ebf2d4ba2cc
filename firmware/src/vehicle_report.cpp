#include "swarm/firmware/vehicle_report.hpp"

namespace swarm::fw {

std::uint32_t core_health(const CoreOutput& out) {
  std::uint32_t h = 0;
  if (out.qp_not_certified) h |= kHealthQpNotConverged;
  if (out.qp_refused) h |= kHealthQpRefused;
  return h;
}

SampleCounts sample_counts(const FlightCore& core) {
  SampleCounts s;
  for (int a = 0; a < kAxes; ++a) {
    const KalmanCounters& k = core.filter(a).counters();
    s.accepted += k.accepted;
    s.rejected += k.not_finite + k.out_of_range;
  }
  return s;
}

bool request_for(RadioCommandKind kind, ModeRequest& out) {
  switch (kind) {
    case RadioCommandKind::kArm: out = ModeRequest::kArm; return true;
    case RadioCommandKind::kDisarm: out = ModeRequest::kDisarm; return true;
    case RadioCommandKind::kTakeoff: out = ModeRequest::kTakeoff; return true;
    case RadioCommandKind::kHold: out = ModeRequest::kHold; return true;
    case RadioCommandKind::kLand: out = ModeRequest::kLand; return true;
    case RadioCommandKind::kEmergencyLand: out = ModeRequest::kEmergencyLand; return true;
  }
  return false;
}

ModeTransition execute_command(FlightCore& core, PlanFollower& follower, const CoreConfig& config,
                               RadioCommandKind kind, Real altitude_m) {
  ModeRequest request{};
  if (!request_for(kind, request)) return {false, core.mode(), core.mode(), "unknown command kind"};
  if (kind == RadioCommandKind::kTakeoff) {
    if (altitude_m != altitude_m) return {false, core.mode(), core.mode(), "takeoff altitude is not a number"};
    const Real target = altitude_m > 0 ? altitude_m : config.takeoff_altitude_m;
    if (!(target <= max_commanded_altitude_m(config))) {
      return {false, core.mode(), core.mode(),
              "takeoff altitude above the vehicle's ceiling (flight volume, sonar range)"};
    }
    if (!(target >= min_commanded_altitude_m(config))) {
      return {false, core.mode(), core.mode(), "takeoff altitude below the sonar's range or the volume's floor"};
    }
    core.set_takeoff_altitude(target);
  }
  if (kind == RadioCommandKind::kHold || kind == RadioCommandKind::kLand ||
      kind == RadioCommandKind::kEmergencyLand) {
    follower.cancel();
  }
  return core.request(request);
}

}  // namespace swarm::fw
