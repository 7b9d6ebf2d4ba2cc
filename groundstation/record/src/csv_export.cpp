#include "swarm/groundstation/csv_export.hpp"

#include <fmt/format.h>

#include <cstring>

#include "swarm/firmware/failsafe.hpp"
#include "swarm/groundstation/cdr_decode.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs {

namespace {

std::string num(double v) { return fmt::format("{:.9g}", v); }
void add(std::vector<std::string>& row, const msg::Vec3& v) {
  row.push_back(num(v.x()));
  row.push_back(num(v.y()));
  row.push_back(num(v.z()));
}
std::vector<std::string> xyz(const std::string& name, const std::string& unit) {
  return {name + "_x" + unit, name + "_y" + unit, name + "_z" + unit};
}
std::vector<std::string> cat(std::vector<std::vector<std::string>> parts) {
  std::vector<std::string> out;
  for (auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

template <class PubSubType, class T>
CsvFormat format(std::vector<std::string> header,
                 std::function<void(const T&, std::uint16_t&, std::vector<std::string>&)> f) {
  return {std::move(header), [f](const std::uint8_t* d, std::size_t n, std::uint16_t& id,
                                 std::vector<std::vector<std::string>>& rows) {
            T t;
            if (!decode_cdr<PubSubType>(d, n, t)) return false;
            rows.resize(1);
            f(t, id, rows[0]);
            return true;
          }};
}

// "link lost" -> "link_lost": one token per field, as the other enums in these files.
std::string failsafe_name(const char* text) {
  std::string s = text;
  for (char& c : s) {
    if (c == ' ') c = '_';
  }
  return s;
}

CsvFormat telemetry_csv() {
  return format<msg::TelemetryPubSubType, msg::Telemetry>(
      cat({{"vehicle_id", "sample_stamp_ns", "publish_stamp_ns", "mode"},
           xyz("position", "_m"),
           xyz("velocity", "_m_s"),
           xyz("disturbance", "_m_s2"),
           xyz("reference", "_m"),
           {"input_x_ppm", "input_y_ppm", "input_thrust_ppm", "yaw_rad", "qp_iterations",
            "qp_residual"}}),
      [](const msg::Telemetry& t, std::uint16_t& id, std::vector<std::string>& r) {
        id = t.vehicle_id();
        r = {std::to_string(t.vehicle_id()), std::to_string(t.sample_stamp_ns()),
             std::to_string(t.publish_stamp_ns()), to_string(t.mode())};
        add(r, t.position_m());
        add(r, t.velocity_m_s());
        add(r, t.disturbance_m_s2());
        add(r, t.reference_m());
        add(r, t.input());
        r.push_back(num(t.yaw_rad()));
        r.push_back(std::to_string(t.qp_iterations()));
        r.push_back(num(t.qp_residual()));
      });
}

CsvFormat sim_truth_csv() {
  return format<msg::SimTruthPubSubType, msg::SimTruth>(
      cat({{"vehicle_id", "sample_stamp_ns"}, xyz("position", "_m"), xyz("velocity", "_m_s")}),
      [](const msg::SimTruth& t, std::uint16_t& id, std::vector<std::string>& r) {
        id = t.vehicle_id();
        r = {std::to_string(t.vehicle_id()), std::to_string(t.sample_stamp_ns())};
        add(r, t.position_m());
        add(r, t.velocity_m_s());
      });
}

CsvFormat status_csv() {
  return format<msg::StatusPubSubType, msg::Status>(
      {"vehicle_id", "stamp_ns", "clock_rate", "mode", "link", "health_bits", "failsafe",
       "failsafe_cause", "failsafe_action", "failsafe_present_bits", "control_steps",
       "samples_accepted", "samples_rejected", "commands_executed", "commands_refused",
       "trajectory_sequence", "trajectory_started_ns", "trajectory_completed"},
      [](const msg::Status& s, std::uint16_t& id, std::vector<std::string>& r) {
        id = s.vehicle_id();
        r = {std::to_string(s.vehicle_id()),
             std::to_string(s.stamp_ns()),
             num(s.clock_rate()),
             to_string(s.mode()),
             s.link() == msg::LINK_XBEE ? "xbee" : "dds",
             std::to_string(s.health()),
             s.failsafe() ? "1" : "0",
             failsafe_name(fw::to_string(static_cast<fw::FailsafeCause>(s.failsafe_cause()))),
             fw::to_string(static_cast<fw::FailsafeAction>(s.failsafe_action())),
             std::to_string(s.failsafe_present()),
             std::to_string(s.control_steps()),
             std::to_string(s.samples_accepted()),
             std::to_string(s.samples_rejected()),
             std::to_string(s.commands_executed()),
             std::to_string(s.commands_refused()),
             std::to_string(s.trajectory_sequence()),
             std::to_string(s.trajectory_started_ns()),
             s.trajectory_completed() ? "1" : "0"};
      });
}

CsvFormat command_csv() {
  return format<msg::CommandPubSubType, msg::Command>(
      {"target_id", "issuer", "sequence_number", "kind", "altitude_m"},
      [](const msg::Command& c, std::uint16_t& id, std::vector<std::string>& r) {
        id = c.target_id();
        r = {std::to_string(c.target_id()), std::to_string(c.issuer()),
             std::to_string(c.sequence_number()), std::to_string(static_cast<int>(c.kind())),
             num(c.altitude_m())};
      });
}

CsvFormat command_ack_csv() {
  return format<msg::CommandAckPubSubType, msg::CommandAck>(
      {"vehicle_id", "issuer", "sequence_number", "accepted", "mode_after", "reason",
       "trajectory_start_ns", "answer_stamp_ns"},
      [](const msg::CommandAck& a, std::uint16_t& id, std::vector<std::string>& r) {
        id = a.vehicle_id();
        std::string reason = a.reason().to_string();
        for (char& ch : reason) {
          if (ch == ',' || ch == '\n') ch = ';';  // one field
        }
        r = {std::to_string(a.vehicle_id()),
             std::to_string(a.issuer()),
             std::to_string(a.sequence_number()),
             a.accepted() ? "1" : "0",
             to_string(a.mode_after()),
             reason,
             std::to_string(a.trajectory_start_ns()),
             std::to_string(a.answer_stamp_ns())};
      });
}

CsvFormat link_stats_csv() {
  return format<msg::LinkStatsPubSubType, msg::LinkStats>(
      {"vehicle_id", "stamp_ns", "frames_good", "frames_bad_checksum", "packets_bad",
       "bytes_per_s_up", "bytes_per_s_down", "delivery_failures", "retries", "latency_estimate_s"},
      [](const msg::LinkStats& l, std::uint16_t& id, std::vector<std::string>& r) {
        id = l.vehicle_id();
        r = {std::to_string(l.vehicle_id()),  std::to_string(l.stamp_ns()),
             std::to_string(l.frames_good()), std::to_string(l.frames_bad_checksum()),
             std::to_string(l.packets_bad()), num(l.bytes_per_s_up()),
             num(l.bytes_per_s_down()),       std::to_string(l.delivery_failures()),
             std::to_string(l.retries()),     num(l.latency_estimate_s())};
      });
}

// The onboard log's columns: every field of each axis, axis by axis, then yaw and the truth.
std::vector<std::string> vehicle_log_header() {
  std::vector<std::string> header{"vehicle_id", "stamp_ns", "mode"};
  for (const char* a : {"x", "y", "z"}) {
    // The raw sample is a velocity on x and y (optical flow) and an altitude on z (sonar).
    const char* measurement = std::string(a) == "z" ? "measurement_m" : "measurement_m_s";
    for (const char* f :
         {"position_m", "velocity_m_s", "acceleration_m_s2", "input_acceleration_m_s2",
          "disturbance_m_s2", "reference_m", "input_ppm", "sampled", measurement, "verdict",
          "qp_iterations", "qp_residual", "qp_active_lower", "qp_active_upper", "qp_converged"}) {
      header.push_back(std::string(a) + "_" + f);
    }
  }
  header.insert(header.end(), {"yaw_rad", "yaw_rate_command_rad_s"});
  for (const auto& s : {xyz("truth_position", "_m"), xyz("truth_velocity", "_m_s")})
    header.insert(header.end(), s.begin(), s.end());
  return header;
}

CsvFormat vehicle_log_csv() {
  return format<msg::VehicleLogPubSubType, msg::VehicleLog>(
      vehicle_log_header(),
      [](const msg::VehicleLog& l, std::uint16_t& id, std::vector<std::string>& r) {
        id = l.vehicle_id();
        r = {std::to_string(l.vehicle_id()), std::to_string(l.stamp_ns()), to_string(l.mode())};
        for (const msg::AxisLog& a : l.axis()) {
          for (float e : a.estimate()) r.push_back(num(e));
          r.insert(r.end(), {num(a.reference_m()), num(a.input()), a.sampled() ? "1" : "0",
                             a.sampled() ? num(a.measurement()) : "", std::to_string(a.verdict()),
                             std::to_string(a.qp_iterations()), num(a.qp_residual()),
                             std::to_string(a.qp_active_lower()),
                             std::to_string(a.qp_active_upper()), a.qp_converged() ? "1" : "0"});
        }
        r.push_back(num(l.yaw_rad()));
        r.push_back(num(l.yaw_rate_command_rad_s()));
        add(r, l.truth_position_m());
        add(r, l.truth_velocity_m_s());
      });
}

// One row per point: a plan is a table of its own.
CsvFormat trajectory_csv() {
  return CsvFormat{
      cat({{"vehicle_id", "issuer", "sequence_number", "start_stamp_ns", "point", "t_s"},
           xyz("position", "_m"),
           {"yaw_rad"}}),
      [](const std::uint8_t* d, std::size_t n, std::uint16_t& id,
         std::vector<std::vector<std::string>>& rows) {
        msg::Trajectory t;
        if (!decode_cdr<msg::TrajectoryPubSubType>(d, n, t)) return false;
        id = t.vehicle_id();
        rows.clear();
        for (std::size_t i = 0; i < t.points().size(); ++i) {
          const msg::TrajectoryPoint& p = t.points()[i];
          std::vector<std::string> r = {std::to_string(t.vehicle_id()),
                                        std::to_string(t.issuer()),
                                        std::to_string(t.sequence_number()),
                                        std::to_string(t.start_stamp_ns()),
                                        std::to_string(i),
                                        num(p.t_s())};
          add(r, p.position_m());
          r.push_back(num(p.yaw_rad()));
          rows.push_back(std::move(r));
        }
        return true;
      }};
}

// The types the ground station exports, by schema name.
struct KnownSchema {
  const char* name;
  CsvFormat (*make)();
};
constexpr KnownSchema kKnownSchemas[] = {
    {"swarm::msg::Telemetry", telemetry_csv},    {"swarm::msg::SimTruth", sim_truth_csv},
    {"swarm::msg::Status", status_csv},          {"swarm::msg::Command", command_csv},
    {"swarm::msg::CommandAck", command_ack_csv}, {"swarm::msg::LinkStats", link_stats_csv},
    {"swarm::msg::VehicleLog", vehicle_log_csv}, {"swarm::msg::Trajectory", trajectory_csv},
};

}  // namespace

std::optional<CsvFormat> csv_format(const std::string& schema) {
  for (const KnownSchema& k : kKnownSchemas) {
    if (schema == k.name) return k.make();
  }
  return std::nullopt;
}

}  // namespace swarm::gs
