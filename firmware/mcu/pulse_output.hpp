// The stabilisation board's four receiver inputs (roll, pitch, thrust, yaw rate) as RC pulses on
// TIM3 channels 1-4 (PA6, PA7, PB0, PB1, alternate function 2): a 1 us tick, one frame every
// frame_us, each channel high for its pulse width. The widths come from fw::ppm_pulses; a new
// width takes effect at the next frame (preloaded compare registers), so no pulse is ever cut.
#pragma once

#include <cstdint>

#include "swarm/firmware/ppm.hpp"

namespace swarm::mcu {

struct PulseOutput {
  static void start(std::uint32_t frame_us, const fw::PpmPulses& initial);
  static void set(const fw::PpmPulses& pulses);
  // What the timer holds: its compare registers, prescaler and period, read back.
  static fw::PpmPulses current();
  static std::uint32_t prescaler();
  static std::uint32_t period_ticks();
};

}  // namespace swarm::mcu
