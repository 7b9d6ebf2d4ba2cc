#include "swarm/agent/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarm::agent {

namespace {
double quantise(double v, double q) { return q > 0 ? std::round(v / q) * q : v; }
}  // namespace

Sensors::Sensors(const SensorConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {
  // Start the bias from its stationary distribution and the sensors at random phases.
  for (double& b : bias_) b = normal(config_.flow.bias_std_m_s * config_.noise_scale);
  next_flow_s_ = uniform(0, 1.0 / config_.flow.rate_hz);
  next_sonar_s_ = uniform(0, 1.0 / config_.sonar.rate_hz);
}

void Sensors::observe(double t, const PlantState& truth) {
  history_.push_back({t, truth.position_m, truth.velocity_m_s});
  // Keep enough history for the longest latency plus one step.
  const double keep = std::max(config_.flow.latency_max_s, config_.sonar.latency_max_s) + 0.05;
  while (history_.size() > 2 && history_[1].t < t - keep) history_.pop_front();
  // Bias random walk (first-order Gauss-Markov), advanced to t.
  const double dt = t - bias_time_s_;
  if (dt > 0) {
    const double phi = std::exp(-dt / config_.flow.bias_time_s);
    const double std = config_.flow.bias_std_m_s * config_.noise_scale * std::sqrt(1 - phi * phi);
    for (double& b : bias_) b = b * phi + normal(std);
    bias_time_s_ = t;
  }
  schedule(t);
}

Sensors::TruthPoint Sensors::truth_at(double t) const {
  if (t <= history_.front().t) return history_.front();
  for (std::size_t i = 1; i < history_.size(); ++i) {
    if (history_[i].t >= t) {
      const TruthPoint& a = history_[i - 1];
      const TruthPoint& b = history_[i];
      const double w = (t - a.t) / (b.t - a.t);
      TruthPoint p{t, {}, {}};
      for (int k = 0; k < 3; ++k) {
        p.position[k] = a.position[k] + w * (b.position[k] - a.position[k]);
        p.velocity[k] = a.velocity[k] + w * (b.velocity[k] - a.velocity[k]);
      }
      return p;
    }
  }
  return history_.back();
}

// Creates every measurement taken up to time t; each arrives after its latency.
void Sensors::schedule(double t) {
  const FlowConfig& f = config_.flow;
  const double scale = config_.noise_scale;
  while (next_flow_s_ <= t) {
    const TruthPoint p = truth_at(next_flow_s_);
    Pending s{next_flow_s_ + uniform(f.latency_min_s, f.latency_max_s), true, {0, 0}};
    for (int k = 0; k < 2; ++k) {
      const double v = p.velocity[k];
      if (std::fabs(v) > f.reliable_speed_m_s && uniform(0, 1) < f.bad_probability) {
        // The correlation fails: either no reading at all or a wildly wrong one.
        s.value[k] = uniform(0, 1) < 0.5 ? std::numeric_limits<double>::quiet_NaN()
                                         : uniform(-3 * std::fabs(v), 3 * std::fabs(v));
        ++counters_.flow_garbage;
      } else {
        s.value[k] = quantise(v + bias_[k] + normal(f.noise_std_m_s * scale), f.quantum_m_s);
      }
    }
    pending_.push_back(s);
    ++counters_.flow_samples;
    next_flow_s_ += (1 + uniform(-f.jitter_fraction, f.jitter_fraction)) / f.rate_hz;
  }
  const SonarConfig& so = config_.sonar;
  while (next_sonar_s_ <= t) {
    const TruthPoint p = truth_at(next_sonar_s_);
    Pending s{next_sonar_s_ + uniform(so.latency_min_s, so.latency_max_s), false, {0, 0}};
    const double z = p.position[2];
    if (z < so.min_range_m || z > so.max_range_m) {
      s.value[0] = z < so.min_range_m ? so.too_close_reading_m : so.no_echo_reading_m;
      ++counters_.sonar_out_of_range;
    } else {
      s.value[0] = quantise(z + normal(so.noise_std_m * scale), so.quantum_m);
    }
    pending_.push_back(s);
    ++counters_.sonar_samples;
    next_sonar_s_ += (1 + uniform(-so.jitter_fraction, so.jitter_fraction)) / so.rate_hz;
  }
}

fw::SensorSample Sensors::collect(double t) {
  fw::SensorSample out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (it->arrival_s > t) {
      ++it;
      continue;
    }
    if (it->flow ? faults_.flow_stopped : faults_.sonar_stopped) {
      ++counters_.withheld;
    } else if (it->flow) {
      if (out.flow_fresh) ++counters_.superseded;
      out.flow_fresh = true;
      out.flow_velocity_m_s[0] = static_cast<fw::Real>(it->value[0]);
      out.flow_velocity_m_s[1] = static_cast<fw::Real>(it->value[1]);
    } else {
      if (out.sonar_fresh) ++counters_.superseded;
      out.sonar_fresh = true;
      out.sonar_altitude_m = static_cast<fw::Real>(it->value[0]);
    }
    it = pending_.erase(it);
  }
  return out;
}

}  // namespace swarm::agent
