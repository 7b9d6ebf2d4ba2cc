// MPC tables against brute-force simulation of the model: the move-blocking structure, the quadratic
// cost, and the solution being the constrained optimum of the simulated cost.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "swarm/firmware/mpc.hpp"

using namespace swarm::fw;

namespace {

AxisModel horizontal() { return AxisModel::make(AxisModelParams{}); }

AxisModel altitude() {
  AxisModelParams p;
  p.lag_pole = Real(0.9519);
  p.input_gain = Real(0.0012);
  p.accel_offset_m_s2 = Real(-9.8);
  return AxisModel::make(p);
}

MpcConfig config() {
  MpcConfig c;
  c.position_weight = 10;
  c.terminal_weight = 100;
  c.input_weight = Real(1e-7);
  return c;
}

MpcConfig config(Real input_min, Real input_max) {
  MpcConfig c = config();
  c.input_min = input_min;
  c.input_max = input_max;
  return c;
}

// Input of every step of the horizon from the decision variables.
std::vector<double> expand(const MpcConfig& c, const BlockVec& v) {
  std::vector<double> u;
  for (int j = 0; j < c.block_count; ++j) {
    for (int k = 0; k < c.block_lengths[j]; ++k) u.push_back(v[j]);
  }
  return u;
}

// The cost simulated step by step in double: sum_i w_i (p_i - r_i)^2 + sum_k P (u_k - u_ss)^2.
double simulated_cost(const AxisModel& m, const MpcConfig& c, const StateVec& x0,
                      const HorizonVec& r, const BlockVec& v) {
  const std::vector<double> u = expand(c, v);
  // The input that cancels the disturbance and the constant offset (gravity) in steady state.
  const double u_ss = -(x0[kAccDisturbance] + double(m.params.accel_offset_m_s2)) *
                      (1 - double(m.params.lag_pole)) / double(m.params.input_gain);
  Eigen::Matrix<double, kStates, 1> x = x0.cast<double>();
  const Eigen::Matrix<double, kStates, kStates> a = m.a.cast<double>();
  const Eigen::Matrix<double, kStates, 1> b = m.b.cast<double>(), d = m.d.cast<double>();
  double j = 0;
  for (int i = 0; i < c.horizon_steps; ++i) {
    x = a * x + b * u[i] + d;
    const double w = i == c.horizon_steps - 1 ? c.terminal_weight : c.position_weight;
    j += w * (x[kPos] - r[i]) * (x[kPos] - r[i]) + c.input_weight * (u[i] - u_ss) * (u[i] - u_ss);
  }
  return j;
}

BlockVec gradient_term(const MpcTables& t, const StateVec& x, const HorizonVec& r) {
  return AxisMpc::linear_term(t, x, r);
}

}  // namespace

TEST(Mpc, BlockResponseMatchesSimulation) {
  const AxisModel m = horizontal();
  const MpcConfig c = config();
  for (int j = 0; j < c.block_count; ++j) {
    BlockVec v = BlockVec::Zero();
    v[j] = 1;
    const std::vector<double> u = expand(c, v);
    Eigen::Matrix<double, kStates, 1> x = Eigen::Matrix<double, kStates, 1>::Zero();
    for (int i = 0; i < c.horizon_steps; ++i) {
      x = m.a.cast<double>() * x + m.b.cast<double>() * u[i];
      EXPECT_NEAR(MpcTables::block_response(m, c, i, j), x[kPos], 1e-6 + 1e-4 * std::fabs(x[kPos]))
          << "step " << i << " block " << j;
    }
  }
}

