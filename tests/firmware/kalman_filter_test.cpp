// AxisKalmanFilter (float) checked against analytic results and an independent double-precision
// reference: the model matrices are written out here from the thesis's eq. (40) instead of taken
// from AxisModel::make, the covariance propagation and the Riccati recursion are recomputed in
// double, and measurement sequences come from simulating the same model in double. Only fixed-size
// Eigen types are used, since EIGEN_NO_MALLOC is defined for everything that links the core.
#include "swarm/firmware/kalman_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace swarm::fw {
namespace {

using MatD = Eigen::Matrix<double, kStates, kStates>;
using VecD = Eigen::Matrix<double, kStates, 1>;

constexpr double kPeriod = 0.0114;
constexpr double kGravity = 9.8;

AxisModelParams horizontal_params() { return AxisModelParams{}; }  // defaults are eq. (40)

AxisModelParams altitude_params() {
  AxisModelParams p;
  p.lag_pole = Real(0.9519);
  p.input_gain = Real(0.0012);
  p.accel_offset_m_s2 = Real(-kGravity);
  return p;
}

// estimator.horizontal of configs/vehicles/tricopter-2015.yaml, without its sensor range (the
// open-loop simulations below leave it) unless a test asks for it.
KalmanConfig horizontal_config() {
  KalmanConfig c;
  const Real q[kStates] = {Real(1e-6), Real(1e-6), Real(1e-5), Real(1e-5), Real(2e-6)};
  std::copy(q, q + kStates, c.process_noise);
  c.measurement_noise = Real(0.0025);
  c.measured_state = kVel;
  const Real p0[kStates] = {Real(1e-4), Real(1e-4), Real(1e-2), Real(1e-2), Real(1e-2)};
  std::copy(p0, p0 + kStates, c.initial_variance);
  return c;
}

// estimator.altitude of the same file, sonar range included.
KalmanConfig altitude_config() {
  KalmanConfig c;
  const Real q[kStates] = {Real(1e-6), Real(1e-5), Real(1e-4), Real(1e-4), Real(1e-6)};
  std::copy(q, q + kStates, c.process_noise);
  c.measurement_noise = Real(1e-4);
  c.measured_state = kPos;
  c.valid_min = Real(0.3);
  c.valid_max = Real(4.0);
  const Real p0[kStates] = {Real(1e-4), Real(1e-4), Real(1e-2), Real(1e-2), Real(1e-2)};
  std::copy(p0, p0 + kStates, c.initial_variance);
  return c;
}

// The model in double, written out from eq. (40) (and eq. (9) for the -g term), not from
// AxisModel::make. The parameters are the float values the filter uses, widened exactly.
struct ModelD {
  MatD a = MatD::Zero();
  VecD b = VecD::Zero();
  VecD d = VecD::Zero();

  explicit ModelD(const AxisModelParams& p) {
    const double t = static_cast<double>(p.period_s);
    // p' = p + T v;  v' = v + T a;  a' = a_u + a_d (+ offset);  a_u' = P1 a_u + P2 u;  a_d' = a_d.
    a(0, 0) = 1;
    a(0, 1) = t;
    a(1, 1) = 1;
    a(1, 2) = t;
    a(2, 3) = 1;
    a(2, 4) = 1;
    a(3, 3) = static_cast<double>(p.lag_pole);
    a(4, 4) = 1;
    b(3) = static_cast<double>(p.input_gain);
    d(2) = static_cast<double>(p.accel_offset_m_s2);
  }
  VecD step(const VecD& x, double u) const { return a * x + b * u + d; }
};

MatD diag_of(const Real v[kStates]) {
  MatD m = MatD::Zero();
  for (int i = 0; i < kStates; ++i) m(i, i) = static_cast<double>(v[i]);
  return m;
}

MatD widen(const StateMat& m) { return m.cast<double>(); }
VecD widen(const StateVec& v) { return v.cast<double>(); }

// Largest |a_ij - b_ij| / sqrt(b_ii b_jj) over the rows and columns from `first` on: the error in
// units of the reference's standard deviations, so tiny and large entries count alike.
double normalized_max_error(const MatD& a, const MatD& b, int first) {
  double worst = 0;
  for (int i = first; i < kStates; ++i) {
    for (int j = first; j < kStates; ++j) {
      worst = std::max(worst, std::abs(a(i, j) - b(i, j)) / std::sqrt(b(i, i) * b(j, j)));
    }
  }
  return worst;
}

// One Riccati step of the predicted covariance: P+ = A (P - P h h' P / (h' P h + R)) A' + Q.
MatD riccati_step(const ModelD& m, const MatD& p, const MatD& q, double r, int measured) {
  const VecD ph = p.col(measured);
  const MatD posterior = p - ph * ph.transpose() / (p(measured, measured) + r);
  return m.a * posterior * m.a.transpose() + q;
}

// Standard normal samples from std::mt19937 by Box-Muller, so the sequence is the same with every
// standard library (std::normal_distribution is implementation-defined).
class Gaussian {
 public:
  explicit Gaussian(std::uint32_t seed) : gen_(seed) {}
  double operator()() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(gen_()) + 0.5) / 4294967296.0;
    const double u2 = (static_cast<double>(gen_()) + 0.5) / 4294967296.0;
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 6.283185307179586 * u2;
    spare_ = radius * std::sin(angle);
    have_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  std::mt19937 gen_;
  double spare_ = 0;
  bool have_spare_ = false;
};

int steps_for(double seconds) { return static_cast<int>(std::lround(seconds / kPeriod)); }

void expect_state_eq(const StateVec& a, const StateVec& b) {
  for (int i = 0; i < kStates; ++i) EXPECT_EQ(a[i], b[i]) << "state " << i;
}

void expect_cov_eq(const StateMat& a, const StateMat& b) {
  for (int i = 0; i < kStates; ++i) {
    for (int j = 0; j < kStates; ++j) EXPECT_EQ(a(i, j), b(i, j)) << "P(" << i << "," << j << ")";
  }
}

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
