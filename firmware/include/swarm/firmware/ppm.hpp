// The actuator command as the stabilisation board reads it: four RC pulses, one per receiver input
// (roll, pitch, thrust, yaw rate). The model's inputs are pulse offsets from each input's mean
// pulse in timer ticks (us_per_unit microseconds each), thrust from its idle pulse; the yaw rate
// scales into its own pulse. Every pulse is held inside [min_us, max_us], the range the board
// accepts; the vehicle reader refuses a vehicle whose MPC box maps outside it.
#pragma once

#include <cstdint>

#include "swarm/firmware/types.hpp"

namespace swarm::fw {

inline constexpr int kPpmChannels = 4;
enum PpmChannel : std::uint8_t { kPpmRoll = 0, kPpmPitch = 1, kPpmThrust = 2, kPpmYaw = 3 };

struct PpmConfig {
  Real frame_us = 20000;        // one frame of the four pulses (50 Hz)
  Real us_per_unit = 1;         // pulse width per model input unit
  Real roll_center_us = 1500;   // x input 0
  Real pitch_center_us = 1500;  // y input 0
  Real thrust_idle_us = 1100;   // thrust input 0: motors at idle
  Real yaw_center_us = 1500;    // yaw rate 0
  Real yaw_us_per_rad_s = 200;  // pulse per rad/s of commanded yaw rate
  Real min_us = 1000;
  Real max_us = 2000;
};

struct PpmPulses {
  std::uint16_t width_us[kPpmChannels] = {0, 0, 0, 0};
};

// The pulses for the core's output (input x, y, thrust and the yaw rate), rounded to 1 us. A NaN
// (which the core never commands) gives the neutral pulse: centre, or idle for thrust.
PpmPulses ppm_pulses(const PpmConfig& c, const Real input[kAxes], Real yaw_rate_rad_s);

// The inverse, for a hardware-in-the-loop plant that reads the pulses: the inputs they stand for.
void ppm_inputs(const PpmConfig& c, const PpmPulses& p, Real input[kAxes], Real& yaw_rate_rad_s);

}  // namespace swarm::fw
