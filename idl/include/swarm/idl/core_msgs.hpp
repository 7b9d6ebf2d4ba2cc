// Between the flight core's types and the DDS types: every conversion in one place, for the
// simulated vehicle (which reports its core on DDS) and the bridge (which relays a radio vehicle's
// packets), so that a vehicle says the same about itself on either link. The core's enums and
// health bits are numbered as the IDL's; this file checks it.
#pragma once

#include <optional>

#include "swarm/firmware/radio_packets.hpp"
#include "swarm_msgs.h"

namespace swarm::idl {

msg::Vec3 vec3(double x, double y, double z);
msg::Vec3 vec3(const fw::Real* xyz);  // three values

msg::FlightMode to_msg(fw::FlightMode mode);
// The radio's kind of a DDS command; none for a kind the radio does not know.
std::optional<fw::RadioCommandKind> to_core(msg::CommandKind kind);

msg::VehicleLimits to_msg(const fw::RadioLimits& limits);

// The fields of a Status that the core's report (fw::report_status, with the vehicle's id, step,
// command counts and type) gives. The link's own fields (stamps, clock rate, wire version,
// instance, link, the causes in effect, the plan's identity and start) are the caller's.
void fill_status(const fw::StatusPacket& report, msg::Status& s);
// The fields of a Telemetry that the core's report (fw::report_telemetry) gives; stamps, the input
// and the QP residual are the caller's.
void fill_telemetry(const fw::TelemetryPacket& report, msg::Telemetry& t);

}  // namespace swarm::idl
