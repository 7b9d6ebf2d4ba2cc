// Statistical tests of the vehicle simulation: the plant (nonlinear tilt, its own time constants and
// gains, thrust, gravity, drag, wind, pushes, ground), the sensor models (optical-flow velocity and
// sonar: rate, jitter, noise, quantisation, wandering bias, bad data, range, latency, determinism)
// and SimVehicle (ground truth beside the estimate). Every random quantity is drawn from fixed
// seeds, so each statistic below is a fixed number; the tolerances are set from the theoretical
// spread so that a change of the model (not of the seed) is what makes a test fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "swarm/agent/config_reader.hpp"
#include "swarm/agent/plant.hpp"
#include "swarm/agent/sensors.hpp"
#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/agent/vehicle_config.hpp"

namespace {

using swarm::agent::ConfigNode;
using swarm::agent::Environment;
using swarm::agent::Plant;
using swarm::agent::PlantConfig;
using swarm::agent::PlantInput;
using swarm::agent::PlantState;
using swarm::agent::SensorConfig;
using swarm::agent::Sensors;
using swarm::agent::SimVehicle;
using swarm::agent::Vec3;
using swarm::agent::VehicleConfig;
namespace fw = swarm::fw;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kPeriod = 0.0114;  // control period of the tricopter

const VehicleConfig& tricopter() {
  static const VehicleConfig v = swarm::agent::load_vehicle(
      std::string(SWARM_SOURCE_DIR) + "/configs/vehicles/tricopter-2015.yaml");
  return v;
}

// The tricopter's plant with the board trims removed: thrust along the body axis is then vertical
// at zero horizontal input.
PlantConfig level_plant() {
  PlantConfig c = tricopter().plant;
  c.roll_trim_rad = 0;
  c.pitch_trim_rad = 0;
  return c;
}

// Thrust input whose steady specific thrust holds altitude at the given attitude.
double hover_thrust_input(const PlantConfig& c, double roll, double pitch) {
  return c.gravity_m_s2 / (c.thrust_gain_m_s2_per_unit * std::cos(roll) * std::cos(pitch));
}

// Horizontal input that commands the given tilt on that axis (trim included).
double tilt_input(const PlantConfig& c, double tilt, double trim) {
  return (tilt - trim) / c.attitude_gain_rad_per_unit;
}

double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

struct Stats {
  double mean = 0;
  double std = 0;  // sample standard deviation
  double min = 0;
  double max = 0;
  std::size_t n = 0;
};

Stats stats(const std::vector<double>& v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double sq = 0;
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(sq / static_cast<double>(v.size() - 1)) : 0;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

double rms(const std::vector<double>& v) {
  double sq = 0;
  for (double x : v) sq += x * x;
  return v.empty() ? 0 : std::sqrt(sq / static_cast<double>(v.size()));
}

// ------------------------------------------------------------------------------------------------
// Plant
// ------------------------------------------------------------------------------------------------

TEST(Plant, HoveringWithoutTrimsStaysAtRestForTenSeconds) {
  const PlantConfig c = level_plant();
  const Vec3 start{1.0, -2.0, 1.5};
  Plant plant(c, Plant::hovering(c, start));
  PlantInput in;
  in.thrust_input = hover_thrust_input(c, 0, 0);
  const double f0 = plant.state().specific_thrust_m_s2;
  EXPECT_DOUBLE_EQ(f0, c.gravity_m_s2);
  for (int k = 0; k < 878; ++k) plant.step(in, {}, kPeriod);  // 10.0 s
  const PlantState& s = plant.state();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.position_m[i], start[i], 1e-9) << "axis " << i;
    EXPECT_NEAR(s.velocity_m_s[i], 0, 1e-10) << "axis " << i;
  }
  EXPECT_NEAR(s.roll_rad, 0, 1e-12);
  EXPECT_NEAR(s.pitch_rad, 0, 1e-12);
  EXPECT_NEAR(s.specific_thrust_m_s2, f0, 1e-9);
}

// With the board's trims the hovering state stands at the trim attitude with the thrust raised by
// 1/(cos r cos p): altitude is held exactly, while the horizontal thrust component g*tan(trim) is
// the constant disturbance the controller has to reject. Holding the input that cancels the trims
// from a level hover keeps the vehicle at rest.
TEST(Plant, HoveringWithTrimsHoldsAltitudeAndTrimIsAConstantDisturbance) {
  const PlantConfig c = tricopter().plant;
  ASSERT_NE(c.roll_trim_rad, 0);
  ASSERT_NE(c.pitch_trim_rad, 0);
  const Vec3 start{0, 0, 1.2};
  const double g = c.gravity_m_s2;
  const double rt = c.roll_trim_rad, pt = c.pitch_trim_rad;
  {
    Plant plant(c, Plant::hovering(c, start));
    EXPECT_DOUBLE_EQ(plant.state().roll_rad, rt);
    EXPECT_DOUBLE_EQ(plant.state().pitch_rad, pt);
    EXPECT_NEAR(plant.state().specific_thrust_m_s2, g / (std::cos(rt) * std::cos(pt)), 1e-12);
    PlantInput in;
    in.thrust_input = hover_thrust_input(c, rt, pt);
    const Vec3 a0 = plant.acceleration(in, {});
    EXPECT_NEAR(a0[0], g * std::tan(rt) / std::cos(pt), 1e-12);
    EXPECT_NEAR(a0[1], g * std::tan(pt), 1e-12);
    EXPECT_NEAR(a0[2], 0, 1e-12);
    for (int k = 0; k < 878; ++k) {
      plant.step(in, {}, kPeriod);
      ASSERT_NEAR(plant.state().position_m[2], start[2], 1e-9) << "step " << k;
    }
    EXPECT_NEAR(plant.state().roll_rad, rt, 1e-12);
    EXPECT_NEAR(plant.state().pitch_rad, pt, 1e-12);
    EXPECT_GT(plant.state().position_m[0], 0.5);   // drifts toward +x (roll trim > 0)
    EXPECT_LT(plant.state().position_m[1], -0.3);  // and toward -y (pitch trim < 0)
  }
  {
    PlantState level;
    level.position_m = start;
    level.specific_thrust_m_s2 = g;
    Plant plant(c, level);
    PlantInput in;
    in.x_input = tilt_input(c, 0, rt);
    in.y_input = tilt_input(c, 0, pt);
    in.thrust_input = hover_thrust_input(c, 0, 0);
    for (int k = 0; k < 878; ++k) plant.step(in, {}, kPeriod);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(plant.state().position_m[i], start[i], 1e-9) << "axis " << i;
      EXPECT_NEAR(plant.state().velocity_m_s[i], 0, 1e-10) << "axis " << i;
    }
    EXPECT_NEAR(plant.state().roll_rad, 0, 1e-15);
  }
}

