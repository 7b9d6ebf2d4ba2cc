#include "swarm/firmware/kalman_filter.hpp"

#include <cmath>

namespace swarm::fw {

void AxisKalmanFilter::init(const AxisModel* model, const KalmanConfig* config,
                            const StateVec& x0) {
  model_ = model;
  config_ = config;
  x_ = x0;
  p_.setZero();
  for (int i = 0; i < kStates; ++i) p_(i, i) = config->initial_variance[i];
  counters_ = KalmanCounters{};
  last_nis_ = 0;
}

void AxisKalmanFilter::predict(Real u) {
  x_ = model_->step(x_, u);
  const StateMat ap = model_->a * p_;
  p_.noalias() = ap * model_->a.transpose();
  for (int i = 0; i < kStates; ++i) p_(i, i) += config_->process_noise[i];
}

SampleVerdict AxisKalmanFilter::correct(Real z) {
  if (!std::isfinite(z)) {
    ++counters_.not_finite;
    return SampleVerdict::kNotFinite;
  }
  if (z < config_->valid_min || z > config_->valid_max) {
    ++counters_.out_of_range;
    const int m = config_->measured_state;
    if (config_->below_range_is_bound && z > 0 && z < config_->valid_min &&
        x_[m] > config_->valid_min) {
      update(config_->valid_min);
      ++counters_.bounded;
    }
    return SampleVerdict::kOutOfRange;
  }
  update(z);
  ++counters_.accepted;
  return SampleVerdict::kAccepted;
}

void AxisKalmanFilter::update(Real z) {
  // Scalar measurement of one state: the innovation covariance is a number, no inverse needed.
  const int m = config_->measured_state;
  const Real s = p_(m, m) + config_->measurement_noise;
  const StateVec k = p_.col(m) / s;
  const Real innovation = z - x_[m];
  last_nis_ = innovation * innovation / s;
  x_ += k * innovation;
  // Joseph-free update, then symmetrise: float rounding otherwise lets P drift asymmetric.
  const Eigen::Matrix<Real, 1, kStates> row = p_.row(m);
  p_.noalias() -= k * row;
  p_ = Real(0.5) * (p_ + p_.transpose()).eval();
}

}  // namespace swarm::fw