// The reference part of the linear term, G'W r, from the adjoint recursion against the dense
// product in double of the block responses, for the flight blocking and for a shorter horizon with
// other blocks.
TEST(Mpc, ReferenceTermMatchesDenseProduct) {
  MpcConfig short_horizon = config();
  short_horizon.horizon_steps = 57;
  short_horizon.block_count = 5;
  const std::uint16_t lengths[5] = {1, 2, 4, 20, 30};
  std::copy(lengths, lengths + 5, short_horizon.block_lengths);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> s(-1, 1);
  for (const AxisModel& m : {horizontal(), altitude()}) {
    for (const MpcConfig& c : {config(), short_horizon}) {
      MpcTables t;
      ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
      for (int trial = 0; trial < 10; ++trial) {
        HorizonVec r;
        for (int i = 0; i < kHorizon; ++i) r[i] = Real(3) * s(rng) + Real(0.01) * Real(i);
        const StateVec zero = StateVec::Zero();
        const BlockVec with_r = AxisMpc::linear_term(t, zero, r);
        const BlockVec without_r = AxisMpc::linear_term(t, zero, HorizonVec::Zero());
        for (int j = 0; j < c.block_count; ++j) {
          double dense = 0, scale = 0;
          for (int i = 0; i < c.horizon_steps; ++i) {
            const double w = i == c.horizon_steps - 1 ? c.terminal_weight : c.position_weight;
            const double term = w * MpcTables::block_response(m, c, i, j) * r[i];
            dense += term;
            scale += std::fabs(term);
          }
          EXPECT_NEAR(without_r[j] - with_r[j], dense, 1e-5 * scale + 1e-9)
              << "block " << j << " of " << c.block_count << ", trial " << trial;
        }
      }
    }
  }
}

TEST(Mpc, RefusesAModelOffTheChain) {
  AxisModel m = horizontal();
  m.a(kPos, kAcc) = Real(0.5) * m.params.period_s * m.params.period_s;  // a second input path
  MpcTables t;
  EXPECT_EQ(t.build(m, config()), MpcBuildError::kNotAChain);
  m = horizontal();
  m.b[kVel] = Real(1e-3);
  EXPECT_EQ(t.build(m, config()), MpcBuildError::kNotAChain);
  m = horizontal();
  m.a(kVel, kVel) = Real(0.99);  // a leaky integrator: not the chain the recursion assumes
  EXPECT_EQ(t.build(m, config()), MpcBuildError::kNotAChain);
  EXPECT_EQ(t.build(horizontal(), config()), MpcBuildError::kNone);
}

TEST(Mpc, BlocksCoverTheHorizonAsConfigured) {
  const MpcConfig c = config();
  // Thesis ch. 7.2.3: 10 single steps, 9 blocks of 10 up to step 100, one block for the rest.
  int total = 0;
  for (int j = 0; j < c.block_count; ++j) total += c.block_lengths[j];
  EXPECT_EQ(total, 200);
  EXPECT_EQ(c.block_count, 20);
  // A block has no effect on the position before it starts.
  const AxisModel m = horizontal();
  EXPECT_EQ(MpcTables::block_response(m, c, 9, 10), 0);
  // An input at step k first reaches the position at step k+4 (lag, acceleration, velocity).
  EXPECT_EQ(MpcTables::block_response(m, c, 12, 10), 0);
  EXPECT_NE(MpcTables::block_response(m, c, 13, 10), 0);
  EXPECT_EQ(MpcTables::block_response(m, c, 99, 19), 0);
}

TEST(Mpc, QuadraticFormEqualsSimulatedCost) {
  for (const AxisModel& m : {horizontal(), altitude()}) {
    const MpcConfig c = config();
    MpcTables t;
    ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> s(-1, 1);
    for (int trial = 0; trial < 20; ++trial) {
      StateVec x;
      x << s(rng), Real(0.3) * s(rng), Real(0.5) * s(rng), Real(0.5) * s(rng), Real(0.2) * s(rng);
      if (m.params.accel_offset_m_s2 != 0) x[kAccInput] += Real(9.8);
      HorizonVec r;
      for (int i = 0; i < kHorizon; ++i) r[i] = Real(0.5) * s(rng) + x[kPos];
      BlockVec v;
      for (int j = 0; j < kBlocks; ++j) v[j] = Real(100) * s(rng);
      const BlockVec g = gradient_term(t, x, r);
      const double quad =
          (v.cast<double>().transpose() * t.qp.hessian().cast<double>() * v.cast<double>())(0) +
          2 * g.cast<double>().dot(v.cast<double>());
      const double diff =
          simulated_cost(m, c, x, r, v) - simulated_cost(m, c, x, r, BlockVec::Zero());
      EXPECT_NEAR(quad, diff, 1e-3 * (std::fabs(diff) + 1e-3)) << "trial " << trial;
    }
  }
}