// Thrust along the body axis (sin r, sin p cos r, cos p cos r): at 20 degrees the horizontal
// acceleration with altitude held is g*tan(20 deg), 4.3% above the linear model's g*(20 deg).
TEST(Plant, HeldTiltGivesNonlinearHorizontalAcceleration) {
  PlantConfig c = level_plant();
  c.drag_linear_1_s = 0;
  c.drag_quadratic_1_m = 0;
  const double g = c.gravity_m_s2;
  const double tilt = 20 * kDeg;
  Plant plant(c, Plant::hovering(c, {0, 0, 2}));
  PlantInput in;
  in.x_input = tilt_input(c, tilt, 0);
  in.thrust_input = hover_thrust_input(c, tilt, 0);
  for (int k = 0; k < 600; ++k) plant.step(in, {}, 0.01);  // 6 s: attitude and thrust settled
  EXPECT_NEAR(plant.state().roll_rad, tilt, 1e-4);
  EXPECT_NEAR(plant.state().pitch_rad, 0, 1e-15);
  const PlantState before = plant.state();
  for (int k = 0; k < 100; ++k) plant.step(in, {}, 0.01);  // 1 s
  const PlantState& after = plant.state();
  const double ax = after.velocity_m_s[0] - before.velocity_m_s[0];
  const double nonlinear = g * std::tan(tilt);
  const double linear = g * tilt;
  EXPECT_NEAR(ax, nonlinear, 0.002 * nonlinear);
  EXPECT_GT(std::fabs(ax - linear), 0.03 * nonlinear);
  EXPECT_NEAR(after.velocity_m_s[1] - before.velocity_m_s[1], 0, 1e-12);
  EXPECT_NEAR(after.velocity_m_s[2] - before.velocity_m_s[2], 0, 1e-3);

  // The full structure on an arbitrary attitude and thrust (drag off, at rest).
  const double cases[][3] = {{tilt, 0, g}, {tilt, -10 * kDeg, 12.0}, {-5 * kDeg, 30 * kDeg, 9.0}};
  for (const auto& cs : cases) {
    PlantState s;
    s.position_m = {0, 0, 1};
    s.roll_rad = cs[0];
    s.pitch_rad = cs[1];
    s.specific_thrust_m_s2 = cs[2];
    const Vec3 a = Plant(c, s).acceleration({}, {});
    const double r = cs[0], p = cs[1], f = cs[2];
    EXPECT_NEAR(a[0], f * std::sin(r), 1e-12);
    EXPECT_NEAR(a[1], f * std::sin(p) * std::cos(r), 1e-12);
    EXPECT_NEAR(a[2], f * std::cos(p) * std::cos(r) - g, 1e-12);
  }
  // Thrust not raised for the tilt: the vehicle sinks by g*(1 - cos 20 deg) = 0.59 m/s^2.
  PlantState s;
  s.roll_rad = tilt;
  s.specific_thrust_m_s2 = g;
  EXPECT_NEAR(Plant(c, s).acceleration({}, {})[2], -g * (1 - std::cos(tilt)), 1e-12);
}

TEST(Plant, TiltCommandIsClampedAtMaxTilt) {
  const PlantConfig c = level_plant();
  EXPECT_NEAR(c.max_tilt_rad, 35 * kDeg, 1e-12);
  Plant plant(c, Plant::hovering(c, {0, 0, 5}));
  PlantInput in;
  in.x_input = tilt_input(c, 60 * kDeg, 0);
  in.y_input = -tilt_input(c, 60 * kDeg, 0);
  in.thrust_input = hover_thrust_input(c, 0, 0);
  for (int k = 0; k < 1000; ++k) plant.step(in, {}, 0.01);
  EXPECT_NEAR(plant.state().roll_rad, c.max_tilt_rad, 1e-5);
  EXPECT_NEAR(plant.state().pitch_rad, -c.max_tilt_rad, 1e-5);
}

// Attitude, thrust and yaw rate follow first-order lags: 63.2% of a step after one time constant,
// with the plant's own (configured) time constants, not the identified ones.
TEST(Plant, AttitudeThrustAndYawFollowTheirConfiguredTimeConstants) {
  const PlantConfig c = tricopter().plant;
  const double tau = c.attitude_time_constant_s;
  const double rt = c.roll_trim_rad, pt = c.pitch_trim_rad;
  Plant plant(c, Plant::hovering(c, {0, 0, 3}));
  PlantInput in;
  in.x_input = tilt_input(c, rt + 0.1, rt);
  in.y_input = tilt_input(c, pt - 0.05, pt);
  in.thrust_input = hover_thrust_input(c, rt, pt);
  const double expected[] = {1 - std::exp(-1.0), 1 - std::exp(-2.0), 1 - std::exp(-3.0)};
  for (int n = 0; n < 3; ++n) {
    for (int k = 0; k < 100; ++k) plant.step(in, {}, tau / 100);
    EXPECT_NEAR((plant.state().roll_rad - rt) / 0.1, expected[n], 1e-6) << (n + 1) << " tau";
    EXPECT_NEAR((plant.state().pitch_rad - pt) / -0.05, expected[n], 1e-6) << (n + 1) << " tau";
  }

  const double tau_f = c.thrust_time_constant_s;
  Plant thrust(c, Plant::hovering(c, {0, 0, 3}));
  const double f0 = thrust.state().specific_thrust_m_s2;
  PlantInput up;
  up.thrust_input = (f0 + 2.0) / c.thrust_gain_m_s2_per_unit;
  for (int k = 0; k < 100; ++k) thrust.step(up, {}, tau_f / 100);
  EXPECT_NEAR((thrust.state().specific_thrust_m_s2 - f0) / 2.0, expected[0], 1e-6);
  for (int k = 0; k < 1000; ++k) thrust.step(up, {}, tau_f / 100);
  EXPECT_NEAR(thrust.state().specific_thrust_m_s2, f0 + 2.0, 1e-4);  // steady state: gain * input

  Plant yaw(c, Plant::hovering(c, {0, 0, 3}));
  PlantInput turn;
  turn.thrust_input = hover_thrust_input(c, rt, pt);
  turn.yaw_rate_rad_s = 1.0;
  for (int k = 0; k < 100; ++k) yaw.step(turn, {}, c.yaw_time_constant_s / 100);
  EXPECT_NEAR(yaw.state().yaw_rate_rad_s, expected[0], 1e-6);
}

