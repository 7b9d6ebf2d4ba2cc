#include "swarm/agent/vehicle_log.hpp"

#include "swarm/idl/core_msgs.hpp"

#include <cstring>
#include <string>

#include "swarm/idl/dds.hpp"
#include "swarm/idl/idl_text.hpp"

namespace swarm::agent {

namespace {

msg::Vec3 vec(const Vec3& v) { return idl::vec3(v[0], v[1], v[2]); }

}  // namespace

VehicleLogWriter::VehicleLogWriter(mcap::McapWriter& file, const std::vector<std::uint16_t>& ids)
    : file_(file), payload_(type_.m_typeSize) {
  const std::uint16_t schema = file_.add_schema(type_.getName(), "omgidl", idl::kIdlText);
  for (std::uint16_t id : ids) {
    channel_[id] = file_.add_channel(schema, "vehicle/" + std::to_string(id) + "/log", "cdr");
    sequence_[id] = 0;
  }
}

void VehicleLogWriter::append(std::uint16_t id, std::uint64_t stamp_ns, const fw::CoreOutput& out,
                              const SimVehicle& vehicle) {
  msg::VehicleLog& log = log_;
  log.vehicle_id(id);
  log.stamp_ns(stamp_ns);
  log.mode(static_cast<msg::FlightMode>(out.mode));
  for (int a = 0; a < fw::kAxes; ++a) {
    const fw::AxisReport& r = out.axis[a];
    msg::AxisLog& l = log.axis()[static_cast<std::size_t>(a)];
    for (int k = 0; k < fw::kStates; ++k) l.estimate()[static_cast<std::size_t>(k)] = r.estimate[k];
    l.reference_m(r.reference_m);
    l.input(r.input);
    l.sampled(r.sampled);
    l.measurement(r.measurement);
    l.verdict(static_cast<std::uint8_t>(r.verdict));
    l.qp_iterations(r.qp.iterations);
    l.qp_residual(r.qp.residual);
    l.qp_active_lower(r.qp.active_lower);
    l.qp_active_upper(r.qp.active_upper);
    l.qp_converged(r.qp.converged());
  }
  log.yaw_rad(out.yaw_rad);
  log.yaw_rate_command_rad_s(out.yaw_rate_rad_s);
  log.truth_position_m(vec(vehicle.truth_at_step().position_m));
  log.truth_velocity_m_s(vec(vehicle.truth_at_step().velocity_m_s));
  // CDR exactly as DDS would carry it, encapsulation included.
  type_.serialize(&log, &payload_);
  file_.write(channel_.at(id), sequence_[id]++, stamp_ns, stamp_ns, payload_.data, payload_.length);
}

}  // namespace swarm::agent
