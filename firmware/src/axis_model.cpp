#include "swarm/firmware/axis_model.hpp"

namespace swarm::fw {

AxisModel AxisModel::make(const AxisModelParams& p) {
  AxisModel m;
  m.params = p;
  m.a.setZero();
  m.a(kPos, kPos) = 1;
  m.a(kPos, kVel) = p.period_s;
  m.a(kVel, kVel) = 1;
  m.a(kVel, kAcc) = p.period_s;
  // The acceleration is not integrated: it is the sum of the input part and the disturbance.
  m.a(kAcc, kAccInput) = 1;
  m.a(kAcc, kAccDisturbance) = 1;
  m.a(kAccInput, kAccInput) = p.lag_pole;
  m.a(kAccDisturbance, kAccDisturbance) = 1;
  m.b.setZero();
  m.b(kAccInput) = p.input_gain;
  m.d.setZero();
  m.d(kAcc) = p.accel_offset_m_s2;
  return m;
}

Real AxisModel::steady_input(Real accel_m_s2) const {
  return accel_m_s2 * (Real(1) - params.lag_pole) / params.input_gain;
}

YawModel YawModel::make(const YawModelParams& p) {
  YawModel m;
  m.a << 1, p.period_s, 0, p.rate_pole;
  m.b << 0, p.rate_gain;
  return m;
}

}  // namespace swarm::fw
