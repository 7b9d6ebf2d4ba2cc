#include "swarm/firmware/ppm.hpp"

namespace swarm::fw {

namespace {

std::uint16_t pulse(const PpmConfig& c, Real neutral_us, Real offset_us) {
  Real w = neutral_us + offset_us;
  if (!(w == w)) w = neutral_us;
  w = clamp(w, c.min_us, c.max_us);
  return static_cast<std::uint16_t>(w + Real(0.5));
}

}  // namespace

PpmPulses ppm_pulses(const PpmConfig& c, const Real input[kAxes], Real yaw_rate_rad_s) {
  PpmPulses p;
  p.width_us[kPpmRoll] = pulse(c, c.roll_center_us, c.us_per_unit * input[0]);
  p.width_us[kPpmPitch] = pulse(c, c.pitch_center_us, c.us_per_unit * input[1]);
  p.width_us[kPpmThrust] = pulse(c, c.thrust_idle_us, c.us_per_unit * input[2]);
  p.width_us[kPpmYaw] = pulse(c, c.yaw_center_us, c.yaw_us_per_rad_s * yaw_rate_rad_s);
  return p;
}

void ppm_inputs(const PpmConfig& c, const PpmPulses& p, Real input[kAxes], Real& yaw_rate_rad_s) {
  input[0] = (Real(p.width_us[kPpmRoll]) - c.roll_center_us) / c.us_per_unit;
  input[1] = (Real(p.width_us[kPpmPitch]) - c.pitch_center_us) / c.us_per_unit;
  input[2] = (Real(p.width_us[kPpmThrust]) - c.thrust_idle_us) / c.us_per_unit;
  yaw_rate_rad_s = (Real(p.width_us[kPpmYaw]) - c.yaw_center_us) / c.yaw_us_per_rad_s;
}

}  // namespace swarm::fw
