// The radio vehicle's link budget: acks always go, status before telemetry, telemetry at what the
// budget leaves.
#include "swarm/firmware/link_budget.hpp"

#include <gtest/gtest.h>

namespace swarm::fw {
namespace {

TEST(LinkBudget, TelemetryGetsWhatTheBudgetLeavesAfterTheStatus) {
  LinkBudgetConfig c;  // 1000 bit/s, telemetry at most 5 Hz, status every 5 s
  LinkBudget b;
  b.init(&c, 0);
  int telemetry = 0, status = 0;
  // 60 s: the fleet offers telemetry at 20 Hz and status at 5 Hz, as the vehicle loop does.
  for (std::uint32_t t = 0; t < 60000; t += 10) {
    if (t % 200 == 0 && b.admit(LinkTraffic::kStatus, 70, t)) ++status;
    if (t % 50 == 0 && b.admit(LinkTraffic::kTelemetry, 32, t)) ++telemetry;
  }
  EXPECT_EQ(status, 12);  // every 5 s, the first at once
  // 125 B/s less the status' 88 B per 5 s leaves ~107 B/s: two 50-byte telemetry packets a second.
  EXPECT_NEAR(telemetry / 60.0, 2.1, 0.15);
  EXPECT_GT(b.skipped_telemetry(), 0u);
}

TEST(LinkBudget, AcksAlwaysGoAndTheirCostComesOutOfTelemetry) {
  LinkBudgetConfig c;
  LinkBudget b;
  b.init(&c, 0);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(b.admit(LinkTraffic::kAck, 40, 0));
  // A plan's worth of acks runs a debt of at most one burst: telemetry is back (160 B of debt, then
  // 50 + 110 B, at 125 B/s) within about 2.6 s, before the bridge would call the vehicle lost.
  EXPECT_EQ(b.tokens_bytes(), -LinkBudget::kBurstBytes);
  EXPECT_FALSE(b.admit(LinkTraffic::kTelemetry, 32, 0));
  EXPECT_FALSE(b.admit(LinkTraffic::kTelemetry, 32, 2000));
  EXPECT_TRUE(b.admit(LinkTraffic::kTelemetry, 32, 2600));
}

TEST(LinkBudget, NewsGoesOutAtOnceAndTelemetryKeepsItsRate) {
  LinkBudgetConfig c;
  c.budget_bps = 100000;  // plenty: only the rates limit
  LinkBudget b;
  b.init(&c, 0);
  EXPECT_TRUE(b.admit(LinkTraffic::kStatus, 70, 0));
  EXPECT_FALSE(b.admit(LinkTraffic::kStatus, 70, 1000));
  EXPECT_TRUE(b.admit(LinkTraffic::kStatus, 70, 1000, true));  // a new mode
  EXPECT_TRUE(b.admit(LinkTraffic::kStatus, 70, 6000));
  EXPECT_TRUE(b.admit(LinkTraffic::kTelemetry, 32, 0));
  EXPECT_FALSE(b.admit(LinkTraffic::kTelemetry, 32, 100));  // 5 Hz at most
  EXPECT_TRUE(b.admit(LinkTraffic::kTelemetry, 32, 200));
  // The clock may wrap.
  b.init(&c, 0xFFFFFF00u);
  EXPECT_TRUE(b.admit(LinkTraffic::kTelemetry, 32, 0xFFFFFF00u));
  EXPECT_TRUE(b.admit(LinkTraffic::kTelemetry, 32, 0xFFFFFF00u + 200));
}

}  // namespace
}  // namespace swarm::fw
