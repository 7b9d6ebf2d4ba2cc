// The pulses the stabilisation board reads: each input's offset from its neutral pulse in us, held
// inside the board's range, rounded to 1 us, neutral on a NaN; the inverse recovers the inputs to
// within the rounding.
#include "swarm/firmware/ppm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace swarm::fw {
namespace {

TEST(Ppm, InputsArePulseOffsetsFromTheNeutralPulses) {
  const PpmConfig c;  // 1 us per unit, centres 1500, thrust idle 1100, 200 us per rad/s
  const Real input[kAxes] = {-300, 120.4f, 393};
  const PpmPulses p = ppm_pulses(c, input, 0.5f);
  EXPECT_EQ(p.width_us[kPpmRoll], 1200);
  EXPECT_EQ(p.width_us[kPpmPitch], 1620);
  EXPECT_EQ(p.width_us[kPpmThrust], 1493);
  EXPECT_EQ(p.width_us[kPpmYaw], 1600);
  PpmConfig scaled = c;
  scaled.us_per_unit = 0.5f;
  EXPECT_EQ(ppm_pulses(scaled, input, 0).width_us[kPpmRoll], 1350);
}

TEST(Ppm, PulsesStayInTheBoardsRangeAndANanIsNeutral) {
  const PpmConfig c;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real wild[kAxes] = {-5000, 5000, nan};
  const PpmPulses p = ppm_pulses(c, wild, -100);
  EXPECT_EQ(p.width_us[kPpmRoll], 1000);
  EXPECT_EQ(p.width_us[kPpmPitch], 2000);
  EXPECT_EQ(p.width_us[kPpmThrust], 1100);  // idle, not full thrust
  EXPECT_EQ(p.width_us[kPpmYaw], 1000);
  const Real none[kAxes] = {0, 0, 0};
  EXPECT_EQ(ppm_pulses(c, none, nan).width_us[kPpmYaw], 1500);
}

TEST(Ppm, TheInverseRecoversTheInputsToTheRounding) {
  const PpmConfig c;
  for (int i = -300; i <= 300; i += 7) {
    const Real input[kAxes] = {Real(i) + 0.3f, Real(-i) - 0.4f, Real(i + 300)};
    const Real yaw = Real(i) / 400;
    Real back[kAxes], yaw_back = 0;
    ppm_inputs(c, ppm_pulses(c, input, yaw), back, yaw_back);
    for (int a = 0; a < kAxes; ++a) EXPECT_LE(std::fabs(back[a] - input[a]), 0.5f + 1e-4f) << i;
    EXPECT_LE(std::fabs(yaw_back - yaw), 0.5f / c.yaw_us_per_rad_s + 1e-6f) << i;
  }
}

}  // namespace
}  // namespace swarm::fw
