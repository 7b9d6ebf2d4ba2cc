#include "swarm/agent/vehicle_config.hpp"

#include <fmt/format.h>

#include "swarm/firmware/vehicle_report.hpp"

#include <cmath>
#include <numbers>

namespace swarm::agent {

namespace {

using fw::Real;

constexpr double kBig = 1e9;
constexpr double kDeg = std::numbers::pi / 180.0;

Real real(double v) { return static_cast<Real>(v); }

void read_kalman(const config::ConfigNode& n, fw::KalmanConfig& k, int measured_state, double valid_min,
                 double valid_max) {
  const std::vector<double> q = n.numbers("process_noise",
                                          {k.process_noise, k.process_noise + fw::kStates},
                                          fw::kStates, fw::kStates, 0.0, kBig);
  for (int i = 0; i < fw::kStates; ++i) k.process_noise[i] = real(q[i]);
  k.measurement_noise = real(n.number("measurement_noise", k.measurement_noise, 1e-12, kBig));
  const std::vector<double> p0 = n.numbers(
      "initial_variance", {k.initial_variance, k.initial_variance + fw::kStates}, fw::kStates,
      fw::kStates, 0.0, kBig);
  for (int i = 0; i < fw::kStates; ++i) k.initial_variance[i] = real(p0[i]);
  k.measured_state = measured_state;
  k.valid_min = real(n.number("valid_min", valid_min, -kBig, kBig));
  k.valid_max = real(n.number("valid_max", valid_max, -kBig, kBig));
  if (!(k.valid_min < k.valid_max)) {
    throw config::ConfigError(n.file(), n.line(), n.path(), "valid_min must be below valid_max");
  }
}

void read_mpc(const config::ConfigNode& n, fw::MpcConfig& m) {
  m.position_weight = real(n.number("position_weight", m.position_weight, 0.0, kBig));
  m.terminal_weight = real(n.number("terminal_weight", m.terminal_weight, 0.0, kBig));
  m.input_weight = real(n.number("input_weight", m.input_weight, 1e-15, kBig));
  m.input_min = real(n.number("input_min", m.input_min, -1e6, 1e6));
  m.input_max = real(n.number("input_max", m.input_max, -1e6, 1e6));
  if (!(m.input_min < m.input_max)) {
    throw config::ConfigError(n.file(), n.line(), n.path(), "input_min must be below input_max");
  }
}

void read_pid(const config::ConfigNode& n, fw::PidConfig& p) {
  p.position_gain = real(n.number("position_gain", p.position_gain, 0.0, 100.0));
  p.feedforward = real(n.number("feedforward", p.feedforward, 0.0, 1.0));
  p.speed_limit_m_s = real(n.number("speed_limit_m_s", p.speed_limit_m_s, 0.01, 20.0));
  p.velocity_gain = real(n.number("velocity_gain", p.velocity_gain, 0.0, 1e6));
  p.velocity_integral_gain =
      real(n.number("velocity_integral_gain", p.velocity_integral_gain, 0.0, 1e6));
  p.acceleration_gain = real(n.number("acceleration_gain", p.acceleration_gain, 0.0, 1e6));
  p.input_min = real(n.number("input_min", p.input_min, -1e6, 1e6));
  p.input_max = real(n.number("input_max", p.input_max, -1e6, 1e6));
  if (!(p.input_min < p.input_max)) {
    throw config::ConfigError(n.file(), n.line(), n.path(), "input_min must be below input_max");
  }
}

// The pulses the board reads; the MPC's boxes (read before) must map inside the pulse range, or the
// board would be sent less than the controller believes it commands.
void read_ppm(const config::ConfigNode& n, fw::CoreConfig& c) {
  fw::PpmConfig& p = c.ppm;
  p.frame_us = real(n.number("frame_us", p.frame_us, 2500.0, 60000.0));
  p.us_per_unit = real(n.number("us_per_unit", p.us_per_unit, 0.01, 100.0));
  p.min_us = real(n.number("min_us", p.min_us, 100.0, 5000.0));
  p.max_us = real(n.number("max_us", p.max_us, 100.0, 5000.0));
  if (!(p.min_us < p.max_us) || p.max_us > p.frame_us) {
    throw config::ConfigError(n.file(), n.line(), n.path() + ".max_us",
                           "must be above min_us and within frame_us");
  }
  p.roll_center_us = real(n.number("roll_center_us", p.roll_center_us, p.min_us, p.max_us));
  p.pitch_center_us = real(n.number("pitch_center_us", p.pitch_center_us, p.min_us, p.max_us));
  p.thrust_idle_us = real(n.number("thrust_idle_us", p.thrust_idle_us, p.min_us, p.max_us));
  p.yaw_center_us = real(n.number("yaw_center_us", p.yaw_center_us, p.min_us, p.max_us));
  p.yaw_us_per_rad_s = real(n.number("yaw_us_per_rad_s", p.yaw_us_per_rad_s, 1.0, 2000.0));
  // Each command's range as pulse offsets from its neutral pulse [us].
  const double tilt_lo = p.us_per_unit * c.mpc_horizontal.input_min, tilt_hi = p.us_per_unit * c.mpc_horizontal.input_max;
  const double yaw = p.yaw_us_per_rad_s * c.yaw.max_rate_rad_s;
  const struct {
    const char* key;
    double neutral, lo, hi;
  } boxes[] = {
      {"mpc.horizontal (roll)", p.roll_center_us, tilt_lo, tilt_hi},
      {"mpc.horizontal (pitch)", p.pitch_center_us, tilt_lo, tilt_hi},
      {"mpc.altitude (thrust)", p.thrust_idle_us, p.us_per_unit * c.mpc_altitude.input_min,
       p.us_per_unit * c.mpc_altitude.input_max},
      {"yaw.max_rate_rad_s", p.yaw_center_us, -yaw, yaw},
  };
  for (const auto& b : boxes) {
    const double lo = b.neutral + b.lo, hi = b.neutral + b.hi;
    if (lo < p.min_us || hi > p.max_us) {
      throw config::ConfigError(n.file(), n.line(), n.path(),
                             fmt::format("{} maps to pulses of {:.0f}-{:.0f} us, outside min_us-max_us "
                                         "({:.0f}-{:.0f} us)", b.key, lo, hi, p.min_us, p.max_us));
    }
  }
}

}  // namespace

VehicleConfig read_vehicle(const config::ConfigNode& root) {
  VehicleConfig v;
  v.source = root.file();
  v.name = root.string("name", "unnamed");
  fw::CoreConfig& c = v.core;
  const double period = root.number("period_s", 0.0114, 1e-4, 1.0);
  c.period_s = real(period);

  const config::ConfigNode model = root.child("model");
  const config::ConfigNode mh = model.child("horizontal");
  c.horizontal.period_s = c.period_s;
  c.horizontal.lag_pole = real(mh.number("lag_pole", 0.9799, 0.5, 0.99999));
  c.horizontal.input_gain = real(mh.number("input_gain", 5.0719e-5, 1e-12, 1e3));
  c.horizontal.accel_offset_m_s2 = 0;
  const config::ConfigNode ma = model.child("altitude");
  c.altitude.period_s = c.period_s;
  c.altitude.lag_pole = real(ma.number("lag_pole", 0.9519, 0.5, 0.99999));
  c.altitude.input_gain = real(ma.number("input_gain", 0.0012, 1e-12, 1e3));
  c.altitude.accel_offset_m_s2 = -real(ma.number("gravity_m_s2", 9.8, 0.0, 30.0));
  const config::ConfigNode my = model.child("yaw");
  c.yaw.model.period_s = c.period_s;
  c.yaw.model.rate_pole = real(my.number("rate_pole", 0.9446, 0.5, 0.99999));
  c.yaw.model.rate_gain = real(my.number("rate_gain", 0.0554, 1e-9, 10.0));

  const config::ConfigNode est = root.child("estimator");
  read_kalman(est.child("horizontal"), c.kalman[0], fw::kVel, -1.5, 1.5);
  c.kalman[1] = c.kalman[0];
  read_kalman(est.child("altitude"), c.kalman[2], fw::kPos, 0.3, 4.0);
  c.kalman[2].below_range_is_bound = true;

  const config::ConfigNode gov = root.child("governor");
  c.governor.enabled = gov.boolean("enabled", true);
  c.governor.period_s = c.period_s;
  const double speed = gov.number("speed_limit_m_s", 0.35, 0.01, 10.0);
  c.governor.speed_limit_m_s[0] = c.governor.speed_limit_m_s[1] = real(speed);
  c.governor.speed_limit_m_s[2] = real(gov.number("vertical_speed_limit_m_s", 0.5, 0.01, 10.0));

  const config::ConfigNode mpc = root.child("mpc");
  fw::MpcConfig shape;
  shape.horizon_steps = mpc.integer("horizon_steps", fw::kHorizon, 1, fw::kHorizon);
  const std::vector<double> blocks =
      mpc.numbers("blocks", {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 10, 10, 10, 10, 10, 10, 10, 10, 10, 100},
                  1, fw::kBlocks, 1.0, fw::kHorizon);
  shape.block_count = static_cast<int>(blocks.size());
  int total = 0;
  for (std::size_t j = 0; j < blocks.size(); ++j) {
    if (blocks[j] != std::floor(blocks[j])) {
      throw config::ConfigError(mpc.file(), mpc.line(), mpc.path() + ".blocks",
                        "block lengths must be whole numbers of steps");
    }
    shape.block_lengths[j] = static_cast<std::uint16_t>(blocks[j]);
    total += shape.block_lengths[j];
  }
  if (total != shape.horizon_steps) {
    throw config::ConfigError(mpc.file(), mpc.line(), mpc.path() + ".blocks",
                      "block lengths add up to " + std::to_string(total) +
                          " steps, horizon_steps is " + std::to_string(shape.horizon_steps));
  }
  // A backstop: the QP terminates on its own, and an answer the cap cuts short is flagged.
  shape.max_iterations = mpc.integer("max_iterations", fw::MpcConfig{}.max_iterations, 1, 1000);
  c.mpc_horizontal = shape;
  c.mpc_horizontal.input_min = -300;
  c.mpc_horizontal.input_max = 300;
  read_mpc(mpc.child("horizontal"), c.mpc_horizontal);
  c.mpc_altitude = shape;
  c.mpc_altitude.input_min = 0;
  c.mpc_altitude.input_max = 800;
  const config::ConfigNode mpc_z = mpc.child("altitude");
  read_mpc(mpc_z, c.mpc_altitude);
  // The thrust box must leave room around hover, or the vehicle cannot hold its altitude.
  const double hover = fw::AxisModel::make(c.altitude).steady_input(-c.altitude.accel_offset_m_s2);
  if (!(c.mpc_altitude.input_min < 0.8 * hover && c.mpc_altitude.input_max > 1.2 * hover)) {
    throw config::ConfigError(mpc_z.file(), mpc_z.line(), mpc_z.path(),
                      "input_min/input_max must bracket the hover input " +
                          std::to_string(static_cast<int>(hover)) + " with 20% to spare");
  }

  const std::string controller = root.choice("controller", "mpc", {"mpc", "pid"});
  c.controller = controller == "pid" ? fw::ControllerKind::kPid : fw::ControllerKind::kMpc;
  const config::ConfigNode pid = root.child("pid");
  c.pid_horizontal.input_min = c.mpc_horizontal.input_min;
  c.pid_horizontal.input_max = c.mpc_horizontal.input_max;
  read_pid(pid.child("horizontal"), c.pid_horizontal);
  c.pid_altitude.speed_limit_m_s = c.governor.speed_limit_m_s[2];
  c.pid_altitude.input_min = c.mpc_altitude.input_min;
  c.pid_altitude.input_max = c.mpc_altitude.input_max;
  read_pid(pid.child("altitude"), c.pid_altitude);

  const config::ConfigNode yaw = root.child("yaw");
  c.yaw.heading_gain = real(yaw.number("heading_gain", 1.0, 0.0, 100.0));
  c.yaw.rate_damping = real(yaw.number("rate_damping", 0.2, 0.0, 100.0));
  c.yaw.max_rate_rad_s = real(yaw.number("max_rate_rad_s", 1.0, 0.01, 20.0));

  const config::ConfigNode flight = root.child("flight");
  c.takeoff_altitude_m = real(flight.number("takeoff_altitude_m", 1.0, 0.3, 4.0));
  c.takeoff_tolerance_m = real(flight.number("takeoff_tolerance_m", 0.05, 0.005, 0.2));
  c.landed_altitude_m = real(flight.number("landed_altitude_m", 0.08, 0.01, 0.3));
  c.flare_altitude_m = real(flight.number("flare_altitude_m", 0.45, 0.1, 2.0));
  c.touchdown_speed_m_s = real(flight.number("touchdown_speed_m_s", 0.12, 0.02, 0.5));
  c.max_acceleration_m_s2 = real(flight.number("max_acceleration_m_s2", 0.5, 0.01, 10.0));
  // Within the radio's position range, so that every plan inside the volume can be held and sent.
  const fw::FlightVolume volume;
  const double range = 65.0;
  const std::vector<double> vmin = flight.numbers("volume_min_m", {volume.min_m[0], volume.min_m[1], volume.min_m[2]},
                                                  3, 3, -range, range);
  const std::vector<double> vmax = flight.numbers("volume_max_m", {volume.max_m[0], volume.max_m[1], volume.max_m[2]},
                                                  3, 3, -range, range);
  for (int a = 0; a < 3; ++a) {
    if (vmin[a] >= vmax[a]) {
      throw config::ConfigError(flight.file(), flight.line(), flight.path() + ".volume_max_m",
                             "must be above volume_min_m on every axis");
    }
    c.volume.min_m[a] = real(vmin[a]);
    c.volume.max_m[a] = real(vmax[a]);
  }

  // The default takeoff must be one the vehicle itself accepts (vehicle_report.hpp).
  if (c.takeoff_altitude_m > fw::max_commanded_altitude_m(c) || c.takeoff_altitude_m < fw::min_commanded_altitude_m(c)) {
    throw config::ConfigError(flight.file(), flight.line(), flight.path() + ".takeoff_altitude_m",
                           fmt::format("{} m is outside {:.2f}-{:.2f} m: the flight volume and the sonar's range "
                                       "(estimator.altitude valid_min to valid_max less {} m)",
                                       c.takeoff_altitude_m, fw::min_commanded_altitude_m(c),
                                       fw::max_commanded_altitude_m(c), fw::kSonarMargin_m));
  }

  read_ppm(root.child("ppm"), c);

  const config::ConfigNode radio = root.child("radio");
  const fw::LinkBudgetConfig budget;
  c.radio.budget_bps = real(radio.number("budget_bps", budget.budget_bps, 100, 250000));
  c.radio.telemetry_max_hz = real(radio.number("telemetry_max_hz", budget.telemetry_max_hz, 0.1, 100));
  c.radio.status_interval_s = real(radio.number("status_interval_s", budget.status_interval_s, 0.1, 60));

  // The failsafes (failsafe.hpp): the defaults are the struct's.
  const config::ConfigNode fs = root.child("failsafe");
  const fw::FailsafeConfig f;
  fw::FailsafeConfig& cf = c.failsafe;
  cf.link_hold_s = real(fs.number("link_hold_s", f.link_hold_s, 0.1, 60));
  cf.link_land_s = real(fs.number("link_land_s", f.link_land_s, 0, 600));
  cf.sensor_hold_s = real(fs.number("sensor_hold_s", f.sensor_hold_s, 0.05, 10));
  cf.sensor_land_s = real(fs.number("sensor_land_s", f.sensor_land_s, 0, 60));
  cf.sonar_lost_s = real(fs.number("sonar_lost_s", f.sonar_lost_s, 0.05, 10));
  cf.nis_window_s = real(fs.number("nis_window_s", f.nis_window_s, 0.1, 10));
  cf.nis_limit = real(fs.number("nis_limit", f.nis_limit, 1, 1e6));
  cf.disturbance_limit_m_s2 = real(fs.number("disturbance_limit_m_s2", f.disturbance_limit_m_s2, 0.1, 100));
  cf.estimator_bad_s = real(fs.number("estimator_bad_s", f.estimator_bad_s, 0.1, 60));
  cf.volume_margin_m = real(fs.number("volume_margin_m", f.volume_margin_m, 0, 5));

  // The simulated airframe: the identified model's numbers, with the offsets of a real vehicle.
  const config::ConfigNode pl = root.child("plant");
  PlantConfig& p = v.plant;
  const double tau_att = -period / std::log(c.horizontal.lag_pole);
  const double gain_att = c.horizontal.input_gain / (1 - c.horizontal.lag_pole);
  const double tau_thrust = -period / std::log(c.altitude.lag_pole);
  const double gain_thrust = c.altitude.input_gain / (1 - c.altitude.lag_pole);
  p.gravity_m_s2 = pl.number("gravity_m_s2", 9.81, 0.0, 30.0);
  p.attitude_time_constant_s =
      tau_att * pl.number("attitude_time_constant_scale", 1.0, 0.1, 10.0);
  p.attitude_gain_rad_per_unit =
      gain_att / p.gravity_m_s2 * pl.number("attitude_gain_scale", 1.0, 0.1, 10.0);
  p.thrust_time_constant_s = tau_thrust * pl.number("thrust_time_constant_scale", 1.0, 0.1, 10.0);
  p.thrust_gain_m_s2_per_unit = gain_thrust * pl.number("thrust_gain_scale", 1.0, 0.1, 10.0);
  p.roll_trim_rad = kDeg * pl.number("roll_trim_deg", 0.0, -10.0, 10.0);
  p.pitch_trim_rad = kDeg * pl.number("pitch_trim_deg", 0.0, -10.0, 10.0);
  p.max_tilt_rad = kDeg * pl.number("max_tilt_deg", 35.0, 1.0, 80.0);
  p.drag_linear_1_s = pl.number("drag_linear_1_s", 0.2, 0.0, 10.0);
  p.drag_quadratic_1_m = pl.number("drag_quadratic_1_m", 0.1, 0.0, 10.0);

  const config::ConfigNode sn = root.child("sensors");
  SensorConfig& s = v.sensors;
  const config::ConfigNode fl = sn.child("flow");
  s.flow.rate_hz = fl.number("rate_hz", s.flow.rate_hz, 1.0, 1000.0);
  s.flow.jitter_fraction = fl.number("jitter_fraction", s.flow.jitter_fraction, 0.0, 0.5);
  s.flow.noise_std_m_s = fl.number("noise_std_m_s", s.flow.noise_std_m_s, 0.0, 10.0);
  s.flow.quantum_m_s = fl.number("quantum_m_s", s.flow.quantum_m_s, 0.0, 1.0);
  s.flow.bias_std_m_s = fl.number("bias_std_m_s", s.flow.bias_std_m_s, 0.0, 1.0);
  s.flow.bias_time_s = fl.number("bias_time_s", s.flow.bias_time_s, 0.1, 1e6);
  s.flow.reliable_speed_m_s = fl.number("reliable_speed_m_s", s.flow.reliable_speed_m_s, 0.0, 20.0);
  s.flow.bad_probability = fl.number("bad_probability", s.flow.bad_probability, 0.0, 1.0);
  s.flow.latency_min_s = fl.number("latency_min_s", s.flow.latency_min_s, 0.0, 0.5);
  s.flow.latency_max_s = fl.number("latency_max_s", s.flow.latency_max_s, s.flow.latency_min_s, 0.5);
  const config::ConfigNode so = sn.child("sonar");
  s.sonar.rate_hz = so.number("rate_hz", s.sonar.rate_hz, 1.0, 1000.0);
  s.sonar.jitter_fraction = so.number("jitter_fraction", s.sonar.jitter_fraction, 0.0, 0.5);
  s.sonar.noise_std_m = so.number("noise_std_m", s.sonar.noise_std_m, 0.0, 1.0);
  s.sonar.quantum_m = so.number("quantum_m", s.sonar.quantum_m, 0.0, 1.0);
  s.sonar.min_range_m = so.number("min_range_m", s.sonar.min_range_m, 0.0, 100.0);
  s.sonar.max_range_m = so.number("max_range_m", s.sonar.max_range_m, s.sonar.min_range_m, 100.0);
  s.sonar.too_close_reading_m =
      so.number("too_close_reading_m", s.sonar.too_close_reading_m, 0.0, 100.0);
  s.sonar.no_echo_reading_m = so.number("no_echo_reading_m", s.sonar.no_echo_reading_m, 0.0, 100.0);
  s.sonar.latency_min_s = so.number("latency_min_s", s.sonar.latency_min_s, 0.0, 0.5);
  s.sonar.latency_max_s =
      so.number("latency_max_s", s.sonar.latency_max_s, s.sonar.latency_min_s, 0.5);
  return v;
}

VehicleConfig load_vehicle(const std::string& path) {
  const config::ConfigNode root = config::ConfigNode::load_file(path);
  VehicleConfig v = read_vehicle(root);
  root.finish();
  return v;
}

void build_tables(const VehicleConfig& vehicle, fw::CoreTables& tables) {
  const fw::MpcBuildError e = tables.build(vehicle.core);
  if (e != fw::MpcBuildError::kNone) {
    throw config::ConfigError(vehicle.source, 0, "mpc", fw::to_string(e));
  }
}

}  // namespace swarm::agent
