#include "swarm/firmware/governor.hpp"

namespace swarm::fw {

void Governor::init(const GovernorConfig* config, const Real position[kAxes]) {
  config_ = config;
  reset(position);
}

void Governor::reset(const Real position[kAxes]) {
  for (int a = 0; a < kAxes; ++a) position_[a] = position[a];
}

void Governor::apply(const ReferenceWindow& raw, ReferenceWindow& out) {
  if (!config_->enabled) {
    out = raw;
    for (int a = 0; a < kAxes; ++a) position_[a] = raw.pos[a][0];
    return;
  }
  for (int a = 0; a < kAxes; ++a) {
    const Real max_step = config_->speed_limit_m_s[a] * config_->period_s;
    const HorizonVec& ra = raw.pos[a];
    // Common case first: the raw window starts within reach and never moves faster than the
    // limit. Checked with whole-vector operations, then copied.
    const Real first = ra[0] - position_[a];
    if (first <= max_step && first >= -max_step &&
        (ra.tail<kHorizon - 1>() - ra.head<kHorizon - 1>()).cwiseAbs().maxCoeff() <= max_step) {
      out.pos[a] = ra;
      position_[a] = ra[0];
      continue;
    }
    const Real* r = ra.data();
    Real* g = out.pos[a].data();
    Real prev = position_[a];
    int i = 0;
    while (i < kHorizon) {
      // Rate-limited approach until the governed path meets the raw one...
      for (; i < kHorizon; ++i) {
        const Real delta = r[i] - prev;
        if (delta <= max_step && delta >= -max_step) {
          // Within reach: take the raw value itself (prev + delta can miss it by a rounding step).
          prev = r[i];
          g[i] = prev;
          ++i;
          break;
        }
        prev += delta > 0 ? max_step : -max_step;
        g[i] = prev;
      }
      // ...then follow it while it is itself within the limit: the common case (a feasible
      // trajectory), and free of the step-to-step dependency of the approach phase.
      for (; i < kHorizon; ++i) {
        const Real delta = r[i] - prev;
        if (delta > max_step || delta < -max_step) break;
        prev = r[i];
        g[i] = prev;
      }
    }
    position_[a] = g[0];
  }
}

}  // namespace swarm::fw
