// Governor (input governor, thesis ch. 7.2.1): the governed preview starts at the governor's
// position, moves at most speed_limit * period per step on every axis, leaves a feasible reference
// untouched and rejoins the raw reference once it has caught up. Expected values are computed here
// in double from the limits, not from the implementation.
#include "swarm/firmware/governor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace swarm::fw {
namespace {

constexpr double kPeriod = 0.0114;
constexpr double kLimit[kAxes] = {0.35, 0.35, 0.5};  // GovernorConfig's defaults

// Largest step on one axis, as the governor computes it (float product).
double max_step(const GovernorConfig& cfg, int a) {
  return static_cast<double>(cfg.speed_limit_m_s[a] * cfg.period_s);
}

// Slack for float rounding of positions up to a few metres: a few ulps at 4 m.
constexpr double kRounding = 2e-6;

// Every consecutive pair in the window, starting from the governor's position before apply().
void expect_rate_limited(const GovernorConfig& cfg, const Real start[kAxes],
                         const ReferenceWindow& out, const std::string& where) {
  for (int a = 0; a < kAxes; ++a) {
    const double limit = max_step(cfg, a) + kRounding;
    double prev = static_cast<double>(start[a]);
    for (int i = 0; i < kHorizon; ++i) {
      const double g = static_cast<double>(out.pos[a][i]);
      ASSERT_LE(std::abs(g - prev), limit) << where << ": axis " << a << ", window index " << i;
      prev = g;
    }
  }
}

GovernorConfig default_config() { return GovernorConfig{}; }

constexpr Real kOrigin[kAxes] = {0, 0, 0};

// A raw window with value_at(i) at index i on every axis.
template <class ValueAt>
ReferenceWindow same_on_every_axis(ValueAt value_at) {
  ReferenceWindow w;
  for (int a = 0; a < kAxes; ++a) {
    for (int i = 0; i < kHorizon; ++i) w.pos[a][i] = value_at(i);
  }
  return w;
}

// The first window of `gov` started at `start`, checked to move no faster than the limits.
ReferenceWindow first_window(Governor& gov, const GovernorConfig& cfg, const Real start[kAxes],
                             const ReferenceWindow& raw, const std::string& where) {
  gov.init(&cfg, start);
  ReferenceWindow out;
  gov.apply(raw, out);
  expect_rate_limited(cfg, start, out, where);
  return out;
}

// Every axis ramps from the origin at exactly its limit until it reaches `target`, then stays on
// it.
void expect_ramp_from_origin_to(const GovernorConfig& cfg, const ReferenceWindow& out,
                                double target) {
  for (int a = 0; a < kAxes; ++a) {
    const double step = max_step(cfg, a);
    const int reach = static_cast<int>(std::ceil(target / step));  // index reach-1 is the target
    for (int i = 0; i < kHorizon; ++i) {
      if (i + 1 < reach) {
        ASSERT_NEAR(out.pos[a][i], (i + 1) * step, 1e-5) << "axis " << a << ", index " << i;
      } else {
        ASSERT_EQ(out.pos[a][i], Real(target)) << "axis " << a << ", index " << i;
      }
    }
  }
}

TEST(Governor, DefaultsAreTheVehicleFile) {
  const GovernorConfig cfg = default_config();
  EXPECT_TRUE(cfg.enabled);
  EXPECT_FLOAT_EQ(cfg.period_s, Real(kPeriod));
  for (int a = 0; a < kAxes; ++a) EXPECT_FLOAT_EQ(cfg.speed_limit_m_s[a], Real(kLimit[a]));
}

// ---------------------------------------------------------------------------------------------
// Unit step

TEST(Governor, UnitStepIsRampedAtTheSpeedLimit) {
  const GovernorConfig cfg = default_config();
  Governor gov;
  gov.init(&cfg, kOrigin);
  for (int a = 0; a < kAxes; ++a) EXPECT_EQ(gov.position(a), Real(0));

  const ReferenceWindow raw = same_on_every_axis([](int) { return Real(1); });
  ReferenceWindow out;
  gov.apply(raw, out);
  expect_rate_limited(cfg, kOrigin, out, "first window");
  // The preview starts one step from the governor's position...
  for (int a = 0; a < kAxes; ++a) {
    EXPECT_NEAR(out.pos[a][0], max_step(cfg, a), 1e-9) << "axis " << a;
    EXPECT_EQ(gov.position(a), out.pos[a][0]) << "axis " << a;
  }
  // ...ramps at exactly the limit until it reaches the target, then stays on it.
  expect_ramp_from_origin_to(cfg, out, 1.0);
  // z (0.5 m/s, 5.7 mm a step) reaches 1 m inside the 200-step window, at index 175; x and y
  // (3.99 mm a step) get to 0.798 m only.
  EXPECT_EQ(out.pos[2][175], Real(1));
  EXPECT_LT(out.pos[2][174], Real(1));
  EXPECT_NEAR(out.pos[0][kHorizon - 1], kHorizon * max_step(cfg, 0), 1e-5);
  EXPECT_LT(out.pos[0][kHorizon - 1], Real(1));

  // Apply the same raw reference step after step: the governor's position arrives at the target
  // after distance / speed (2.857 s for x, y and 2.0 s for z), within one step.
  int arrived[kAxes] = {-1, -1, -1};
  for (int k = 2; k <= 400; ++k) {
    Real before[kAxes];
    for (int a = 0; a < kAxes; ++a) before[a] = gov.position(a);
    gov.apply(raw, out);
    expect_rate_limited(cfg, before, out, "step " + std::to_string(k));
    for (int a = 0; a < kAxes; ++a) {
      ASSERT_LE(gov.position(a), Real(1));
      if (arrived[a] < 0 && gov.position(a) == Real(1)) arrived[a] = k;
    }
  }
  for (int a = 0; a < kAxes; ++a) {
    ASSERT_GT(arrived[a], 0) << "axis " << a << " never arrived";
    const double t_arrival = arrived[a] * kPeriod;
    const double t_expected = 1.0 / kLimit[a];
    EXPECT_NEAR(t_arrival, t_expected, kPeriod) << "axis " << a;
    EXPECT_EQ(gov.position(a), Real(1));
  }
  EXPECT_EQ(arrived[0], 251);  // ceil(1 / 0.00399)
  EXPECT_EQ(arrived[2], 176);  // ceil(1 / 0.0057)
}

// ---------------------------------------------------------------------------------------------
// Feasible reference

// A sine on each axis around `centre`, starting there (the governor's position); its window at
// time step k.
struct Sines {
  double centre[kAxes] = {0, 0, 0};
  double amplitude[kAxes] = {0.3, 0.2, 0.5};
  double omega[kAxes] = {1.0, 1.5, 0.9};  // peak speeds 0.30, 0.30, 0.45 m/s
  Real at(int a, int step) const {
    return static_cast<Real>(centre[a] + amplitude[a] * std::sin(omega[a] * step * kPeriod));
  }
  void window(int k, ReferenceWindow& w) const {
    for (int a = 0; a < kAxes; ++a) {
      for (int i = 0; i < kHorizon; ++i) w.pos[a][i] = at(a, k + i + 1);
    }
  }
};

// Runs the governor along `sines` for `steps` control steps; returns how many preview samples
// differ from the raw ones (and checks that those are within `tolerance` and at `only_index`).
int run_sines(const Sines& sines, int steps, double tolerance, int only_index) {
  const GovernorConfig cfg = default_config();
  Real start[kAxes];
  for (int a = 0; a < kAxes; ++a) start[a] = static_cast<Real>(sines.centre[a]);
  Governor gov;
  gov.init(&cfg, start);
  ReferenceWindow raw;
  ReferenceWindow out;
  int differing = 0;
  for (int k = 0; k < steps; ++k) {
    sines.window(k, raw);
    gov.apply(raw, out);
    for (int a = 0; a < kAxes; ++a) {
      for (int i = 0; i < kHorizon; ++i) {
        if (out.pos[a][i] == raw.pos[a][i]) continue;
        ++differing;
        EXPECT_NEAR(out.pos[a][i], raw.pos[a][i], tolerance)
            << "step " << k << ", axis " << a << ", index " << i;
        EXPECT_EQ(i, only_index) << "step " << k << ", axis " << a;
      }
      EXPECT_EQ(gov.position(a), out.pos[a][0]);
    }
  }
  return differing;
}

TEST(Governor, FeasibleReferenceIsPassedThroughUnchanged) {
  // 6.8 s: through the peak speeds of all three sines; z's 0.45 m/s is above x's and y's limit.
  Sines sines;
  sines.centre[0] = 1.0;
  sines.centre[1] = -2.0;
  sines.centre[2] = 1.5;
  EXPECT_EQ(run_sines(sines, 600, 0, -1), 0);
}

// Around 0 the sines change sign; prev + (r - prev) can miss r by one rounding when the signs
// differ, so the approach phase must take r itself once it is within reach.
TEST(Governor, FeasibleReferenceThroughZeroIsPassedThroughExactly) {
  EXPECT_EQ(run_sines(Sines{}, 600, 0, -1), 0);
}

TEST(Governor, SameSineTooFastForXIsLimitedOnXOnly) {
  // The z sine (0.45 m/s peak) put on x exceeds x's 0.35 m/s: x is limited, z is not.
  const GovernorConfig cfg = default_config();
  const Sines sines;
  ReferenceWindow raw;
  for (int i = 0; i < kHorizon; ++i) {
    raw.pos[0][i] = sines.at(2, i + 1);  // 0.45 m/s on x
    raw.pos[1][i] = sines.at(1, i + 1);
    raw.pos[2][i] = sines.at(2, i + 1);
  }
  Governor gov;
  const ReferenceWindow out = first_window(gov, cfg, kOrigin, raw, "fast sine");
  EXPECT_EQ(out.pos[1], raw.pos[1]);
  EXPECT_EQ(out.pos[2], raw.pos[2]);
  EXPECT_NE(out.pos[0], raw.pos[0]);
  // The start (speed 0.45 > 0.35) is limited: x lags behind.
  EXPECT_NEAR(out.pos[0][0], max_step(cfg, 0), 1e-9);
  EXPECT_LT(out.pos[0][0], raw.pos[0][0]);
}

// ---------------------------------------------------------------------------------------------
// Per-axis limits, both directions

TEST(Governor, AxesAreLimitedIndependentlyInBothDirections) {
  GovernorConfig cfg = default_config();
  const Real start[kAxes] = {Real(0.5), Real(-0.2), Real(1.0)};
  const Real target[kAxes] = {Real(-1.5), Real(0.8), Real(0.2)};  // x down, y up, z down
  Governor gov;
  gov.init(&cfg, start);
  for (int a = 0; a < kAxes; ++a) EXPECT_EQ(gov.position(a), start[a]);
  ReferenceWindow raw;
  raw.fill_constant(target);
  ReferenceWindow out;
  gov.apply(raw, out);
  expect_rate_limited(cfg, start, out, "mixed directions");
  for (int a = 0; a < kAxes; ++a) {
    const double step = max_step(cfg, a);
    const double dist = static_cast<double>(target[a]) - static_cast<double>(start[a]);
    const double dir = dist > 0 ? 1.0 : -1.0;
    for (int i = 0; i < kHorizon; ++i) {
      const double ramp = static_cast<double>(start[a]) + dir * (i + 1) * step;
      const double expected =
          dir * (ramp - static_cast<double>(target[a])) < 0 ? ramp : static_cast<double>(target[a]);
      ASSERT_NEAR(out.pos[a][i], expected, 1e-5) << "axis " << a << ", index " << i;
    }
  }
  // z goes down 0.8 m at 0.5 m/s: there after 141 steps (ceil(0.8 / 0.0057)); y up 1.0 m at
  // 0.35 m/s is still on its way at the end of the window.
  EXPECT_EQ(out.pos[2][140], target[2]);
  EXPECT_GT(out.pos[2][139], target[2]);
  EXPECT_LT(out.pos[1][kHorizon - 1], target[1]);

  // Changing one axis' limit changes only that axis.
  const ReferenceWindow first = out;
  cfg.speed_limit_m_s[1] = Real(0.1);
  gov.reset(start);
  gov.apply(raw, out);
  expect_rate_limited(cfg, start, out, "y at 0.1 m/s");
  EXPECT_EQ(out.pos[0], first.pos[0]);
  EXPECT_EQ(out.pos[2], first.pos[2]);
  EXPECT_NEAR(out.pos[1][kHorizon - 1], -0.2 + kHorizon * 0.1 * kPeriod, 1e-5);
}

// ---------------------------------------------------------------------------------------------
// The two phases: catch up, follow, limited again after a jump inside the window

TEST(Governor, RejoinsTheRawReferenceAndIsLimitedAgainAfterALaterJump) {
  const GovernorConfig cfg = default_config();
  // On every axis: 0.1 m until index 99, 0.4 m from index 100 on (a jump of 0.3 m inside the
  // window), and on z back down to 0.1 m from index 180.
  ReferenceWindow raw = same_on_every_axis([](int i) { return i < 100 ? Real(0.1) : Real(0.4); });
  for (int i = 180; i < kHorizon; ++i) raw.pos[2][i] = Real(0.1);
  Governor gov;
  const ReferenceWindow out = first_window(gov, cfg, kOrigin, raw, "two jumps");

  for (int a = 0; a < kAxes; ++a) {
    const double step = max_step(cfg, a);
    // Catch up: 0.1 m takes ceil(0.1 / step) steps (26 for x, y; 18 for z).
    const int catch_up = static_cast<int>(std::ceil(0.1 / step));
    for (int i = 0; i + 1 < catch_up; ++i) {
      ASSERT_NEAR(out.pos[a][i], (i + 1) * step, 1e-6) << "axis " << a << ", index " << i;
      ASSERT_LT(out.pos[a][i], raw.pos[a][i]);
    }
    // Rejoined: exactly the raw reference until the jump.
    for (int i = catch_up - 1; i < 100; ++i) {
      ASSERT_EQ(out.pos[a][i], raw.pos[a][i]) << "axis " << a << ", index " << i;
    }
    // After the jump: limited again, from 0.1 m toward 0.4 m.
    const int rejoin = 100 + static_cast<int>(std::ceil(0.3 / step)) - 1;
    const int end_ramp = a == 2 ? std::min(rejoin, 180) : rejoin;
    for (int i = 100; i < end_ramp; ++i) {
      ASSERT_NEAR(out.pos[a][i], 0.1 + (i - 99) * step, 1e-5) << "axis " << a << ", index " << i;
      ASSERT_LT(out.pos[a][i], raw.pos[a][i]);
    }
    if (a < 2) {
      // x, y: 0.3 m at 3.99 mm a step is 76 steps: rejoined at index 175, then exact.
      EXPECT_EQ(rejoin, 175);
      for (int i = rejoin; i < kHorizon; ++i) {
        ASSERT_EQ(out.pos[a][i], Real(0.4)) << "axis " << a << ", index " << i;
      }
    } else {
      // z: 0.3 m at 5.7 mm a step is 53 steps: rejoined at index 152, then exact until the jump
      // back down at 180, which is limited too.
      EXPECT_EQ(rejoin, 152);
      for (int i = rejoin; i < 180; ++i) {
        ASSERT_EQ(out.pos[2][i], Real(0.4)) << "index " << i;
      }
      for (int i = 180; i < kHorizon; ++i) {
        ASSERT_NEAR(out.pos[2][i], 0.4 - (i - 179) * step, 1e-5) << "index " << i;
        ASSERT_GT(out.pos[2][i], raw.pos[2][i]);
      }
    }
  }
}

TEST(Governor, JumpBeforeCatchingUpKeepsRampingTowardTheNewValue) {
  // The raw reference jumps while the preview is still approaching: the approach simply continues
  // toward the new value, at the same limit, and joins it.
  const GovernorConfig cfg = default_config();
  const ReferenceWindow raw =
      same_on_every_axis([](int i) { return i < 10 ? Real(0.5) : Real(0.2); });
  Governor gov;
  expect_ramp_from_origin_to(cfg, first_window(gov, cfg, kOrigin, raw, "early jump"), 0.2);
}

TEST(Governor, FastRawRampIsFollowedAtTheLimitAfterCrossing) {
  // A raw reference that comes down through the governed path faster than the limit: the preview
  // rises at the limit until they cross (meeting exactly where a sample falls within one step),
  // then falls at the limit, never faster.
  const GovernorConfig cfg = default_config();
  const ReferenceWindow raw =
      same_on_every_axis([](int i) { return static_cast<Real>(0.5 - 0.02 * i); });
  Governor gov;
  const ReferenceWindow out = first_window(gov, cfg, kOrigin, raw, "crossing");
  for (int a = 0; a < kAxes; ++a) {
    const double step = max_step(cfg, a);
    int cross = -1;  // first index at which the preview is not below the raw reference
    for (int i = 0; i < kHorizon && cross < 0; ++i) {
      if (out.pos[a][i] >= raw.pos[a][i]) cross = i;
    }
    // At index i the preview comes from i * step; the raw sample is within reach once
    // 0.5 - 0.02 i <= (i + 1) step: index 21 for x, y (20.7) and 20 for z (19.2).
    EXPECT_EQ(cross, static_cast<int>(std::ceil((0.5 - step) / (0.02 + step)))) << "axis " << a;
    EXPECT_EQ(cross, a < 2 ? 21 : 20);
    for (int i = 0; i < cross; ++i) {
      ASSERT_NEAR(out.pos[a][i], (i + 1) * step, 1e-6) << "axis " << a << ", index " << i;
    }
    for (int i = cross + 1; i < kHorizon; ++i) {
      ASSERT_NEAR(out.pos[a][i] - out.pos[a][i - 1], -step, 1e-6) << "axis " << a << ", " << i;
      ASSERT_GT(out.pos[a][i], raw.pos[a][i]);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Disabled, reset

TEST(Governor, DisabledPassesRawThroughAndFollowsItsFirstSample) {
  GovernorConfig cfg = default_config();
  cfg.enabled = false;
  const Real start[kAxes] = {0, 0, 0};
  Governor gov;
  gov.init(&cfg, start);
  ReferenceWindow raw;
  ReferenceWindow out;
  for (int k = 0; k < 3; ++k) {
    // Jumps far beyond any limit.
    for (int a = 0; a < kAxes; ++a) {
      for (int i = 0; i < kHorizon; ++i) {
        raw.pos[a][i] = static_cast<Real>((k + 1) * (a + 1) * 2.0 + (i % 7 == 0 ? 1.0 : 0.0));
      }
    }
    gov.apply(raw, out);
    for (int a = 0; a < kAxes; ++a) {
      EXPECT_EQ(out.pos[a], raw.pos[a]) << "step " << k << ", axis " << a;
      EXPECT_EQ(gov.position(a), raw.pos[a][0]) << "step " << k << ", axis " << a;
    }
  }
  // Enabled again, it starts from where the raw reference last was.
  cfg.enabled = true;
  const Real last[kAxes] = {gov.position(0), gov.position(1), gov.position(2)};
  raw.fill_constant(start);
  gov.apply(raw, out);
  expect_rate_limited(cfg, last, out, "re-enabled");
  for (int a = 0; a < kAxes; ++a) {
    EXPECT_NEAR(out.pos[a][0], static_cast<double>(last[a]) - max_step(cfg, a), 1e-5);
  }
}

// A window with a NaN or an infinity anywhere, on any axis, feasible or not, governor on or off:
// refused, and neither the output nor the governor moves.
TEST(Governor, AWindowThatIsNotFiniteIsRefusedAndChangesNothing) {
  const Real start[kAxes] = {Real(0.5), Real(-0.25), Real(1.0)};
  const Real bad_values[] = {std::numeric_limits<Real>::quiet_NaN(),
                             std::numeric_limits<Real>::infinity(),
                             -std::numeric_limits<Real>::infinity()};
  for (bool enabled : {true, false}) {
    GovernorConfig cfg = default_config();
    cfg.enabled = enabled;
    for (Real bad : bad_values) {
      for (int axis = 0; axis < kAxes; ++axis) {
        for (int at : {0, 1, 117, kHorizon - 1}) {
          Governor gov;
          gov.init(&cfg, start);
          ReferenceWindow raw, out;
          raw.fill_constant(start);  // feasible everywhere else
          raw.pos[axis][at] = bad;
          const Real sentinel = Real(42);
          for (int a = 0; a < kAxes; ++a) out.pos[a].setConstant(sentinel);
          EXPECT_FALSE(gov.apply(raw, out))
              << "axis " << axis << " index " << at << " enabled " << enabled;
          for (int a = 0; a < kAxes; ++a) {
            EXPECT_EQ(gov.position(a), start[a]);
            EXPECT_TRUE((out.pos[a].array() == sentinel).all());
          }
        }
      }
    }
    // And a finite one is taken.
    Governor gov;
    gov.init(&cfg, start);
    ReferenceWindow raw, out;
    raw.fill_constant(start);
    EXPECT_TRUE(gov.apply(raw, out));
  }
}

TEST(Governor, ResetMovesTheStart) {
  const GovernorConfig cfg = default_config();
  const Real start[kAxes] = {0, 0, 0};
  Governor gov;
  gov.init(&cfg, start);
  ReferenceWindow raw;
  raw.fill_constant(start);
  ReferenceWindow out;
  gov.apply(raw, out);
  for (int a = 0; a < kAxes; ++a) EXPECT_EQ(out.pos[a], raw.pos[a]);

  const Real moved[kAxes] = {Real(2.0), Real(-1.0), Real(0.7)};
  gov.reset(moved);
  for (int a = 0; a < kAxes; ++a) EXPECT_EQ(gov.position(a), moved[a]);
  gov.apply(raw, out);  // raw still at 0: ramp back from the new start
  expect_rate_limited(cfg, moved, out, "after reset");
  for (int a = 0; a < kAxes; ++a) {
    const double dir = moved[a] > 0 ? -1.0 : 1.0;
    EXPECT_NEAR(out.pos[a][0], static_cast<double>(moved[a]) + dir * max_step(cfg, a), 1e-6);
    EXPECT_EQ(gov.position(a), out.pos[a][0]);
  }
  // Reset onto the raw reference: nothing to govern.
  gov.reset(start);
  gov.apply(raw, out);
  for (int a = 0; a < kAxes; ++a) {
    EXPECT_EQ(out.pos[a], raw.pos[a]);
    EXPECT_EQ(gov.position(a), Real(0));
  }
}

}  // namespace
}  // namespace swarm::fw