TEST(Mpc, SolutionIsTheConstrainedOptimumAndBeatsClamping) {
  const AxisModel m = horizontal();
  const MpcConfig c = config(-100, 100);
  MpcTables t;
  ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
  // A 1 m step ahead drives the unconstrained optimum far outside the box.
  const StateVec x = StateVec::Zero();
  HorizonVec r = HorizonVec::Constant(1);
  AxisMpc mpc;
  const MpcSolution sol = mpc.solve(t, x, r);
  ASSERT_TRUE(sol.qp.converged());
  EXPECT_GT(sol.qp.active_lower + sol.qp.active_upper, 0);
  EXPECT_LT(sol.qp.residual, 1e-4);
  const BlockVec plan = mpc.plan();
  for (int j = 0; j < kBlocks; ++j) {
    EXPECT_GE(plan[j], c.input_min);
    EXPECT_LE(plan[j], c.input_max);
  }
  EXPECT_EQ(sol.input, plan[0]);
  const double best = simulated_cost(m, c, x, r, plan);
  // No feasible perturbation of one variable lowers the simulated cost.
  for (int j = 0; j < kBlocks; ++j) {
    for (const Real delta : {Real(-1), Real(1)}) {
      BlockVec p = plan;
      p[j] = std::clamp(p[j] + delta, c.input_min, c.input_max);
      EXPECT_GE(simulated_cost(m, c, x, r, p), best * (1 - 1e-6)) << "block " << j;
    }
  }
  // Clamping the unconstrained optimum (the thesis's ch. 5.6.1) is feasible but worse.
  const BlockVec g = gradient_term(t, x, r);
  const Eigen::Matrix<double, kBlocks, 1> unconstrained =
      t.qp.hessian().cast<double>().llt().solve(-g.cast<double>());
  BlockVec clamped;
  for (int j = 0; j < kBlocks; ++j) {
    clamped[j] = static_cast<Real>(std::clamp<double>(unconstrained[j], c.input_min, c.input_max));
  }
  EXPECT_GT(simulated_cost(m, c, x, r, clamped), best * 1.01);
}

TEST(Mpc, AltitudeHoverNeedsTheHoverInput) {
  const AxisModel m = altitude();
  MpcConfig c = config(0, 800);
  c.input_weight = Real(5e-5);  // as the vehicle file: keeps the altitude Hessian conditioned
  MpcTables t;
  ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
  StateVec x = StateVec::Zero();
  x[kPos] = 1;
  x[kAccInput] = Real(9.8);
  AxisMpc mpc;
  mpc.reset(400);
  const MpcSolution sol = mpc.solve(t, x, HorizonVec::Constant(1));
  EXPECT_NEAR(sol.input, m.steady_input(Real(9.8)), 0.05);
  // With a disturbance (e.g. a heavier vehicle) the hover input shifts to cancel it exactly.
  x[kAccDisturbance] = Real(-0.5);
  x[kAccInput] = Real(10.3);
  EXPECT_NEAR(mpc.solve(t, x, HorizonVec::Constant(1)).input, m.steady_input(Real(10.3)), 0.05);
}