TEST(Plant, DragIsLinearPlusQuadraticInAirVelocity) {
  const PlantConfig c = level_plant();
  ASSERT_GT(c.drag_linear_1_s, 0);
  ASSERT_GT(c.drag_quadratic_1_m, 0);
  const Vec3 velocities[] = {{0, 0, 0}, {0.3, 0, 0}, {-1.0, 0.5, 0.2}, {2.0, -1.5, -0.7}};
  const Vec3 winds[] = {{0, 0, 0}, {1.0, -0.5, 0}, {-0.4, 0.8, 0.3}};
  for (const Vec3& v : velocities) {
    for (const Vec3& w : winds) {
      PlantState s = Plant::hovering(c, {0, 0, 1});
      s.velocity_m_s = v;
      const Vec3 a = Plant(c, s).acceleration({}, Environment{w, {0, 0, 0}});
      const Vec3 air{v[0] - w[0], v[1] - w[1], v[2] - w[2]};
      const double k = c.drag_linear_1_s + c.drag_quadratic_1_m * norm(air);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], -k * air[i], 1e-12);
    }
  }
}

// In a constant wind a level vehicle is blown along: it accelerates toward the wind velocity,
// along the wind direction, and approaches it without overshoot.
TEST(Plant, ConstantWindAcceleratesVehicleTowardWindVelocity) {
  const PlantConfig c = level_plant();
  const Vec3 wind{1.0, -0.5, 0};
  const Environment env{wind, {0, 0, 0}};
  Plant plant(c, Plant::hovering(c, {0, 0, 1.5}));
  PlantInput in;
  in.thrust_input = hover_thrust_input(c, 0, 0);
  const Vec3 a0 = plant.acceleration(in, env);
  const double k0 = c.drag_linear_1_s + c.drag_quadratic_1_m * norm(wind);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a0[i], k0 * wind[i], 1e-12);
  auto gap = [&] {
    const Vec3& v = plant.state().velocity_m_s;
    return norm({v[0] - wind[0], v[1] - wind[1], v[2] - wind[2]});
  };
  double prev = gap();
  for (int k = 0; k < 5264; ++k) {  // 60 s
    plant.step(in, env, kPeriod);
    const Vec3& v = plant.state().velocity_m_s;
    const double now = gap();
    ASSERT_LT(now, prev) << "step " << k;
    prev = now;
    ASSERT_NEAR(v[0] * wind[1] - v[1] * wind[0], 0, 1e-12);  // along the wind
    ASSERT_LE(v[0], wind[0]);                                 // never faster than the air
    ASSERT_NEAR(v[2], 0, 1e-12);
  }
  EXPECT_LT(gap(), 0.005);
  EXPECT_NEAR(plant.state().position_m[2], 1.5, 1e-9);
  // Half of the wind speed is reached after 5/(drag_linear + ...) seconds, not instantly: check
  // the first second covers less than the wind would.
  Plant early(c, Plant::hovering(c, {0, 0, 1.5}));
  for (int k = 0; k < 88; ++k) early.step(in, env, kPeriod);
  EXPECT_GT(early.state().velocity_m_s[0], 0.2);
  EXPECT_LT(early.state().velocity_m_s[0], 0.4);
}

