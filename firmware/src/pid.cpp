#include "swarm/firmware/pid.hpp"

namespace swarm::fw {

Real AxisPid::step(const PidConfig& c, Real period_s, const PidInput& in) {
  const Real speed = clamp(c.position_gain * (in.reference_m - in.position_m) +
                               c.feedforward * in.reference_velocity_m_s,
                           -c.speed_limit_m_s, c.speed_limit_m_s);
  const Real error = speed - in.velocity_m_s;
  const Real unsaturated = in.feedforward_input + c.velocity_gain * error + integral_ -
                           c.acceleration_gain * in.acceleration_m_s2;
  const Real out = clamp(unsaturated, c.input_min, c.input_max);
  // Integrate only while that does not push further into saturation: no wind-up.
  const Real increment = c.velocity_integral_gain * error * period_s;
  const bool pushing_up = unsaturated >= c.input_max && increment > 0;
  const bool pushing_down = unsaturated <= c.input_min && increment < 0;
  if (!pushing_up && !pushing_down) integral_ += increment;
  return out;
}

}  // namespace swarm::fw
