// The desired position over the prediction horizon, one row per axis: pos[a][i] is the desired
// position on axis a at i+1 control steps from now. The caller (vehicle loop) samples its trajectory
// into it every step; the core never evaluates time itself.
#pragma once

#include <Eigen/Core>

#include "swarm/firmware/types.hpp"

namespace swarm::fw {

using HorizonVec = Eigen::Matrix<Real, kHorizon, 1>;

struct ReferenceWindow {
  HorizonVec pos[kAxes];

  void fill_constant(const Real position[kAxes]) {
    for (int a = 0; a < kAxes; ++a) pos[a].setConstant(position[a]);
  }
};

}  // namespace swarm::fw
