// AxisKalmanFilter (float) checked against analytic results and an independent double-precision
// reference: the model matrices are written out here from the thesis's eq. (40) instead of taken
// from AxisModel::make, the covariance propagation and the Riccati recursion are recomputed in
// double, and measurement sequences come from simulating the same model in double. Only fixed-size
// Eigen types are used, since EIGEN_NO_MALLOC is defined for everything that links the core.
#include <gtest/gtest.h>

#include "kalman_test_support.hpp"

namespace swarm::fw {
namespace {

using namespace kf_test;

// ---------------------------------------------------------------------------------------------
// predict()

TEST(KalmanPredict, MeanIsTheModelStepAndCovarianceIsAPAtPlusQ) {
  for (const AxisModelParams& params : {horizontal_params(), altitude_params()}) {
    const AxisModel model = AxisModel::make(params);
    const ModelD md(params);
    KalmanConfig cfg = horizontal_config();
    // Distinct initial variances so that a wrong index or a missing transpose shows up.
    const Real p0[kStates] = {Real(2e-3), Real(3e-3), Real(5e-2), Real(7e-2), Real(1.1e-2)};
    std::copy(p0, p0 + kStates, cfg.initial_variance);
    StateVec x0;
    x0 << Real(0.7), Real(-0.3), Real(0.25), Real(0.4), Real(-0.12);
    AxisKalmanFilter kf;
    kf.init(&model, &cfg, x0);
    EXPECT_EQ(widen(kf.covariance()), diag_of(p0));

    const Real u = Real(123.0);
    kf.predict(u);
    expect_state_eq(kf.state(), model.step(x0, u));
    // And against the double model, which checks the structure of A, B and d.
    const VecD x_ref = md.step(widen(x0), static_cast<double>(u));
    EXPECT_LT((widen(kf.state()) - x_ref).cwiseAbs().maxCoeff(), 1e-5);
    // The acceleration is a_u + a_d (+ offset), not integrated.
    EXPECT_NEAR(kf.state()[kAcc], 0.4 - 0.12 + static_cast<double>(params.accel_offset_m_s2), 1e-5);

    const MatD q = diag_of(cfg.process_noise);
    MatD p_ref = md.a * diag_of(p0) * md.a.transpose() + q;
    EXPECT_LT(normalized_max_error(widen(kf.covariance()), p_ref, 0), 1e-6);

    // A second step from the now full (non-diagonal) covariance, after a correction.
    ASSERT_EQ(kf.correct(kf.state()[cfg.measured_state] + Real(0.1)), SampleVerdict::kAccepted);
    const MatD p_post = widen(kf.covariance());
    const VecD x_post = widen(kf.state());
    kf.predict(-u);
    p_ref = md.a * p_post * md.a.transpose() + q;
    EXPECT_LT(normalized_max_error(widen(kf.covariance()), p_ref, 0), 1e-6);
    EXPECT_LT((widen(kf.state()) - md.step(x_post, static_cast<double>(-u))).cwiseAbs().maxCoeff(),
              1e-5);
    // predict() does not symmetrise (only correct() does), so allow rounding-level asymmetry.
    EXPECT_LT(normalized_max_error(widen(kf.covariance()),
                                   widen(StateMat(kf.covariance().transpose())), 0),
              1e-6);
  }
}

// ---------------------------------------------------------------------------------------------
// correct(): one scalar update from a diagonal covariance

TEST(KalmanCorrect, OneUpdateFromDiagonalCovarianceMatchesScalarFormulas) {
  struct Case {
    AxisModelParams params;
    KalmanConfig cfg;
    Real z;
  };
  const Case cases[] = {{horizontal_params(), horizontal_config(), Real(0.4)},
                        {altitude_params(), altitude_config(), Real(1.3)}};
  for (const Case& c : cases) {
    const AxisModel model = AxisModel::make(c.params);
    KalmanConfig cfg = c.cfg;
    const Real p0[kStates] = {Real(4e-3), Real(6e-3), Real(5e-2), Real(7e-2), Real(1.1e-2)};
    std::copy(p0, p0 + kStates, cfg.initial_variance);
    StateVec x0;
    x0 << Real(1.1), Real(0.1), Real(0.2), Real(0.3), Real(-0.1);
    AxisKalmanFilter kf;
    kf.init(&model, &cfg, x0);
    const int m = cfg.measured_state;
    ASSERT_EQ(kf.correct(c.z), SampleVerdict::kAccepted);

    const double pmm = static_cast<double>(p0[m]);
    const double r = static_cast<double>(cfg.measurement_noise);
    const double gain = pmm / (pmm + r);
    const double innovation = static_cast<double>(c.z) - static_cast<double>(x0[m]);
    const double measured_gain =
        (static_cast<double>(kf.state()[m]) - static_cast<double>(x0[m])) / innovation;
    EXPECT_NEAR(measured_gain, gain, 1e-5 * gain) << "measured state " << m;
    EXPECT_NEAR(kf.state()[m], static_cast<double>(x0[m]) + gain * innovation, 1e-6);
    EXPECT_NEAR(kf.covariance()(m, m), pmm * r / (pmm + r), 1e-6 * pmm * r / (pmm + r));
    // With P diagonal the measurement says nothing about the other states.
    for (int i = 0; i < kStates; ++i) {
      if (i == m) continue;
      EXPECT_EQ(kf.state()[i], x0[i]) << "state " << i;
      EXPECT_EQ(kf.covariance()(i, i), p0[i]) << "P(" << i << "," << i << ")";
      for (int j = 0; j < kStates; ++j) {
        if (j != i) {
          EXPECT_EQ(kf.covariance()(i, j), Real(0)) << "P(" << i << "," << j << ")";
        }
      }
    }
    EXPECT_EQ(kf.counters().accepted, 1u);
  }
}

// ---------------------------------------------------------------------------------------------
// Steady state against the discrete algebraic Riccati equation

struct RiccatiResult {
  MatD p;
  int iterations;
};

// Iterates the Riccati recursion in double from the filter's initial covariance until the entries
// from row/column `first` on stop changing. With velocity measurements the position is not
// detectable (nothing measures it, and it feeds nothing), so its variance grows without bound and
// the DARE has a finite solution only for the other four states and their cross terms with the
// position; `first` = 1 then excludes P(0,0) from the convergence test.
RiccatiResult solve_riccati(const ModelD& md, const KalmanConfig& cfg, int first) {
  const MatD q = diag_of(cfg.process_noise);
  const double r = static_cast<double>(cfg.measurement_noise);
  MatD p = diag_of(cfg.initial_variance);
  for (int it = 1; it <= 2000000; ++it) {
    const MatD next = riccati_step(md, p, q, r, cfg.measured_state);
    double change = 0;
    for (int i = 0; i < kStates; ++i) {
      for (int j = 0; j < kStates; ++j) {
        if (i == 0 && j == 0 && first > 0) continue;
        change =
            std::max(change, std::abs(next(i, j) - p(i, j)) / std::sqrt(next(i, i) * next(j, j)));
      }
    }
    p = next;
    if (change < 1e-13) return {p, it};
  }
  return {p, -1};
}

void check_steady_state(const AxisModelParams& params, KalmanConfig cfg, int first,
                        int filter_steps, double cov_tol, double gain_tol) {
  cfg.valid_min = Real(-1e9);  // the samples below are 0 and 1
  cfg.valid_max = Real(1e9);
  const AxisModel model = AxisModel::make(params);
  const ModelD md(params);
  const RiccatiResult dare = solve_riccati(md, cfg, first);
  ASSERT_GT(dare.iterations, 0) << "the double Riccati recursion did not converge";
  // The DARE itself: the fixed point reproduces itself.
  const MatD again = riccati_step(md, dare.p, diag_of(cfg.process_noise),
                                  static_cast<double>(cfg.measurement_noise), cfg.measured_state);
  ASSERT_LT(normalized_max_error(again, dare.p, first), 1e-10);

  // The filter: measurements of exactly zero from the zero state keep the state at exactly zero,
  // so a final unit innovation exposes the gain it applies.
  AxisKalmanFilter kf;
  const Real u = model.steady_input(0);
  kf.init(&model, &cfg, StateVec::Zero());
  for (int k = 0; k < filter_steps; ++k) {
    kf.predict(u);
    ASSERT_EQ(kf.correct(0), SampleVerdict::kAccepted);
  }
  kf.predict(u);
  ASSERT_EQ(kf.state(), StateVec::Zero());
  const MatD p_filter = widen(kf.covariance());
  const double cov_err = normalized_max_error(p_filter, dare.p, first);
  EXPECT_LT(cov_err, cov_tol);
  if (first > 0) {
    // The undetectable position: its variance keeps growing by at least its process noise a step.
    EXPECT_GT(p_filter(0, 0), filter_steps * static_cast<double>(cfg.process_noise[0]));
  }

  const int m = cfg.measured_state;
  const double r = static_cast<double>(cfg.measurement_noise);
  const VecD k_dare = dare.p.col(m) / (dare.p(m, m) + r);
  ASSERT_EQ(kf.correct(1), SampleVerdict::kAccepted);
  const VecD k_filter = widen(kf.state());  // = K * 1
  for (int i = 0; i < kStates; ++i) {
    EXPECT_NEAR(k_filter[i], k_dare[i], gain_tol * std::abs(k_dare[i])) << "gain of state " << i;
  }
}

// Measured: the double recursion converges in 2793 (horizontal) and 4436 (altitude) iterations;
// after 120 s the float filter's covariance is within 1.1e-6 (horizontal) and 1.0e-5 (altitude)
// standard deviations of it and its gain within 6.5e-7 and 9.2e-6 relative. Steady gains
// K = (0.0110, 0.0365, 0.0421, 0.0141, 0.0278) horizontally, (0.129, 0.379, 0.179, 0.0819, 0.0933)
// for altitude.
TEST(KalmanSteadyState, HorizontalCovarianceAndGainMatchRiccatiSolution) {
  check_steady_state(horizontal_params(), horizontal_config(), 1, steps_for(120.0), 1e-4, 1e-4);
}

TEST(KalmanSteadyState, AltitudeCovarianceAndGainMatchRiccatiSolution) {
  // The covariance and gain do not depend on the affine term; without -g the zero state stays zero
  // and the unit innovation below reads the gain exactly.
  AxisModelParams params = altitude_params();
  params.accel_offset_m_s2 = 0;
  check_steady_state(params, altitude_config(), 0, steps_for(120.0), 1e-4, 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Tracking: constant velocity, disturbance step

TEST(KalmanTracking, ConstantVelocityMeasurementsAdvanceThePositionByVT) {
  const AxisModel model = AxisModel::make(horizontal_params());
  KalmanConfig cfg = horizontal_config();
  cfg.valid_min = Real(-1.5);  // the flow sensor's range, as in the vehicle file
  cfg.valid_max = Real(1.5);
  AxisKalmanFilter kf;
  kf.init(&model, &cfg, StateVec::Zero());
  const double v = 0.3;
  const double t = static_cast<double>(model.params.period_s);
  const int n = steps_for(20.0);
  const int n_half = steps_for(10.0);
  double pos_half = 0;
  double worst_offset = 0;
  for (int k = 1; k <= n; ++k) {
    kf.predict(0);
    ASSERT_EQ(kf.correct(static_cast<Real>(v)), SampleVerdict::kAccepted);
    const double pos = static_cast<double>(kf.state()[kPos]);
    if (k == n_half) pos_half = pos;
    worst_offset = std::max(worst_offset, std::abs(pos - v * k * t));
  }
  const double pos_end = static_cast<double>(kf.state()[kPos]);
  // The estimate starts at rest, so the position keeps the integral of the initial velocity error
  // (nothing measures the position): measured 0.035 m behind v*t; allow 0.05 m.
  EXPECT_LT(worst_offset, 0.05);
  EXPECT_LT(v * n * t - pos_end, 0.05);
  EXPECT_GT(v * n * t - pos_end, 0.0);
  // Once converged the position advances by exactly v*t: measured 2.99927 m vs 2.99934 m in 10 s.
  EXPECT_NEAR(pos_end - pos_half, v * (n - n_half) * t, 1e-3 * v * (n - n_half) * t);
  EXPECT_NEAR(kf.state()[kVel], v, 1e-4);
  EXPECT_NEAR(kf.state()[kAcc], 0, 1e-4);
  EXPECT_NEAR(kf.state()[kAccInput], 0, 1e-4);
  EXPECT_NEAR(kf.state()[kAccDisturbance], 0, 1e-4);
  EXPECT_EQ(kf.counters().accepted, static_cast<std::uint32_t>(n));
}

}  // namespace
}  // namespace swarm::fw