// A push is an acceleration added only while it acts (the experiment's wind model switches it on
// for its window): the push-free and pushed runs agree before, differ by exactly the push during,
// and keep the gained velocity (drag off) but no further acceleration after.
TEST(Plant, PushAddsItsAccelerationOnlyDuringItsWindow) {
  PlantConfig c = level_plant();
  c.drag_linear_1_s = 0;
  c.drag_quadratic_1_m = 0;
  const Vec3 push{0.5, -2.0, 0.3};
  const int first = 88, last = 88 + 26;  // steps [1.003 s, 1.30 s): 26 steps
  Plant calm(c, Plant::hovering(c, {0, 0, 1}));
  Plant pushed(c, Plant::hovering(c, {0, 0, 1}));
  PlantInput in;
  in.thrust_input = hover_thrust_input(c, 0, 0);
  for (int k = 0; k < 300; ++k) {
    const bool active = k >= first && k < last;
    const Environment env{{0, 0, 0}, active ? push : Vec3{0, 0, 0}};
    const Vec3 da = [&] {
      const Vec3 a = pushed.acceleration(in, env), b = calm.acceleration(in, {});
      return Vec3{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    }();
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(da[i], active ? push[i] : 0.0, 1e-12) << k;
    calm.step(in, {}, kPeriod);
    pushed.step(in, env, kPeriod);
    const PlantState& p = pushed.state();
    const PlantState& q = calm.state();
    if (k < first) {
      for (int i = 0; i < 3; ++i) ASSERT_EQ(p.velocity_m_s[i], q.velocity_m_s[i]) << k;
    } else {
      const int n = std::min(k + 1, last) - first;
      for (int i = 0; i < 3; ++i) {
        ASSERT_NEAR(p.velocity_m_s[i] - q.velocity_m_s[i], push[i] * n * kPeriod, 1e-9) << k;
      }
    }
  }
  // After the window the position difference grows linearly with the gained velocity.
  EXPECT_NEAR(pushed.state().position_m[1] - calm.state().position_m[1],
              push[1] * (last - first) * kPeriod * ((last - first) * kPeriod / 2 + (300 - last) * kPeriod),
              1e-6);
}

TEST(Plant, GroundStopsAFallWithoutThrust) {
  const PlantConfig c = tricopter().plant;
  Plant plant(c, Plant::hovering(c, {0.3, 0.2, 0.5}));
  PlantInput off;  // zero thrust
  double contact = -1;
  for (int k = 1; k <= 264; ++k) {  // 3 s
    plant.step(off, {}, kPeriod);
    const PlantState& s = plant.state();
    ASSERT_GE(s.position_m[2], 0.0) << "step " << k;
    if (contact < 0 && s.position_m[2] == 0) contact = k * kPeriod;
    if (contact >= 0) {
      ASSERT_EQ(s.position_m[2], 0.0) << "bounced at step " << k;
      for (int i = 0; i < 3; ++i) ASSERT_EQ(s.velocity_m_s[i], 0.0) << "step " << k;
    }
  }
  // Free fall from 0.5 m takes 0.32 s; the thrust decays with its lag, so somewhat longer.
  EXPECT_GT(contact, std::sqrt(2 * 0.5 / c.gravity_m_s2));
  EXPECT_LT(contact, 1.0);
  EXPECT_NEAR(plant.state().specific_thrust_m_s2, 0, 1e-3);
  // The ground holds it only until thrust lifts it again.
  PlantInput lift;
  lift.thrust_input = 1.2 * hover_thrust_input(c, c.roll_trim_rad, c.pitch_trim_rad);
  for (int k = 0; k < 88; ++k) plant.step(lift, {}, kPeriod);
  EXPECT_GT(plant.state().position_m[2], 0.01);
}

// The plant is not the controller's model: its numbers are the identified ones (from model:) times
// the offsets of plant:.
TEST(VehicleConfig, PlantDiffersFromIdentifiedModelByConfiguredScales) {
  const VehicleConfig& v = tricopter();
  const PlantConfig& p = v.plant;
  // The identified values (computed by the loader in float, the core's Real: ~1e-7 relative).
  const double T = kPeriod;
  EXPECT_NEAR(v.core.period_s, T, 1e-9);
  const double p1 = v.core.horizontal.lag_pole, p2 = v.core.horizontal.input_gain;
  const double p3 = v.core.altitude.lag_pole, p4 = v.core.altitude.input_gain;
  EXPECT_NEAR(p1, 0.9799, 1e-6);
  EXPECT_NEAR(p3, 0.9519, 1e-6);
  const double tau_att = -T / std::log(p1), tau_thrust = -T / std::log(p3);
  const double accel_gain = p2 / (1 - p1), thrust_gain = p4 / (1 - p3);
  EXPECT_NEAR(tau_att, 0.5614, 1e-3);
  EXPECT_NEAR(tau_thrust, 0.2313, 1e-3);
  EXPECT_DOUBLE_EQ(p.gravity_m_s2, 9.81);
  EXPECT_NEAR(-v.core.altitude.accel_offset_m_s2, 9.8, 1e-6);  // the model's gravity differs
  EXPECT_NEAR(p.attitude_time_constant_s / tau_att, 1.15, 1e-6);
  // Tilt per unit: true small-angle acceleration per unit (g * gain) is 0.9 x the identified one.
  EXPECT_NEAR(p.gravity_m_s2 * p.attitude_gain_rad_per_unit / accel_gain, 0.9, 1e-6);
  EXPECT_NEAR(p.thrust_time_constant_s / tau_thrust, 1.1, 1e-6);
  EXPECT_NEAR(p.thrust_gain_m_s2_per_unit / thrust_gain, 0.96, 1e-6);
  EXPECT_NEAR(p.roll_trim_rad, 0.4 * kDeg, 1e-12);
  EXPECT_NEAR(p.pitch_trim_rad, -0.3 * kDeg, 1e-12);
  EXPECT_NEAR(p.max_tilt_rad, 35 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(p.drag_linear_1_s, 0.2);
  EXPECT_DOUBLE_EQ(p.drag_quadratic_1_m, 0.1);

  // Against a vehicle with every plant key at its default (the identified model, scales 1): the
  // ratios are exactly the scales of the file.
  const VehicleConfig identified =
      swarm::agent::read_vehicle(ConfigNode::load_string("name: x\n", "identified.yaml"));
  const PlantConfig& q = identified.plant;
  EXPECT_NEAR(q.attitude_time_constant_s, tau_att, 1e-6 * tau_att);
  EXPECT_NEAR(q.thrust_gain_m_s2_per_unit, thrust_gain, 1e-6 * thrust_gain);
  EXPECT_NEAR(p.attitude_time_constant_s / q.attitude_time_constant_s, 1.15, 1e-12);
  EXPECT_NEAR(p.attitude_gain_rad_per_unit / q.attitude_gain_rad_per_unit, 0.9, 1e-12);
  EXPECT_NEAR(p.thrust_time_constant_s / q.thrust_time_constant_s, 1.1, 1e-12);
  EXPECT_NEAR(p.thrust_gain_m_s2_per_unit / q.thrust_gain_m_s2_per_unit, 0.96, 1e-12);
  EXPECT_EQ(q.roll_trim_rad, 0);
  EXPECT_EQ(q.pitch_trim_rad, 0);

  // Other offsets are taken as given.
  const VehicleConfig other = swarm::agent::read_vehicle(ConfigNode::load_string(
      "plant:\n  attitude_time_constant_scale: 2.0\n  attitude_gain_scale: 0.5\n"
      "  thrust_time_constant_scale: 3.0\n  thrust_gain_scale: 1.25\n  gravity_m_s2: 9.5\n"
      "  roll_trim_deg: -2\n  pitch_trim_deg: 1.5\n",
      "other.yaml"));
  const PlantConfig& o = other.plant;
  EXPECT_NEAR(o.attitude_time_constant_s, 2.0 * q.attitude_time_constant_s, 1e-12);
  EXPECT_NEAR(o.gravity_m_s2 * o.attitude_gain_rad_per_unit,
              0.5 * q.gravity_m_s2 * q.attitude_gain_rad_per_unit, 1e-15);
  EXPECT_NEAR(o.thrust_time_constant_s, 3.0 * q.thrust_time_constant_s, 1e-12);
  EXPECT_NEAR(o.thrust_gain_m_s2_per_unit, 1.25 * q.thrust_gain_m_s2_per_unit, 1e-15);
  EXPECT_NEAR(o.roll_trim_rad, -2 * kDeg, 1e-12);
  EXPECT_NEAR(o.pitch_trim_rad, 1.5 * kDeg, 1e-12);

  // The sensors section matches the documented defaults.
  const SensorConfig& s = v.sensors;
  EXPECT_DOUBLE_EQ(s.flow.rate_hz, 70);
  EXPECT_DOUBLE_EQ(s.flow.noise_std_m_s, 0.05);
  EXPECT_DOUBLE_EQ(s.flow.bias_std_m_s, 0.0017);
  EXPECT_DOUBLE_EQ(s.flow.latency_min_s, 0.005);
  EXPECT_DOUBLE_EQ(s.flow.latency_max_s, 0.010);
  EXPECT_DOUBLE_EQ(s.sonar.rate_hz, 20);
  EXPECT_DOUBLE_EQ(s.sonar.noise_std_m, 0.01);
  EXPECT_DOUBLE_EQ(s.sonar.min_range_m, 0.3);
  EXPECT_DOUBLE_EQ(s.sonar.max_range_m, 4.0);
  EXPECT_DOUBLE_EQ(s.noise_scale, 1.0);
}

// ------------------------------------------------------------------------------------------------
// Sensors
// ------------------------------------------------------------------------------------------------

struct Delivered {
  double t;
  fw::SensorSample s;
};

PlantState at_rest(double z) {
  PlantState s;
  s.position_m = {0, 0, z};
  return s;
}

// Feeds truth(t) every dt for `duration` (observe, then collect) and returns every step at which
// something arrived.
std::vector<Delivered> drive(Sensors& sensors, double dt, double duration,
                             const std::function<PlantState(double)>& truth) {
  std::vector<Delivered> out;
  const long steps = std::lround(duration / dt);
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    sensors.observe(t, truth(t));
    const fw::SensorSample s = sensors.collect(t);
    if (s.flow_fresh || s.sonar_fresh) out.push_back({t, s});
  }
  return out;
}

std::vector<double> flow_values(const std::vector<Delivered>& d, int axis) {
  std::vector<double> v;
  for (const Delivered& x : d) {
    if (x.s.flow_fresh) v.push_back(x.s.flow_velocity_m_s[axis]);
  }
  return v;
}

std::vector<double> sonar_values(const std::vector<Delivered>& d) {
  std::vector<double> v;
  for (const Delivered& x : d) {
    if (x.s.sonar_fresh) v.push_back(x.s.sonar_altitude_m);
  }
  return v;
}

std::vector<double> arrival_intervals(const std::vector<Delivered>& d, bool flow) {
  std::vector<double> v;
  double last = -1;
  for (const Delivered& x : d) {
    if (!(flow ? x.s.flow_fresh : x.s.sonar_fresh)) continue;
    if (last >= 0) v.push_back(x.t - last);
    last = x.t;
  }
  return v;
}

// No white noise, no bias, no quantisation: the samples are the (delayed) truth. Tiny but positive
// stds, since std::normal_distribution requires a positive standard deviation.
SensorConfig quiet_sensors() {
  SensorConfig c = tricopter().sensors;
  c.flow.noise_std_m_s = 1e-12;
  c.flow.bias_std_m_s = 1e-12;
  c.flow.quantum_m_s = 0;
  c.sonar.noise_std_m = 1e-12;
  c.sonar.quantum_m = 0;
  return c;
}

TEST(Sensors, FlowAboutSeventyHertzSonarTwentyHertzOverOneMinute) {
  Sensors sensors(tricopter().sensors, 1);
  const auto d = drive(sensors, kPeriod, 60.0, [](double) { return at_rest(1.5); });
  const double flow_hz = static_cast<double>(flow_values(d, 0).size()) / 60.0;
  const double sonar_hz = static_cast<double>(sonar_values(d).size()) / 60.0;
  const auto& n = sensors.counters();
  std::printf("  delivered: flow %.2f Hz, sonar %.2f Hz; taken: flow %llu, sonar %llu; superseded %llu\n",
              flow_hz, sonar_hz, static_cast<unsigned long long>(n.flow_samples),
              static_cast<unsigned long long>(n.sonar_samples),
              static_cast<unsigned long long>(n.superseded));
  // Taken: the mean interval is exactly 1/rate (symmetric jitter), +-4 samples (1 sigma) per minute.
  EXPECT_NEAR(static_cast<double>(n.flow_samples), 70 * 60.0, 20);
  EXPECT_NEAR(static_cast<double>(n.sonar_samples), 20 * 60.0, 3);
  // Delivered at the 87.7 Hz control rate: a few flow samples share a step with a newer one.
  EXPECT_NEAR(flow_hz, 70, 2.5);
  EXPECT_NEAR(sonar_hz, 20, 0.1);
  const auto delivered = static_cast<std::uint64_t>(flow_values(d, 0).size() + sonar_values(d).size());
  const std::uint64_t taken = n.flow_samples + n.sonar_samples;
  EXPECT_LE(delivered + n.superseded, taken);
  EXPECT_GE(delivered + n.superseded + 2, taken);  // at most one of each still in flight
}

// Intervals resolved on a 0.1 ms grid: the sample instants vary by +-10% (flow) / +-5% (sonar)
// of the period and the latency adds a further +-5 ms to the arrival intervals.
TEST(Sensors, SampleIntervalsJitter) {
  const double grid = 1e-4;
  const auto rest = [](double) { return at_rest(1.5); };
  {
    Sensors sensors(tricopter().sensors, 2);
    const Stats flow = stats(arrival_intervals(drive(sensors, grid, 3.0, rest), true));
    std::printf("  flow arrival intervals: mean %.3f ms std %.3f ms [%.1f, %.1f] ms\n",
                flow.mean * 1e3, flow.std * 1e3, flow.min * 1e3, flow.max * 1e3);
    EXPECT_NEAR(flow.mean, 1 / 70.0, 0.0005);
    // sqrt(0.825^2 + 2.04^2) ms: interval jitter and latency difference.
    EXPECT_GT(flow.std, 0.0015);
    EXPECT_LT(flow.std, 0.0030);
  }
  SensorConfig fixed_latency = tricopter().sensors;
  fixed_latency.flow.latency_min_s = fixed_latency.flow.latency_max_s = 0.0075;
  fixed_latency.sonar.latency_min_s = fixed_latency.sonar.latency_max_s = 0.0075;
  {
    Sensors sensors(fixed_latency, 3);
    const auto d = drive(sensors, grid, 10.0, rest);
    const Stats flow = stats(arrival_intervals(d, true));
    const Stats sonar = stats(arrival_intervals(d, false));
    std::printf("  sample intervals: flow std %.3f ms [%.2f, %.2f]; sonar std %.3f ms [%.2f, %.2f]\n",
                flow.std * 1e3, flow.min * 1e3, flow.max * 1e3, sonar.std * 1e3, sonar.min * 1e3,
                sonar.max * 1e3);
    const double pf = 1 / 70.0, ps = 1 / 20.0;
    EXPECT_NEAR(flow.std, pf * 0.1 / std::sqrt(3.0), 0.15 * pf * 0.1 / std::sqrt(3.0));
    EXPECT_GE(flow.min, 0.9 * pf - grid - 1e-9);
    EXPECT_LE(flow.max, 1.1 * pf + grid + 1e-9);
    EXPECT_LT(flow.min, 0.92 * pf);  // the whole +-10% is used
    EXPECT_GT(flow.max, 1.08 * pf);
    EXPECT_NEAR(sonar.std, ps * 0.05 / std::sqrt(3.0), 0.25 * ps * 0.05 / std::sqrt(3.0));
    EXPECT_GE(sonar.min, 0.95 * ps - grid - 1e-9);
    EXPECT_LE(sonar.max, 1.05 * ps + grid + 1e-9);
  }
  {
    // Control: without jitter and latency spread the intervals are equal (to the grid).
    SensorConfig none = fixed_latency;
    none.flow.jitter_fraction = 0;
    none.sonar.jitter_fraction = 0;
    Sensors sensors(none, 4);
    const Stats flow = stats(arrival_intervals(drive(sensors, grid, 3.0, rest), true));
    EXPECT_LE(flow.max - flow.min, grid + 1e-9);
  }
}

TEST(Sensors, FlowNoiseStdIsFiveCentimetresPerSecondAtRest) {
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    Sensors sensors(tricopter().sensors, seed);
    const auto d = drive(sensors, kPeriod, 60.0, [](double) { return at_rest(1.5); });
    for (int axis = 0; axis < 2; ++axis) {
      const Stats s = stats(flow_values(d, axis));
      std::printf("  seed %llu axis %d: %zu samples, mean %+.5f m/s, std %.5f m/s\n",
                  static_cast<unsigned long long>(seed), axis, s.n, s.mean, s.std);
      EXPECT_NEAR(s.std, 0.05, 0.005);  // 10%; the sampling error is ~1.1%
      EXPECT_GT(s.n, 4000u);
    }
  }
  // noise_scale multiplies it.
  SensorConfig loud = tricopter().sensors;
  loud.noise_scale = 2;
  Sensors sensors(loud, 11);
  const auto d = drive(sensors, kPeriod, 60.0, [](double) { return at_rest(1.5); });
  EXPECT_NEAR(stats(flow_values(d, 0)).std, 0.10, 0.01);
  EXPECT_NEAR(stats(sonar_values(d)).std, 0.02, 0.002);
}