TEST(Mpc, WarmStartNeedsFewerIterationsAlongAFlight) {
  const AxisModel m = horizontal();
  const MpcConfig c = config(-60, 60);
  MpcTables t;
  ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
  AxisMpc warm;
  StateVec x = StateVec::Zero();
  long warm_iterations = 0, cold_iterations = 0;
  for (int k = 0; k < 300; ++k) {
    HorizonVec r;
    for (int i = 0; i < kHorizon; ++i) r[i] = (k + i + 1) * 0.0114 > 1 ? Real(1) : Real(0);
    const MpcSolution s = warm.solve(t, x, r);
    AxisMpc cold;
    cold_iterations += cold.solve(t, x, r).qp.iterations;
    warm_iterations += s.qp.iterations;
    x = m.step(x, s.input);
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

TEST(Mpc, BadConfigurationsAreRefused) {
  const AxisModel m = horizontal();
  MpcTables t;
  MpcConfig c = config();
  c.horizon_steps = 150;  // blocks still add up to 200
  EXPECT_EQ(t.build(m, c), MpcBuildError::kBadBlocks);
  c = config();
  c.horizon_steps = kHorizon + 1;
  EXPECT_EQ(t.build(m, c), MpcBuildError::kBadHorizon);
  c = config();
  c.input_weight = 0;
  EXPECT_EQ(t.build(m, c), MpcBuildError::kBadWeights);
  c = config();
  c.input_min = 5;
  c.input_max = 5;
  EXPECT_EQ(t.build(m, c), MpcBuildError::kBadBounds);
  EXPECT_NE(std::string(to_string(MpcBuildError::kBadBlocks)).find("adding up to the horizon"),
            std::string::npos);
}

TEST(Mpc, ShorterHorizonAndFewerBlocksWork) {
  const AxisModel m = horizontal();
  MpcConfig c = config();
  c.horizon_steps = 100;
  c.block_count = 5;
  const std::uint16_t lengths[5] = {5, 5, 10, 30, 50};
  for (int j = 0; j < 5; ++j) c.block_lengths[j] = lengths[j];
  MpcTables t;
  ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
  AxisMpc mpc;
  const MpcSolution s = mpc.solve(t, StateVec::Zero(), HorizonVec::Constant(Real(0.2)));
  EXPECT_TRUE(s.qp.converged());
  EXPECT_GT(s.input, 0);
  for (int j = 5; j < kBlocks; ++j) EXPECT_EQ(mpc.plan()[j], 0);  // unused variables stay pinned
}

// A problem the QP refuses never reaches the actuator as a NaN or outside the box: the MPC flies the
// last good plan shifted one step, then (no plan left) the input that cancels the disturbance.
TEST(Mpc, ARefusedQpFliesTheShiftedPlanThenTheSteadyInput) {
  const AxisModel m = altitude();
  const MpcConfig c = config(0, 800);
  MpcTables t;
  ASSERT_EQ(t.build(m, c), MpcBuildError::kNone);
  AxisMpc mpc;
  mpc.reset(400);
  StateVec x = StateVec::Zero();
  x[kAccInput] = Real(9.8);
  const MpcSolution good = mpc.solve(t, x, HorizonVec::Constant(Real(0.5)));
  // (With this config's 1e-7 input weight float32 certifies the plan only to a few units:
  // "imprecise", applied all the same.)
  ASSERT_FALSE(good.qp.refused()) << to_string(good.qp.status);
  ASSERT_EQ(good.fallback, MpcFallback::kNone);
  const BlockVec plan = mpc.plan();

  StateVec broken = x;
  broken[kAccDisturbance] = std::numeric_limits<Real>::quiet_NaN();  // a NaN disturbance estimate
  const MpcSolution s1 = mpc.solve(t, broken, HorizonVec::Constant(Real(0.5)));
  EXPECT_EQ(s1.qp.status, QpStatus::kBadInput);
  EXPECT_EQ(s1.fallback, MpcFallback::kShiftedPlan);
  EXPECT_EQ(s1.input, plan[1]);  // one step later the plan's second block applies
  EXPECT_EQ(mpc.plan()[9], plan[10]);
  EXPECT_EQ(mpc.plan()[10], plan[10]);  // inside a 10-step block nothing moves yet
  for (int k = 1; k < c.horizon_steps; ++k) {
    const MpcSolution s = mpc.solve(t, broken, HorizonVec::Constant(Real(0.5)));
    ASSERT_EQ(s.fallback, MpcFallback::kShiftedPlan) << k;
    ASSERT_GE(s.input, c.input_min);
    ASSERT_LE(s.input, c.input_max);
  }
  // The plan has run out: the disturbance-cancelling input (here gravity's, the estimate is NaN).
  const MpcSolution steady = mpc.solve(t, broken, HorizonVec::Constant(Real(0.5)));
  EXPECT_EQ(steady.fallback, MpcFallback::kSteadyInput);
  EXPECT_NEAR(steady.input, m.steady_input(Real(9.8)), 1e-3);

  // An infinite reference makes c infinite: refused as well, not "converged" on a saturated input.
  AxisMpc fresh;
  fresh.reset(400);
  const MpcSolution inf =
      fresh.solve(t, x, HorizonVec::Constant(std::numeric_limits<Real>::infinity()));
  EXPECT_EQ(inf.qp.status, QpStatus::kBadInput);
  EXPECT_EQ(inf.fallback, MpcFallback::kShiftedPlan);
  EXPECT_EQ(inf.input, 400);

  // Bounds broken after the tables were built (lower above upper): refused, the input in no box
  // it cannot be sure of is the steady input, kept finite.
  MpcTables bad = t;
  bad.lower[3] = 900;
  AxisMpc other;
  other.reset(400);
  const MpcSolution b = other.solve(bad, x, HorizonVec::Constant(Real(0.5)));
  EXPECT_EQ(b.qp.status, QpStatus::kBadBounds);
  EXPECT_TRUE(std::isfinite(b.input));
  EXPECT_GE(b.input, c.input_min);
  EXPECT_LE(b.input, c.input_max);
}
