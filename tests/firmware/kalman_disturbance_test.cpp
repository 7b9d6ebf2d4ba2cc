// AxisKalmanFilter: disturbance estimation after a step, rejection of bad samples, predict-only
// gaps and the altitude axis, against measurements simulated in double precision.
#include <gtest/gtest.h>

#include "kalman_test_support.hpp"

namespace swarm::fw {
namespace {

using namespace kf_test;

struct StepRun {
  double settling_s = -1;     // from the step until |error| stays within 10% of the step
  double pre_step_max = 0;    // largest |disturbance estimate| before the step
  double final_mean_err = 0;  // mean (estimate - step) over the last 3 s
  double final_max_err = 0;
};

// Simulates the model in double with a disturbance step of `step` m/s^2 at t = 1 s and feeds the
// filter its velocity, optionally with Gaussian noise of `noise_std`. `input(k)` is the known
// input at step k, passed to both.
template <typename Input>
StepRun run_disturbance_step(double step, double noise_std, Input input, double duration_s) {
  const AxisModelParams params = horizontal_params();
  const AxisModel model = AxisModel::make(params);
  const ModelD md(params);
  const KalmanConfig cfg = horizontal_config();
  AxisKalmanFilter kf;
  kf.init(&model, &cfg, StateVec::Zero());
  Gaussian noise(12345u);
  VecD x = VecD::Zero();
  const int n = steps_for(duration_s);
  const int k_step = steps_for(1.0);
  const int k_tail = n - steps_for(3.0);
  StepRun run;
  int last_outside = 0;
  double sum = 0;
  for (int k = 1; k <= n; ++k) {
    const double u = input(k - 1);
    x = md.step(x, u);
    if (k == k_step) x[kAccDisturbance] = step;
    kf.predict(static_cast<Real>(u));
    const double z = x[kVel] + noise_std * noise();
    EXPECT_EQ(kf.correct(static_cast<Real>(z)), SampleVerdict::kAccepted);
    const double est = static_cast<double>(kf.state()[kAccDisturbance]);
    if (k < k_step) {
      run.pre_step_max = std::max(run.pre_step_max, std::abs(est));
    } else if (std::abs(est - step) > 0.1 * std::abs(step)) {
      last_outside = k;
    }
    if (k > k_tail) {
      sum += est - step;
      run.final_max_err = std::max(run.final_max_err, std::abs(est - step));
    }
  }
  run.settling_s = (last_outside + 1 - k_step) * kPeriod;
  run.final_mean_err = sum / (n - k_tail);
  return run;
}

// Settling of the disturbance estimate with the vehicle file's horizontal tuning (process noise
// [1e-6, 1e-6, 1e-5, 1e-5, 2e-6], measurement noise 0.0025) after a 0.3 m/s^2 step at t = 1 s.
// Input zero: the simulated vehicle drifts away open loop (4 m/s after 15 s), which is why these
// runs use the filter's default (unbounded) sample range instead of the sensor's +-1.5 m/s.
constexpr double kStep = 0.3;
// Measured: 1.49 s noise-free (the same with the known input below); with noise std 0.05 m/s,
// 1.21 s for the seed used here and 1.21..1.93 s over seeds 1..29. Allow 2.0 s noise-free, 3.0 s
// with noise; and at least 1.0 s, so a filter much faster than this tuning is noticed too.
constexpr double kSettlingNoiseFree = 2.0;
constexpr double kSettlingNoisy = 3.0;
constexpr double kSettlingAtLeast = 1.0;
constexpr auto kZeroInput = [](int) { return 0.0; };

TEST(KalmanDisturbance, StepIsEstimatedNoiseFree) {
  const StepRun r = run_disturbance_step(kStep, 0, kZeroInput, 15.0);
  EXPECT_EQ(r.pre_step_max, 0.0);  // zero measurements of a zero state
  EXPECT_LT(r.settling_s, kSettlingNoiseFree);
  EXPECT_GT(r.settling_s, kSettlingAtLeast);
  // Offset-free: measured final errors below 4e-5 m/s^2.
  EXPECT_LT(std::abs(r.final_mean_err), 1e-3);
  EXPECT_LT(r.final_max_err, 1e-3);
}

TEST(KalmanDisturbance, StepIsEstimatedWithKnownInput) {
  // A controller-like input passed to the simulation and to predict(): a sine the filter must
  // attribute to the input, not to the disturbance, and from t = 1.5 s the input that cancels the
  // step (which keeps the simulated velocity within the sensor's range).
  const AxisModel model = AxisModel::make(horizontal_params());
  const double cancel = static_cast<double>(model.steady_input(Real(-kStep)));
  const auto input = [cancel](int k) {
    const double t = k * kPeriod;
    return 100.0 * std::sin(2.0 * t) + (t >= 1.5 ? cancel : 0.0);
  };
  const StepRun r = run_disturbance_step(kStep, 0, input, 15.0);
  EXPECT_LT(r.pre_step_max, 1e-4);  // measured 2e-8: the input is not mistaken for a disturbance
  EXPECT_LT(r.settling_s, kSettlingNoiseFree);
  EXPECT_GT(r.settling_s, kSettlingAtLeast);
  EXPECT_LT(std::abs(r.final_mean_err), 1e-3);
  EXPECT_LT(r.final_max_err, 1e-3);
}

TEST(KalmanDisturbance, StepIsEstimatedWithNoise) {
  const StepRun r = run_disturbance_step(kStep, 0.05, kZeroInput, 15.0);
  // Measured for this seed: mean error over the last 3 s 2.7e-4, largest 0.012, before the step
  // at most 0.034 (over seeds 1..29: |mean| <= 0.002, largest <= 0.017, before <= 0.086).
  EXPECT_LT(r.settling_s, kSettlingNoisy);
  EXPECT_LT(std::abs(r.final_mean_err), 0.01);
  EXPECT_LT(r.final_max_err, 0.1 * kStep);
  EXPECT_LT(r.pre_step_max, 0.15);
}

// ---------------------------------------------------------------------------------------------
// Rejected samples and predict-only steps

TEST(KalmanRejection, BadSamplesAreCountedAndNeverFedIn) {
  const AxisModel model = AxisModel::make(horizontal_params());
  KalmanConfig cfg = horizontal_config();
  cfg.valid_min = Real(-1.5);
  cfg.valid_max = Real(1.5);
  AxisKalmanFilter kf;
  StateVec x0;
  x0 << Real(0.2), Real(0.1), Real(0.05), Real(0.03), Real(0.02);
  kf.init(&model, &cfg, x0);
  kf.predict(Real(50));
  const StateVec x_pred = kf.state();
  const StateMat p_pred = kf.covariance();

  const Real inf = std::numeric_limits<Real>::infinity();
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_EQ(kf.correct(nan), SampleVerdict::kNotFinite);
  EXPECT_EQ(kf.correct(-nan), SampleVerdict::kNotFinite);
  EXPECT_EQ(kf.correct(inf), SampleVerdict::kNotFinite);
  EXPECT_EQ(kf.correct(-inf), SampleVerdict::kNotFinite);
  EXPECT_EQ(kf.correct(std::nextafter(Real(1.5), inf)), SampleVerdict::kOutOfRange);
  EXPECT_EQ(kf.correct(std::nextafter(Real(-1.5), -inf)), SampleVerdict::kOutOfRange);
  EXPECT_EQ(kf.correct(Real(40)), SampleVerdict::kOutOfRange);
  EXPECT_EQ(kf.correct(std::numeric_limits<Real>::max()), SampleVerdict::kOutOfRange);
  EXPECT_EQ(kf.correct(-std::numeric_limits<Real>::max()), SampleVerdict::kOutOfRange);
  expect_state_eq(kf.state(), x_pred);
  expect_cov_eq(kf.covariance(), p_pred);
  EXPECT_EQ(kf.counters().not_finite, 4u);
  EXPECT_EQ(kf.counters().out_of_range, 5u);
  EXPECT_EQ(kf.counters().accepted, 0u);
  EXPECT_EQ(kf.counters().predict_only, 0u);

  kf.mark_predict_only();
  EXPECT_EQ(kf.counters().predict_only, 1u);
  expect_state_eq(kf.state(), x_pred);
  expect_cov_eq(kf.covariance(), p_pred);

  // The range is closed: its ends are accepted.
  EXPECT_EQ(kf.correct(Real(1.5)), SampleVerdict::kAccepted);
  EXPECT_NE(kf.state()[kVel], x_pred[kVel]);
  EXPECT_LT(kf.covariance()(kVel, kVel), p_pred(kVel, kVel));
  EXPECT_EQ(kf.correct(Real(-1.5)), SampleVerdict::kAccepted);
  EXPECT_EQ(kf.counters().accepted, 2u);
  EXPECT_EQ(kf.counters().not_finite, 4u);
  EXPECT_EQ(kf.counters().out_of_range, 5u);
  EXPECT_EQ(kf.counters().predict_only, 1u);
}

TEST(KalmanRejection, SampleGapIsPredictOnlyAndCovarianceGrows) {
  const AxisModel model = AxisModel::make(horizontal_params());
  const ModelD md(horizontal_params());
  KalmanConfig cfg = horizontal_config();
  cfg.valid_min = Real(-1.5);
  cfg.valid_max = Real(1.5);
  AxisKalmanFilter kf;
  kf.init(&model, &cfg, StateVec::Zero());
  const Real v = Real(0.2);
  const auto input = [](int k) { return static_cast<Real>(80.0 * std::sin(0.05 * k)); };
  int k = 0;
  for (; k < steps_for(10.0); ++k) {
    kf.predict(input(k));
    ASSERT_EQ(kf.correct(v), SampleVerdict::kAccepted);
  }
  // A gap of 1 s: a dropout reported as NaN, then no samples at all.
  const int gap = steps_for(1.0);
  StateVec x_model = kf.state();
  MatD p_ref = widen(kf.covariance());
  const MatD q = diag_of(cfg.process_noise);
  double var_prev = static_cast<double>(kf.covariance()(kVel, kVel));
  const double var_before = var_prev;
  for (int g = 0; g < gap; ++g, ++k) {
    kf.predict(input(k));
    x_model = model.step(x_model, input(k));
    p_ref = md.a * p_ref * md.a.transpose() + q;
    if (g < 10) {
      ASSERT_EQ(kf.correct(std::numeric_limits<Real>::quiet_NaN()), SampleVerdict::kNotFinite);
    }
    kf.mark_predict_only();
    expect_state_eq(kf.state(), x_model);
    const double var = static_cast<double>(kf.covariance()(kVel, kVel));
    EXPECT_GT(var, var_prev) << "step " << g << " of the gap";
    EXPECT_GT(kf.covariance()(kPos, kPos), 0);
    var_prev = var;
  }
  EXPECT_LT(normalized_max_error(widen(kf.covariance()), p_ref, 0), 1e-4);
  EXPECT_GT(var_prev, 2 * var_before);
  for (int i = 0; i < kStates; ++i) {
    EXPECT_GT(kf.covariance()(i, i), 0) << "P(" << i << "," << i << ")";
  }
  EXPECT_EQ(kf.counters().predict_only, static_cast<std::uint32_t>(gap));
  EXPECT_EQ(kf.counters().not_finite, 10u);
  EXPECT_EQ(kf.counters().accepted, static_cast<std::uint32_t>(steps_for(10.0)));

  // Samples again: the variance falls back toward its steady value.
  for (int j = 0; j < steps_for(2.0); ++j, ++k) {
    kf.predict(input(k));
    ASSERT_EQ(kf.correct(v), SampleVerdict::kAccepted);
  }
  EXPECT_LT(kf.covariance()(kVel, kVel), 1.1 * var_before);
}

// ---------------------------------------------------------------------------------------------
// Altitude: position measurements, -g offset

TEST(KalmanAltitude, HoverAtConstantAltitudeStaysPut) {
  const AxisModel model = AxisModel::make(altitude_params());
  const KalmanConfig cfg = altitude_config();
  const Real hover_u = model.steady_input(Real(kGravity));
  // Hover holds a_u at g (392.8 PPM units, ~393 in the vehicle file).
  EXPECT_NEAR(hover_u, 9.8 * (1 - 0.9519) / 0.0012, 0.01);
  StateVec x0;
  x0 << Real(1.0), 0, 0, Real(kGravity), 0;
  AxisKalmanFilter kf;
  kf.init(&model, &cfg, x0);
  kf.predict(hover_u);
  EXPECT_NEAR(kf.state()[kAcc], 0, 1e-5);  // a_u + a_d - g
  EXPECT_NEAR(kf.state()[kAccInput], kGravity, 1e-4);
  double worst_alt = 0;
  double worst_acc = 0;
  for (int k = 0; k < steps_for(10.0); ++k) {
    if (k > 0) kf.predict(hover_u);
    ASSERT_EQ(kf.correct(Real(1.0)), SampleVerdict::kAccepted);
    worst_alt = std::max(worst_alt, std::abs(static_cast<double>(kf.state()[kPos]) - 1.0));
    worst_acc = std::max(worst_acc, std::abs(static_cast<double>(kf.state()[kAcc])));
  }
  EXPECT_LT(worst_alt, 1e-4);
  EXPECT_LT(worst_acc, 1e-3);
  EXPECT_NEAR(kf.state()[kVel], 0, 1e-4);
  EXPECT_NEAR(kf.state()[kAccInput], kGravity, 1e-3);
  EXPECT_NEAR(kf.state()[kAccDisturbance], 0, 1e-3);
  // A sample below the sonar's range (on the ground) is rejected, not fed in.
  const StateVec x_before = kf.state();
  EXPECT_EQ(kf.correct(Real(0.2)), SampleVerdict::kOutOfRange);
  expect_state_eq(kf.state(), x_before);
}

TEST(KalmanAltitude, ClimbAtConstantRateIsTracked) {
  // A 0.5 m/s climb from 1 m measured by position only: the velocity is estimated from it.
  const AxisModel model = AxisModel::make(altitude_params());
  const KalmanConfig cfg = altitude_config();
  const Real hover_u = model.steady_input(Real(kGravity));
  StateVec x0;
  x0 << Real(1.0), 0, 0, Real(kGravity), 0;
  AxisKalmanFilter kf;
  kf.init(&model, &cfg, x0);
  // The climb is first read as an upward disturbance, which the small disturbance noise (1e-6)
  // lets go only slowly. Measured at 6 s: position 0.9 mm behind, velocity 0.512 m/s, acceleration
  // 0.033 m/s^2; at 3 s: 0.530 m/s, 0.081 m/s^2.
  const int n = steps_for(6.0);
  double vel_err_half = 0;
  double acc_half = 0;
  for (int k = 1; k <= n; ++k) {
    kf.predict(hover_u);
    ASSERT_EQ(kf.correct(static_cast<Real>(1.0 + 0.5 * k * kPeriod)), SampleVerdict::kAccepted);
    if (k == n / 2) {
      vel_err_half = std::abs(static_cast<double>(kf.state()[kVel]) - 0.5);
      acc_half = std::abs(static_cast<double>(kf.state()[kAcc]));
    }
  }
  EXPECT_NEAR(kf.state()[kPos], 1.0 + 0.5 * n * kPeriod, 2e-3);
  EXPECT_NEAR(kf.state()[kVel], 0.5, 0.02);
  EXPECT_NEAR(kf.state()[kAcc], 0, 0.05);
  EXPECT_LT(std::abs(static_cast<double>(kf.state()[kVel]) - 0.5), 0.6 * vel_err_half);
  EXPECT_LT(std::abs(static_cast<double>(kf.state()[kAcc])), 0.6 * acc_half);
}

TEST(KalmanAltitude, ShortSonarReadingBoundsTheEstimateFromAbove) {
  const AxisModel model = AxisModel::make(altitude_params());
  KalmanConfig cfg = altitude_config();
  cfg.below_range_is_bound = true;
  StateVec x0 = StateVec::Zero();
  x0[kPos] = 1.0f;  // the estimate believes 1 m while the vehicle sits in the sonar's blind zone
  x0[kAccInput] = 9.8f;
  AxisKalmanFilter f;
  f.init(&model, &cfg, x0);
  for (int k = 0; k < 50; ++k) {
    f.predict(model.steady_input(9.8f));
    EXPECT_EQ(f.correct(0.2f), SampleVerdict::kOutOfRange);  // "closer than 0.3 m"
  }
  EXPECT_LT(f.state()[kPos], 0.4f);
  // Used only while the estimate was above the bound.
  const std::uint32_t bounded = f.counters().bounded;
  EXPECT_GT(bounded, 5u);
  EXPECT_LT(bounded, 50u);
  EXPECT_EQ(f.counters().out_of_range, 50u);
  EXPECT_EQ(f.counters().accepted, 0u);
  // No echo at all (0) says nothing, and an estimate already below the bound is left alone.
  f.predict(model.steady_input(9.8f));
  const StateVec predicted = f.state();
  EXPECT_EQ(f.correct(0.0f), SampleVerdict::kOutOfRange);
  expect_state_eq(f.state(), predicted);
  EXPECT_EQ(f.correct(0.25f), SampleVerdict::kOutOfRange);
  EXPECT_EQ(f.counters().bounded, bounded);
  // Without the option a short reading is only rejected.
  cfg.below_range_is_bound = false;
  AxisKalmanFilter g;
  g.init(&model, &cfg, x0);
  g.predict(model.steady_input(9.8f));
  const StateVec g_predicted = g.state();
  g.correct(0.2f);
  expect_state_eq(g.state(), g_predicted);
}

}  // namespace
}  // namespace swarm::fw