bool multiple_of(double v, double q) {
  const double n = v / q;
  return std::fabs(n - std::round(n)) < 1e-3;
}

TEST(Sensors, ReadingsAreQuantised) {
  const auto moving = [](double t) {
    PlantState s;
    s.position_m = {0.2 * t, -0.1 * t, 0.5 + 0.05 * t};
    s.velocity_m_s = {0.2, -0.1, 0.05};
    return s;
  };
  Sensors sensors(tricopter().sensors, 21);
  const auto d = drive(sensors, kPeriod, 30.0, moving);
  std::size_t flow = 0, sonar = 0;
  for (const Delivered& x : d) {
    if (x.s.flow_fresh) {
      ++flow;
      for (int axis = 0; axis < 2; ++axis) {
        ASSERT_TRUE(multiple_of(x.s.flow_velocity_m_s[axis], 0.005)) << x.s.flow_velocity_m_s[axis];
      }
    }
    if (x.s.sonar_fresh) {
      ++sonar;
      ASSERT_TRUE(multiple_of(x.s.sonar_altitude_m, 0.001)) << x.s.sonar_altitude_m;
    }
  }
  EXPECT_GT(flow, 2000u);
  EXPECT_GT(sonar, 500u);
  // Control: without quantisation hardly any reading is such a multiple.
  SensorConfig fine = tricopter().sensors;
  fine.flow.quantum_m_s = 0;
  fine.sonar.quantum_m = 0;
  Sensors raw(fine, 21);
  const auto r = drive(raw, kPeriod, 30.0, moving);
  std::size_t on_grid = 0, total = 0;
  for (const Delivered& x : r) {
    if (!x.s.flow_fresh) continue;
    ++total;
    if (multiple_of(x.s.flow_velocity_m_s[0], 0.005)) ++on_grid;
  }
  EXPECT_LT(static_cast<double>(on_grid), 0.05 * static_cast<double>(total));
}

