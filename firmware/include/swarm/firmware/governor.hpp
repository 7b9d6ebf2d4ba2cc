// Input governor (thesis ch. 7.2.1): rewrites the desired position trajectory so that it starts at
// the vehicle's state and changes no faster than the speed limit, so the MPC never needs state
// constraints. The limit is per axis because each optical-flow axis saturates on its own (the px4flow
// is reliable up to 0.35 m/s).
//
// The governed position is a state: it is set to the vehicle's position when the governor is engaged
// and then advances toward the raw reference by at most limit*period per step, so a small tracking
// error stays visible to the controller instead of being erased every step.
#pragma once

#include "swarm/firmware/reference.hpp"

namespace swarm::fw {

struct GovernorConfig {
  bool enabled = true;
  Real period_s = Real(0.0114);
  Real speed_limit_m_s[kAxes] = {Real(0.35), Real(0.35), Real(0.5)};
};

class Governor {
 public:
  void init(const GovernorConfig* config, const Real position[kAxes]);
  void reset(const Real position[kAxes]);
  // Writes the governed preview of `raw` into `out` and advances the governor by one step.
  // With the governor disabled, out is raw. A window holding a NaN or an infinity is refused:
  // false, and neither `out` nor the governor is changed.
  bool apply(const ReferenceWindow& raw, ReferenceWindow& out);
  Real position(int axis) const { return position_[axis]; }

 private:
  const GovernorConfig* config_ = nullptr;
  Real position_[kAxes] = {0, 0, 0};
};

}  // namespace swarm::fw
