// The radio packets' quantiser: rounding, saturation and resolution, and that every code a field
// can hold survives the float.
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace swarm::fw {
namespace {

using namespace packets_test;

TEST(RadioQuantise, RoundsToNearestHalvesAwayFromZero) {
  const Quantiser q{1, -100, 100, -101};
  EXPECT_EQ(quantise(q, Real(0.49999997)), 0);  // x + 0.5 would round this up in float
  EXPECT_EQ(quantise(q, Real(0.5)), 1);
  EXPECT_EQ(quantise(q, Real(-0.5)), -1);
  EXPECT_EQ(quantise(q, Real(-0.49999997)), 0);
  EXPECT_EQ(quantise(q, Real(2.5)), 3);
  EXPECT_EQ(quantise(q, Real(-2.5)), -3);
  EXPECT_EQ(quantise(q, Real(99.4)), 99);
  EXPECT_EQ(quantise(kPositionQ, Real(1.001)), 501);  // 1.001 m at 2 mm: nearest is 1.002
  EXPECT_EQ(quantise(kPositionQ, Real(-1.001)), -501);
}

TEST(RadioQuantise, SaturatesAndCountsJustBeyondTheRange) {
  const Quantiser q{1, -100, 100, -101};
  EncodeReport r;
  EXPECT_EQ(quantise(q, Real(100.49), &r), 100);  // rounds onto the edge: in range
  EXPECT_EQ(r.saturated, 0);
  EXPECT_EQ(quantise(q, Real(100.5), &r), 100);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_EQ(quantise(q, Real(-100.5), &r), -100);
  EXPECT_EQ(quantise(q, kInf, &r), 100);
  EXPECT_EQ(quantise(q, -kInf, &r), -100);
  EXPECT_EQ(quantise(q, Real(1e30), &r), 100);
  EXPECT_EQ(r.saturated, 5);
  EXPECT_EQ(r.not_finite, 0);
  EXPECT_EQ(quantise(q, kNaN, &r), -101);
  EXPECT_EQ(r.not_finite, 1);
  EXPECT_EQ(quantise(q, kNaN), -101);  // no report: still the NaN code
  EXPECT_TRUE(std::isnan(dequantise(q, -101)));
  EXPECT_EQ(quantise(kLimitQ, Real(-0.001), &r), 0);
  EXPECT_EQ(quantise(kLimitQ, Real(-0.0004), &r), 0);  // rounds to 0, not beyond
  EXPECT_EQ(r.saturated, 6);
}

TEST(RadioQuantise, EveryCodeOfEverySixteenBitFieldSurvivesTheFloat) {
  for (const Quantiser* q :
       {&kPositionQ, &kVelocityQ, &kYawQ, &kLimitQ, &kPeriodQ, &kAltitudeQ, &kDisturbanceQ}) {
    for (std::int64_t code = q->min_code; code <= q->max_code; ++code) {
      EncodeReport r;
      ASSERT_EQ(quantise(*q, dequantise(*q, code), &r), code);
      ASSERT_EQ(r.saturated, 0);
    }
    EXPECT_EQ(quantise(*q, dequantise(*q, q->not_finite_code)), q->not_finite_code);
  }
}

TEST(RadioQuantise, EveryMillisecondOfAnHourSurvivesTheFloat) {
  // The reason for the one-hour cap on trajectory times.
  for (std::int64_t ms = 0; ms <= kMaxTrajectoryTimeMs; ++ms) {
    ASSERT_EQ(quantise(kTrajectoryTimeQ, dequantise(kTrajectoryTimeQ, ms)), ms);
  }
}

TEST(RadioQuantise, ResolutionIsHalfAQuantum) {
  std::mt19937 rng(1234);
  for (const Quantiser* q : {&kPositionQ, &kVelocityQ, &kYawQ, &kLimitQ, &kPeriodQ, &kAltitudeQ,
                             &kDisturbanceQ, &kTrajectoryTimeQ}) {
    std::uniform_real_distribution<Real> value(min_value(*q), max_value(*q));
    Real worst = 0;
    for (int i = 0; i < 10000; ++i) {
      const Real x = value(rng);
      EncodeReport r;
      const Real back = dequantise(*q, quantise(*q, x, &r));
      ASSERT_EQ(r.saturated, 0) << x;
      ASSERT_LE(std::fabs(back - x), tolerance(*q, x)) << x;
      worst = std::fmax(worst, std::fabs(back - x) * q->codes_per_unit);
    }
    EXPECT_GT(worst, Real(0.45));  // the quantum is the one documented (not finer)
  }
}

}  // namespace
}  // namespace swarm::fw