// A first-order Gauss-Markov bias of std 0.0017 m/s and correlation time 120 s: held over a minute
// it alone drifts the dead-reckoned position by ~10 cm.
TEST(Sensors, FlowBiasDriftsDeadReckoningByAboutTenCentimetresPerMinute) {
  std::vector<double> drift_quiet, drift_noisy, bias_start, bias_end, bias_change;
  int above_5cm = 0;
  for (std::uint64_t seed = 100; seed < 150; ++seed) {
    SensorConfig only_bias = quiet_sensors();
    only_bias.flow.bias_std_m_s = tricopter().sensors.flow.bias_std_m_s;
    Sensors quiet(only_bias, seed);
    const std::array<double, 2> b0 = quiet.flow_bias();
    std::array<double, 2> bias_sum{0, 0};
    int n = 0;
    const auto d = drive(quiet, kPeriod, 60.0, [&](double) {
      const std::array<double, 2> b = quiet.flow_bias();
      bias_sum[0] += b[0];
      bias_sum[1] += b[1];
      ++n;
      return at_rest(1.5);
    });
    const std::array<double, 2> b1 = quiet.flow_bias();
    Sensors noisy(tricopter().sensors, seed);
    const auto dn = drive(noisy, kPeriod, 60.0, [](double) { return at_rest(1.5); });
    for (int axis = 0; axis < 2; ++axis) {
      const double mean_flow = stats(flow_values(d, axis)).mean;
      // The samples carry the sensor's bias (averaged over the minute).
      EXPECT_NEAR(mean_flow, bias_sum[axis] / n, 1e-4) << "seed " << seed;
      drift_quiet.push_back(mean_flow * 60.0);
      drift_noisy.push_back(stats(flow_values(dn, axis)).mean * 60.0);
      if (std::fabs(mean_flow * 60.0) > 0.05) ++above_5cm;
      bias_start.push_back(b0[axis]);
      bias_end.push_back(b1[axis]);
      bias_change.push_back(b1[axis] - b0[axis]);
    }
  }
  const double q = rms(drift_quiet), nz = rms(drift_noisy);
  std::printf("  RMS drift per minute over 50 seeds x 2 axes: bias only %.3f m, with noise %.3f m; "
              "|drift| > 5 cm on %d of 100\n", q, nz, above_5cm);
  std::printf("  bias RMS at start %.5f, after 60 s %.5f, change over 60 s %.5f m/s\n",
              rms(bias_start), rms(bias_end), rms(bias_change));
  EXPECT_GT(q, 0.05);
  EXPECT_LT(q, 0.20);
  EXPECT_GT(nz, 0.05);
  EXPECT_LT(nz, 0.20);
  EXPECT_GT(above_5cm, 40);  // non-zero for a typical seed, not for a few
  // Stationary std 0.0017 m/s; over 60 s it wanders by 0.0017*sqrt(2(1-exp(-0.5))) = 0.0015.
  EXPECT_NEAR(rms(bias_start), 0.0017, 0.0005);
  EXPECT_NEAR(rms(bias_end), 0.0017, 0.0005);
  EXPECT_GT(rms(bias_change), 0.0009);
  EXPECT_LT(rms(bias_change), 0.0021);
}

// A ramp in the truth turns every sample into a time stamp (value / slope = the instant it was
// taken); on a 0.1 ms grid the arrival minus that instant is the latency: 5-10 ms.
TEST(Sensors, MeasurementLatencyIsFiveToTenMilliseconds) {
  const double grid = 1e-4;
  const double slope_v = 0.2, slope_z = 0.5;  // m/s per s, m per s
  Sensors sensors(quiet_sensors(), 31);
  const auto d = drive(sensors, grid, 2.0, [&](double t) {
    PlantState s;
    s.position_m = {0, 0, 1.0 + slope_z * t};
    s.velocity_m_s = {slope_v * t, -slope_v * t, 0};
    return s;
  });
  std::vector<double> flow_latency, sonar_latency;
  for (const Delivered& x : d) {
    if (x.s.flow_fresh) {
      const double taken = x.s.flow_velocity_m_s[0] / slope_v;
      EXPECT_NEAR(-x.s.flow_velocity_m_s[1] / slope_v, taken, 1e-5);
      if (taken > 0.001) flow_latency.push_back(x.t - taken);
    }
    if (x.s.sonar_fresh) {
      const double taken = (x.s.sonar_altitude_m - 1.0) / slope_z;
      if (taken > 0.001) sonar_latency.push_back(x.t - taken);
    }
  }
  const Stats f = stats(flow_latency), s = stats(sonar_latency);
  std::printf("  flow latency: %zu samples, mean %.2f ms [%.2f, %.2f]; sonar: %zu, mean %.2f ms "
              "[%.2f, %.2f]\n", f.n, f.mean * 1e3, f.min * 1e3, f.max * 1e3, s.n, s.mean * 1e3,
              s.min * 1e3, s.max * 1e3);
  ASSERT_GT(f.n, 130u);
  ASSERT_GT(s.n, 35u);
  EXPECT_GE(f.min, 0.005 - 1e-5);
  EXPECT_LE(f.max, 0.010 + grid + 1e-5);
  EXPECT_NEAR(f.mean, 0.0075 + grid / 2, 0.0006);  // uniform: std of the mean 0.12 ms
  EXPECT_LT(f.min, 0.0055);
  EXPECT_GT(f.max, 0.0095);
  EXPECT_GE(s.min, 0.005 - 1e-5);
  EXPECT_LE(s.max, 0.010 + grid + 1e-5);  // sonar reading float: 1e-7 m -> 0.2 us
}

