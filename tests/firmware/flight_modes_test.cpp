#include "swarm/firmware/flight_modes.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <ostream>
#include <string>

namespace swarm::fw {
// Readable failure messages instead of gtest's byte dumps.
void PrintTo(FlightMode m, std::ostream* os) { *os << to_string(m); }
void PrintTo(ModeRequest r, std::ostream* os) { *os << to_string(r); }
}  // namespace swarm::fw

namespace {

using swarm::fw::FlightMode;
using swarm::fw::FlightModeMachine;
using swarm::fw::ModeRequest;
using swarm::fw::ModeTransition;
using M = FlightMode;
using R = ModeRequest;

constexpr std::array<FlightMode, swarm::fw::kFlightModeCount> kAllModes{
    M::kDisarmed, M::kArmed,  M::kTakeoff,       M::kHold,   M::kTracking,
    M::kLanding,  M::kLanded, M::kEmergencyLand, M::kManual,
};

constexpr std::array<ModeRequest, swarm::fw::kModeRequestCount> kAllRequests{
    R::kArm,
    R::kDisarm,
    R::kTakeoff,
    R::kHold,
    R::kTrack,
    R::kLand,
    R::kEmergencyLand,
    R::kManualHandover,
    R::kResumeAuto,
    R::kTakeoffComplete,
    R::kLandingComplete,
    R::kFailsafe,
};

constexpr std::array<FlightMode, 5> kFlyingModes{
    M::kTakeoff, M::kHold, M::kTracking, M::kLanding, M::kManual,
};

struct Row {
  FlightMode from;
  ModeRequest request;
  FlightMode to;
};

// The specification, written out independently of the implementation's table.
constexpr std::array<Row, 33> kSpec{{
    {M::kDisarmed, R::kArm, M::kArmed},
    {M::kArmed, R::kDisarm, M::kDisarmed},
    {M::kLanded, R::kDisarm, M::kDisarmed},
    {M::kLanded, R::kArm, M::kArmed},
    {M::kLanded, R::kTakeoff, M::kTakeoff},
    {M::kArmed, R::kTakeoff, M::kTakeoff},
    {M::kTakeoff, R::kTakeoffComplete, M::kHold},
    {M::kHold, R::kTrack, M::kTracking},
    {M::kTracking, R::kHold, M::kHold},
    {M::kTakeoff, R::kHold, M::kHold},
    {M::kTracking, R::kTrack, M::kTracking},
    {M::kTakeoff, R::kLand, M::kLanding},
    {M::kHold, R::kLand, M::kLanding},
    {M::kTracking, R::kLand, M::kLanding},
    {M::kLanding, R::kLandingComplete, M::kLanded},
    {M::kLanding, R::kHold, M::kHold},
    {M::kTakeoff, R::kEmergencyLand, M::kEmergencyLand},
    {M::kHold, R::kEmergencyLand, M::kEmergencyLand},
    {M::kTracking, R::kEmergencyLand, M::kEmergencyLand},
    {M::kLanding, R::kEmergencyLand, M::kEmergencyLand},
    {M::kManual, R::kEmergencyLand, M::kEmergencyLand},
    {M::kTakeoff, R::kFailsafe, M::kEmergencyLand},
    {M::kHold, R::kFailsafe, M::kEmergencyLand},
    {M::kTracking, R::kFailsafe, M::kEmergencyLand},
    {M::kLanding, R::kFailsafe, M::kEmergencyLand},
    {M::kManual, R::kFailsafe, M::kEmergencyLand},
    {M::kEmergencyLand, R::kLandingComplete, M::kLanded},
    {M::kTakeoff, R::kManualHandover, M::kManual},
    {M::kHold, R::kManualHandover, M::kManual},
    {M::kTracking, R::kManualHandover, M::kManual},
    {M::kLanding, R::kManualHandover, M::kManual},
    {M::kManual, R::kResumeAuto, M::kHold},
    {M::kManual, R::kLand, M::kLanding},
}};

const Row* spec_row(FlightMode from, ModeRequest r) {
  for (const Row& row : kSpec) {
    if (row.from == from && row.request == r) return &row;
  }
  return nullptr;
}

// The mode a request leads to, wherever it is accepted: the basis of "already in mode".
FlightMode target_of(ModeRequest r) {
  for (const Row& row : kSpec) {
    if (row.request == r) return row.to;
  }
  ADD_FAILURE() << "request without a row: " << swarm::fw::to_string(r);
  return M::kDisarmed;
}

std::string trace(FlightMode m, ModeRequest r) {
  return std::string(swarm::fw::to_string(r)) + " in " + swarm::fw::to_string(m);
}

// Applies r and checks it was accepted into `to`.
void expect_accepted(FlightModeMachine& fm, ModeRequest r, FlightMode to) {
  const FlightMode from = fm.mode();
  const ModeTransition t = fm.request(r);
  EXPECT_TRUE(t.accepted) << trace(from, r) << ": " << t.reason;
  EXPECT_EQ(t.from, from) << trace(from, r);
  EXPECT_EQ(t.to, to) << trace(from, r);
  EXPECT_EQ(fm.mode(), to) << trace(from, r);
}

// Applies r in `from` and checks that the machine stayed there, the request accepted or not, for
// `reason`.
void expect_stays(FlightMode from, ModeRequest r, bool accepted, const char* reason) {
  FlightModeMachine fm(from);
  const ModeTransition t = fm.request(r);
  EXPECT_EQ(t.accepted, accepted) << trace(from, r);
  EXPECT_EQ(t.from, from) << trace(from, r);
  EXPECT_EQ(t.to, from) << trace(from, r);
  EXPECT_EQ(fm.mode(), from) << trace(from, r);
  EXPECT_STREQ(t.reason, reason) << trace(from, r);
}

void expect_refused(FlightMode from, ModeRequest r, const char* reason) {
  expect_stays(from, r, false, reason);
}

void expect_noop(FlightMode m, ModeRequest r) { expect_stays(m, r, true, "already in mode"); }

TEST(FlightModes, StartsDisarmedByDefault) {
  EXPECT_EQ(FlightModeMachine().mode(), M::kDisarmed);
  EXPECT_EQ(FlightModeMachine(M::kHold).mode(), M::kHold);
}

TEST(FlightModes, AcceptsEveryRowOfTheTable) {
  for (const Row& row : kSpec) {
    FlightModeMachine fm(row.from);
    const ModeTransition t = fm.request(row.request);
    EXPECT_TRUE(t.accepted) << trace(row.from, row.request) << ": " << t.reason;
    EXPECT_EQ(t.from, row.from) << trace(row.from, row.request);
    EXPECT_EQ(t.to, row.to) << trace(row.from, row.request);
    EXPECT_STREQ(t.reason, "ok") << trace(row.from, row.request);
    EXPECT_EQ(fm.mode(), row.to) << trace(row.from, row.request);
  }
}

TEST(FlightModes, FullFlight) {
  FlightModeMachine fm;
  expect_accepted(fm, R::kArm, M::kArmed);
  expect_accepted(fm, R::kTakeoff, M::kTakeoff);
  expect_accepted(fm, R::kTakeoffComplete, M::kHold);
  expect_accepted(fm, R::kTrack, M::kTracking);
  expect_accepted(fm, R::kHold, M::kHold);
  expect_accepted(fm, R::kLand, M::kLanding);
  expect_accepted(fm, R::kLandingComplete, M::kLanded);
  expect_accepted(fm, R::kDisarm, M::kDisarmed);
}

TEST(FlightModes, SecondFlightFromLanded) {
  FlightModeMachine fm(M::kLanded);
  expect_accepted(fm, R::kTakeoff, M::kTakeoff);
  fm = FlightModeMachine(M::kLanded);
  expect_accepted(fm, R::kArm, M::kArmed);
  expect_accepted(fm, R::kTakeoff, M::kTakeoff);
}

TEST(FlightModes, EmergencyLandingAndManualFlight) {
  FlightModeMachine fm(M::kTracking);
  expect_accepted(fm, R::kManualHandover, M::kManual);
  expect_accepted(fm, R::kResumeAuto, M::kHold);
  expect_accepted(fm, R::kManualHandover, M::kManual);
  expect_accepted(fm, R::kLand, M::kLanding);
  expect_accepted(fm, R::kEmergencyLand, M::kEmergencyLand);
  expect_accepted(fm, R::kLandingComplete, M::kLanded);
}

TEST(FlightModes, RefusesTakeoffWhileDisarmed) {
  expect_refused(M::kDisarmed, R::kTakeoff, "takeoff refused: vehicle is disarmed; arm it first");
}

TEST(FlightModes, RefusesDisarmAndArmInFlight) {
  for (FlightMode m : kFlyingModes) {
    expect_refused(m, R::kDisarm, "disarm refused: vehicle is airborne; land first");
    expect_refused(m, R::kArm, "arm refused: vehicle is airborne");
  }
}

TEST(FlightModes, RefusesTrackOnTheGround) {
  for (FlightMode m : {M::kDisarmed, M::kArmed, M::kLanded}) {
    expect_refused(m, R::kTrack, "track refused: take off first");
  }
}

TEST(FlightModes, RefusesTrackOutsideHoverAndTracking) {
  for (FlightMode m : {M::kTakeoff, M::kLanding, M::kManual}) {
    expect_refused(m, R::kTrack, "track refused: tracking starts only from hold");
  }
}

TEST(FlightModes, ManualHandsBackOnlyThroughResumeAuto) {
  expect_refused(M::kManual, R::kHold, "hold refused: pilot has control; resume auto first");
  for (FlightMode m : {M::kTakeoff, M::kTracking, M::kLanding, M::kArmed}) {
    expect_refused(m, R::kResumeAuto, "resume auto refused: vehicle is not in manual");
  }
}

TEST(FlightModes, EmergencyLandCannotBeLeftExceptByTouchdown) {
  for (ModeRequest r : kAllRequests) {
    if (r == R::kLandingComplete || r == R::kEmergencyLand || r == R::kFailsafe) continue;
    expect_refused(M::kEmergencyLand, r, "emergency land is final until touchdown");
  }
  FlightModeMachine fm(M::kEmergencyLand);
  expect_accepted(fm, R::kLandingComplete, M::kLanded);
}

TEST(FlightModes, RepeatedRequestsAreNoOps) {
  expect_noop(M::kHold, R::kHold);
  expect_noop(M::kArmed, R::kArm);
  expect_noop(M::kDisarmed, R::kDisarm);
  expect_noop(M::kTakeoff, R::kTakeoff);
  expect_noop(M::kLanding, R::kLand);
  expect_noop(M::kManual, R::kManualHandover);
  expect_noop(M::kEmergencyLand, R::kEmergencyLand);
  expect_noop(M::kLanded, R::kLandingComplete);
  expect_noop(M::kHold, R::kResumeAuto);
}

TEST(FlightModes, FailsafeFromEveryAirborneMode) {
  for (FlightMode m : kFlyingModes) {
    FlightModeMachine fm(m);
    expect_accepted(fm, R::kFailsafe, M::kEmergencyLand);
  }
  // A second failsafe while already landing in an emergency is accepted and changes nothing.
  expect_noop(M::kEmergencyLand, R::kFailsafe);
}

TEST(FlightModes, FailsafeOnTheGroundIsRefused) {
  for (FlightMode m : {M::kDisarmed, M::kArmed, M::kLanded}) {
    expect_refused(m, R::kFailsafe, "failsafe ignored: vehicle is on the ground");
  }
}

TEST(FlightModes, CheckAnswersLikeRequestWithoutApplying) {
  for (FlightMode m : kAllModes) {
    for (ModeRequest r : kAllRequests) {
      const FlightModeMachine fm(m);
      const ModeTransition checked = fm.check(r);
      EXPECT_EQ(fm.mode(), m) << trace(m, r);

      FlightModeMachine applied(m);
      const ModeTransition t = applied.request(r);
      EXPECT_EQ(checked.accepted, t.accepted) << trace(m, r);
      EXPECT_EQ(checked.from, t.from) << trace(m, r);
      EXPECT_EQ(checked.to, t.to) << trace(m, r);
      EXPECT_STREQ(checked.reason, t.reason) << trace(m, r);
    }
  }
}

TEST(FlightModes, Airborne) {
  for (FlightMode m : kAllModes) {
    const bool on_ground = m == M::kDisarmed || m == M::kArmed || m == M::kLanded;
    EXPECT_EQ(FlightModeMachine(m).airborne(), !on_ground) << swarm::fw::to_string(m);
  }
}

TEST(FlightModes, ModeNamesRoundTrip) {
  constexpr std::array<const char*, swarm::fw::kFlightModeCount> kNames{
      "disarmed", "armed",  "takeoff",        "hold",   "tracking",
      "landing",  "landed", "emergency_land", "manual",
  };
  for (std::size_t i = 0; i < kAllModes.size(); ++i) {
    EXPECT_STREQ(swarm::fw::to_string(kAllModes[i]), kNames[i]);
    FlightMode parsed = M::kDisarmed;
    ASSERT_TRUE(swarm::fw::parse_flight_mode(kNames[i], &parsed)) << kNames[i];
    EXPECT_EQ(parsed, kAllModes[i]);
  }
}

TEST(FlightModes, ParseRejectsGarbage) {
  for (const char* text : {"", "Hold", "hold ", " hold", "hol", "holdd", "emergency-land", "x"}) {
    FlightMode parsed = M::kManual;
    EXPECT_FALSE(swarm::fw::parse_flight_mode(text, &parsed)) << '"' << text << '"';
    EXPECT_EQ(parsed, M::kManual) << "output must be untouched on failure";
  }
  FlightMode parsed = M::kManual;
  EXPECT_FALSE(swarm::fw::parse_flight_mode(nullptr, &parsed));
  EXPECT_FALSE(swarm::fw::parse_flight_mode("hold", nullptr));
}

TEST(FlightModes, RequestNames) {
  constexpr std::array<const char*, swarm::fw::kModeRequestCount> kNames{
      "arm",
      "disarm",
      "takeoff",
      "hold",
      "track",
      "land",
      "emergency_land",
      "manual_handover",
      "resume_auto",
      "takeoff_complete",
      "landing_complete",
      "failsafe",
  };
  for (std::size_t i = 0; i < kAllRequests.size(); ++i) {
    EXPECT_STREQ(swarm::fw::to_string(kAllRequests[i]), kNames[i]);
  }
}

TEST(FlightModes, OutOfRangeValuesAreHandled) {
  // Enum values decoded from a corrupted message must not index past a table.
  EXPECT_STREQ(swarm::fw::to_string(static_cast<FlightMode>(200)), "unknown");
  EXPECT_STREQ(swarm::fw::to_string(static_cast<ModeRequest>(200)), "unknown");
  FlightModeMachine fm(M::kHold);
  const ModeTransition t = fm.request(static_cast<ModeRequest>(200));
  EXPECT_FALSE(t.accepted);
  EXPECT_EQ(fm.mode(), M::kHold);
  EXPECT_GT(std::strlen(t.reason), 0u);
}

// Every (mode, request) pair: the answer matches the specification, a refusal changes nothing and
// says why, and an accepted transition's `to` is the mode the machine is then in.
TEST(FlightModes, ExhaustiveOverEveryModeAndRequest) {
  int accepted = 0;
  int noops = 0;
  int refused = 0;
  for (FlightMode m : kAllModes) {
    for (ModeRequest r : kAllRequests) {
      FlightModeMachine fm(m);
      const ModeTransition t = fm.request(r);
      ASSERT_NE(t.reason, nullptr) << trace(m, r);
      EXPECT_EQ(t.from, m) << trace(m, r);
      EXPECT_EQ(t.to, fm.mode()) << trace(m, r);
      if (const Row* row = spec_row(m, r)) {
        EXPECT_TRUE(t.accepted) << trace(m, r) << ": " << t.reason;
        EXPECT_EQ(fm.mode(), row->to) << trace(m, r);
        EXPECT_STREQ(t.reason, "ok") << trace(m, r);
        ++accepted;
      } else if (target_of(r) == m) {
        EXPECT_TRUE(t.accepted) << trace(m, r) << ": " << t.reason;
        EXPECT_EQ(fm.mode(), m) << trace(m, r);
        EXPECT_STREQ(t.reason, "already in mode") << trace(m, r);
        ++noops;
      } else {
        EXPECT_FALSE(t.accepted) << trace(m, r);
        EXPECT_EQ(fm.mode(), m) << trace(m, r);
        EXPECT_GT(std::strlen(t.reason), 0u) << trace(m, r);
        // Every refusal the table can produce has a specific reason; the generic one is a backstop.
        EXPECT_STRNE(t.reason, "request not allowed in the current mode") << trace(m, r);
        ++refused;
      }
    }
  }
  EXPECT_EQ(accepted, static_cast<int>(kSpec.size()));
  EXPECT_EQ(accepted + noops + refused, swarm::fw::kFlightModeCount * swarm::fw::kModeRequestCount);
}

}  // namespace
