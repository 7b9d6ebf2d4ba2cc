// When has a vehicle flown a plan to its end, and if not, why: what a mission step waits for and
// what its failure names.
#include <gtest/gtest.h>

#include "swarm/groundstation/mission.hpp"

namespace {

using swarm::gs::plan_progress;
using swarm::gs::PlanProgress;
using swarm::gs::VehicleView;
namespace msg = swarm::msg;

constexpr std::uint64_t kIssuer = 0xabc;
constexpr std::uint32_t kSequence = 7;

VehicleView flown() {
  VehicleView v;
  v.id = 3;
  v.status.emplace();
  v.status->trajectory_issuer(kIssuer);
  v.status->trajectory_sequence(kSequence);
  v.status->trajectory_completed(true);
  v.status->stamp_ns(1000);
  v.telemetry.emplace();
  v.telemetry->sample_stamp_ns(1000);
  return v;
}

TEST(PlanProgress, AVehicleWhoseStatusSaysThePlanIsDoneAndHasAPositionSinceHasFinished) {
  const VehicleView v = flown();
  EXPECT_EQ(plan_progress(&v, kIssuer, kSequence), PlanProgress::kFinished);
}

TEST(PlanProgress, EachMissingConditionIsNamed) {
  EXPECT_EQ(plan_progress(nullptr, kIssuer, kSequence), PlanProgress::kNoStatus);
  VehicleView no_status = flown();
  no_status.status.reset();
  EXPECT_EQ(plan_progress(&no_status, kIssuer, kSequence), PlanProgress::kNoStatus);

  VehicleView other = flown();
  other.status->trajectory_sequence(6);
  EXPECT_EQ(plan_progress(&other, kIssuer, kSequence), PlanProgress::kOtherPlan);
  other = flown();
  other.status->trajectory_issuer(0xdef);
  EXPECT_EQ(plan_progress(&other, kIssuer, kSequence), PlanProgress::kOtherPlan);

  VehicleView flying = flown();
  flying.status->trajectory_completed(false);
  EXPECT_EQ(plan_progress(&flying, kIssuer, kSequence), PlanProgress::kNotCompleted);

  VehicleView stale = flown();
  stale.telemetry->sample_stamp_ns(999);
  EXPECT_EQ(plan_progress(&stale, kIssuer, kSequence), PlanProgress::kNoPositionSince);
  stale.telemetry.reset();
  EXPECT_EQ(plan_progress(&stale, kIssuer, kSequence), PlanProgress::kNoPositionSince);
}

}  // namespace