// A velocity step shows up 5-10 ms after it happened: nothing of it earlier than 5 ms, nothing of
// the old velocity later than 10 ms.
TEST(Sensors, VelocityStepShowsUpFiveToTenMillisecondsLater) {
  const double grid = 1e-4;
  const double half = 0.1;  // square wave 0 / 0.3 m/s, edges every 0.1 s
  const auto edge_value = [&](double t) {
    return static_cast<long>(std::floor(t / half + 1e-9)) % 2 == 1 ? 0.3 : 0.0;
  };
  Sensors sensors(quiet_sensors(), 41);
  const auto d = drive(sensors, grid, 4.0, [&](double t) {
    PlantState s;
    s.position_m = {0, 0, 1};
    s.velocity_m_s = {edge_value(t), 0, 0};
    return s;
  });
  int before_checked = 0, after_checked = 0;
  std::vector<double> first_seen;
  double last_edge_seen = -1;
  for (const Delivered& x : d) {
    if (!x.s.flow_fresh) continue;
    const double v = x.s.flow_velocity_m_s[0];
    const double edge = std::floor(x.t / half + 1e-9) * half;  // the latest edge at or before t
    if (edge <= 0) continue;
    const double old_value = edge_value(edge - half / 2), new_value = edge_value(edge + half / 2);
    const double since = x.t - edge;
    if (since < 0.005 - 2 * grid) {
      EXPECT_NEAR(v, old_value, 1e-6) << "new value " << since * 1e3 << " ms after the edge";
      ++before_checked;
    } else if (since > 0.010 + 2 * grid) {
      EXPECT_NEAR(v, new_value, 1e-6) << "old value " << since * 1e3 << " ms after the edge";
      ++after_checked;
    }
    if (std::fabs(v - new_value) < 1e-6 && last_edge_seen != edge) {
      first_seen.push_back(since);
      last_edge_seen = edge;
    }
  }
  const Stats s = stats(first_seen);
  std::printf("  step first seen after %.2f ms on average [%.2f, %.2f] over %zu edges\n",
              s.mean * 1e3, s.min * 1e3, s.max * 1e3, s.n);
  EXPECT_GT(before_checked, 5);
  EXPECT_GT(after_checked, 200);
  EXPECT_GE(s.n, 38u);
  EXPECT_GE(s.min, 0.005 - 2 * grid);
  EXPECT_LE(s.max, 0.010 + 1.1 / 70.0 + 2 * grid);  // latency plus the wait for the next sample
}

TEST(Sensors, FlowIsGarbageAboveReliableSpeedOnly) {
  const auto moving = [](double vx, double vy) {
    return [vx, vy](double t) {
      PlantState s;
      s.position_m = {vx * t, vy * t, 1.5};
      s.velocity_m_s = {vx, vy, 0};
      return s;
    };
  };
  {
    Sensors sensors(tricopter().sensors, 51);
    const auto d = drive(sensors, kPeriod, 60.0, moving(0.45, -0.45));
    EXPECT_EQ(sensors.counters().flow_garbage, 0u);
    for (const Delivered& x : d) {
      if (!x.s.flow_fresh) continue;
      ASSERT_TRUE(std::isfinite(x.s.flow_velocity_m_s[0]));
      ASSERT_TRUE(std::isfinite(x.s.flow_velocity_m_s[1]));
      ASSERT_NEAR(x.s.flow_velocity_m_s[0], 0.45, 0.3);
      ASSERT_NEAR(x.s.flow_velocity_m_s[1], -0.45, 0.3);
    }
  }
  std::uint64_t seed = 52;
  for (const double v : {0.55, 0.8, -1.2}) {
    Sensors sensors(tricopter().sensors, seed++);
    const auto d = drive(sensors, kPeriod, 60.0, moving(v, 0.2));
    std::size_t bad = 0, nan = 0, total = 0;
    for (const Delivered& x : d) {
      if (!x.s.flow_fresh) continue;
      ++total;
      const double fx = x.s.flow_velocity_m_s[0];
      if (std::isnan(fx)) ++nan;
      if (!std::isfinite(fx) || std::fabs(fx - v) > 0.3) ++bad;
      ASSERT_NEAR(x.s.flow_velocity_m_s[1], 0.2, 0.3);  // the slow axis stays good
    }
    const auto& n = sensors.counters();
    const double garbage_share =
        static_cast<double>(n.flow_garbage) / static_cast<double>(n.flow_samples);
    const double bad_share = static_cast<double>(bad) / static_cast<double>(total);
    std::printf("  vx %.2f m/s: garbage counted %.3f of samples; delivered bad %.3f, NaN %.3f\n", v,
                garbage_share, bad_share,
                static_cast<double>(nan) / static_cast<double>(total));
    EXPECT_NEAR(garbage_share, 0.5, 0.04);
    // Half of the garbage is NaN; of the wild values (uniform in +-3|v|) most are off by > 0.3 m/s.
    EXPECT_NEAR(static_cast<double>(nan) / static_cast<double>(total), 0.25, 0.04);
    EXPECT_GT(bad_share, 0.35);
    EXPECT_LT(bad_share, 0.55);
  }
}

TEST(Sensors, SonarNoiseAndRange) {
  const auto hold = [](double z) { return [z](double) { return at_rest(z); }; };
  {
    Sensors sensors(tricopter().sensors, 61);
    const auto d = drive(sensors, kPeriod, 60.0, hold(1.5));
    const Stats s = stats(sonar_values(d));
    std::printf("  sonar at 1.5 m: %zu samples, mean %.4f m, std %.4f m\n", s.n, s.mean, s.std);
    EXPECT_NEAR(s.std, 0.01, 0.001);
    EXPECT_NEAR(s.mean, 1.5, 0.0015);  // no bias: 5 sigma of the mean
    EXPECT_EQ(sensors.counters().sonar_out_of_range, 0u);
  }
  // Below the range the echo returns at once and it reads short; beyond it there is no echo.
  const auto& sonar = tricopter().sensors.sonar;
  for (const double z : {0.0, 0.2, 0.29, 4.01, 4.5}) {
    const double reading = z < sonar.min_range_m ? sonar.too_close_reading_m : sonar.no_echo_reading_m;
    Sensors sensors(tricopter().sensors, 62);
    const auto d = drive(sensors, kPeriod, 10.0, hold(z));
    const auto v = sonar_values(d);
    ASSERT_GT(v.size(), 190u);
    for (double x : v) ASSERT_EQ(x, static_cast<double>(static_cast<fw::Real>(reading))) << "z " << z;
    EXPECT_EQ(sensors.counters().sonar_out_of_range, sensors.counters().sonar_samples) << "z " << z;
    EXPECT_GT(flow_values(d, 0).size(), 650u);  // the flow carries on
  }
  EXPECT_LT(sonar.too_close_reading_m, sonar.min_range_m);  // the estimator reads it as a bound
  EXPECT_EQ(sonar.no_echo_reading_m, 0.0);
  for (const double z : {0.31, 3.99}) {
    Sensors sensors(tricopter().sensors, 63);
    const auto d = drive(sensors, kPeriod, 10.0, hold(z));
    EXPECT_EQ(sensors.counters().sonar_out_of_range, 0u) << "z " << z;
    for (double x : sonar_values(d)) ASSERT_NEAR(x, z, 0.06) << "z " << z;
  }
  // The configured readings are what is reported.
  SensorConfig c = tricopter().sensors;
  c.sonar.too_close_reading_m = 0.25;
  c.sonar.no_echo_reading_m = 7.5;
  Sensors sensors(c, 64);
  for (double x : sonar_values(drive(sensors, kPeriod, 2.0, hold(5.0)))) ASSERT_EQ(x, 7.5);
  Sensors close(c, 65);
  for (double x : sonar_values(drive(close, kPeriod, 2.0, hold(0.1)))) ASSERT_EQ(x, 0.25);
}

std::vector<std::uint32_t> fingerprint(std::uint64_t seed) {
  Sensors sensors(tricopter().sensors, seed);
  const auto d = drive(sensors, kPeriod, 5.0, [](double t) {
    PlantState s;
    s.position_m = {0, 0, 0.5 + 0.2 * t};
    s.velocity_m_s = {0.3 * std::sin(t), 0.7 * std::cos(t), 0.2};  // y above the reliable speed
    return s;
  });
  std::vector<std::uint32_t> out;
  for (const Delivered& x : d) {
    out.push_back(static_cast<std::uint32_t>(std::lround(x.t / kPeriod)));
    out.push_back(static_cast<std::uint32_t>(x.s.flow_fresh) * 2 +
                  static_cast<std::uint32_t>(x.s.sonar_fresh));
    out.push_back(std::bit_cast<std::uint32_t>(x.s.flow_velocity_m_s[0]));
    out.push_back(std::bit_cast<std::uint32_t>(x.s.flow_velocity_m_s[1]));
    out.push_back(std::bit_cast<std::uint32_t>(x.s.sonar_altitude_m));
  }
  return out;
}

TEST(Sensors, SameSeedSameSamplesOtherSeedOtherSamples) {
  const auto a = fingerprint(7), b = fingerprint(7), c = fingerprint(8);
  ASSERT_GT(a.size(), 500u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

// ------------------------------------------------------------------------------------------------
// SimVehicle
// ------------------------------------------------------------------------------------------------

TEST(SimVehicle, TruthIsThePlantStateKeptBesideTheEstimate) {
  const VehicleConfig& v = tricopter();
  auto tables = std::make_unique<fw::CoreTables>();
  swarm::agent::build_tables(v, *tables);
  const Vec3 start{0.5, -0.5, 1.0};
  SimVehicle sim(v, *tables, start, fw::FlightMode::kHold, 77);
  Plant replay(v.plant, Plant::hovering(v.plant, start));
  const double period = static_cast<double>(v.core.period_s);
  EXPECT_EQ(sim.period_s(), period);
  EXPECT_EQ(sim.time_s(), 0.0);
  EXPECT_EQ(sim.truth().roll_rad, v.plant.roll_trim_rad);  // starts hovering at the trim
  fw::ReferenceWindow ref;
  const fw::Real hold[fw::kAxes] = {0.5f, -0.5f, 1.0f};
  ref.fill_constant(hold);
  const Environment env{{0.2, 0.1, 0}, {0, 0, 0}};
  double max_diff = 0, min_diff = 1e9;
  for (int k = 1; k <= 263; ++k) {  // 3 s
    const fw::CoreOutput& out = sim.step(ref, env);
    PlantInput in;
    in.x_input = out.input[0];
    in.y_input = out.input[1];
    in.thrust_input = out.input[2];
    replay.step(in, env, period);
    ASSERT_EQ(sim.time_s(), k * period);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(sim.truth().position_m[i], replay.state().position_m[i]) << k;
      ASSERT_EQ(sim.truth().velocity_m_s[i], replay.state().velocity_m_s[i]) << k;
    }
    ASSERT_EQ(sim.truth().roll_rad, replay.state().roll_rad);
    ASSERT_EQ(sim.truth().specific_thrust_m_s2, replay.state().specific_thrust_m_s2);
    if (k > 20) {
      double diff = 0;
      for (int a = 0; a < 3; ++a) {
        diff = std::max(diff, std::fabs(static_cast<double>(sim.core().filter(a).state()[fw::kPos]) -
                                        sim.truth().position_m[a]));
      }
      max_diff = std::max(max_diff, diff);
      min_diff = std::min(min_diff, diff);
    }
  }
  std::printf("  |estimate - truth| over 3 s: %.4f .. %.4f m\n", min_diff, max_diff);
  EXPECT_NEAR(sim.time_s(), 263 * 0.0114, 1e-6);
  EXPECT_GT(min_diff, 0.0);   // the estimate is not the truth ...
  EXPECT_LT(max_diff, 0.25);  // ... but an estimate of it
  EXPECT_GT(sim.sensors().counters().flow_samples, 190u);
  EXPECT_GT(sim.sensors().counters().sonar_samples, 55u);
}

TEST(SimVehicle, OnTheGroundWhenNotAirborne) {
  const VehicleConfig& v = tricopter();
  auto tables = std::make_unique<fw::CoreTables>();
  swarm::agent::build_tables(v, *tables);
  SimVehicle sim(v, *tables, {1, 2, 0}, fw::FlightMode::kDisarmed, 5);
  EXPECT_EQ(sim.truth().specific_thrust_m_s2, 0);
  fw::ReferenceWindow ref;
  const fw::Real hold[fw::kAxes] = {1, 2, 0};
  ref.fill_constant(hold);
  for (int k = 0; k < 100; ++k) sim.step(ref, {});
  EXPECT_EQ(sim.truth().position_m[2], 0.0);
  EXPECT_EQ(sim.truth().position_m[0], 1.0);
  EXPECT_NEAR(sim.time_s(), 100 * 0.0114, 1e-6);
}

}  // namespace
