#include "swarm/groundstation/swarm_view.hpp"

#include <fmt/format.h>

#include "swarm/firmware/failsafe.hpp"
#include "swarm/stamp/stamps.hpp"

#include <algorithm>
#include <thread>

namespace swarm::gs {

const char* to_string(VehicleState s) {
  switch (s) {
    case VehicleState::kOk:
      return "OK";
    case VehicleState::kLost:
      return "LOST";
    case VehicleState::kConflict:
      return "CONFLICT";
  }
  return "?";
}

bool airborne(msg::FlightMode m) {
  return m == msg::MODE_TAKEOFF || m == msg::MODE_HOLD || m == msg::MODE_TRACKING ||
         m == msg::MODE_LANDING || m == msg::MODE_EMERGENCY_LAND || m == msg::MODE_MANUAL;
}

const char* to_string(msg::FlightMode m) {
  static const char* const names[] = {"disarmed", "armed",  "takeoff",        "hold",  "tracking",
                                      "landing",  "landed", "emergency_land", "manual"};
  const auto i = static_cast<unsigned>(m);
  return i < sizeof(names) / sizeof(names[0]) ? names[i] : "unknown";
}

VehicleLimits limits_of(const msg::Status& s) {
  const msg::VehicleLimits& l = s.limits();
  VehicleLimits out;
  out.speed_m_s = l.speed_m_s();
  out.vertical_speed_m_s = l.vertical_speed_m_s();
  out.acceleration_m_s2 = l.acceleration_m_s2();
  out.volume_min_m = {l.volume_min_m().x(), l.volume_min_m().y(), l.volume_min_m().z()};
  out.volume_max_m = {l.volume_max_m().x(), l.volume_max_m().y(), l.volume_max_m().z()};
  return out;
}

VehicleState VehicleView::state() const {
  if (instances.size() > 1 || (status && (status->health() & msg::kHealthDuplicateId))) {
    return VehicleState::kConflict;
  }
  return alive ? VehicleState::kOk : VehicleState::kLost;
}

std::optional<msg::FlightMode> VehicleView::mode() const {
  if (status && (!telemetry || status->stamp_ns() >= telemetry->sample_stamp_ns()))
    return status->mode();
  if (telemetry) return telemetry->mode();
  return std::nullopt;
}

const char* VehicleView::mode_name() const {
  const auto m = mode();
  return m ? to_string(*m) : "unknown";
}

std::string VehicleView::failsafe_text() const {
  if (!status || status->failsafe_cause() == msg::FAILSAFE_NONE) return "-";
  // The core names its causes and actions; the IDL numbers them alike (fleet.cpp checks).
  return std::string(fw::to_string(static_cast<fw::FailsafeCause>(status->failsafe_cause()))) +
         ": " + fw::to_string(static_cast<fw::FailsafeAction>(status->failsafe_action()));
}

const char* VehicleView::link_name() const {
  return status && status->link() == msg::LINK_XBEE ? "xbee" : "dds";
}

SwarmView::SwarmView(idl::Participant& p) : participant_(p) {
  telemetry_ =
      p.reader(p.topic<msg::TelemetryPubSubType>(idl::kTelemetryTopic), "telemetry_reader");
  status_ =
      p.reader(p.topic<msg::StatusPubSubType>(idl::kStatusTopic), "status_reader", liveliness_);
}

void SwarmView::LivelinessListener::on_liveliness_changed(
    idl::dds::DataReader*, const idl::dds::LivelinessChangedStatus& status) {
  std::lock_guard<std::mutex> lock(mutex);
  if (status.not_alive_count_change > 0) events.emplace_back(status.last_publication_handle, false);
  if (status.alive_count_change > 0) events.emplace_back(status.last_publication_handle, true);
}

VehicleView& SwarmView::at(std::uint16_t id) {
  VehicleView& v = vehicles_[id];
  v.id = id;
  return v;
}

void SwarmView::poll() {
  const auto now = std::chrono::steady_clock::now();
  msg::Telemetry t;
  idl::dds::SampleInfo info;
  while (idl::take_next(telemetry_, t, &info)) {
    if (!participant_.speaks_for(info, t.vehicle_id())) {
      ++impostor_samples_;
      continue;
    }
    VehicleView& v = at(t.vehicle_id());
    v.telemetry = t;
    v.last_seen = now;
  }
  // Status: every valid sample is a heartbeat of its writer.
  msg::Status s;
  while (idl::take_next(status_, s, &info)) {
    if (!participant_.speaks_for(info, s.vehicle_id())) {
      ++impostor_samples_;
      continue;
    }
    VehicleView& v = at(s.vehicle_id());
    v.status = s;
    v.instances.insert(s.instance());
    v.status_writer = info.publication_handle;
    v.alive = true;
    v.last_seen = now;
  }
  std::deque<std::pair<idl::dds::InstanceHandle_t, bool>> events;
  {
    std::lock_guard<std::mutex> lock(liveliness_->mutex);
    events.swap(liveliness_->events);
  }
  for (const auto& [writer, alive] : events) {
    for (auto& [id, v] : vehicles_) {
      if (v.status_writer == writer) v.alive = alive;
    }
  }
}

std::uint64_t SwarmView::swarm_clock_ns(const std::vector<std::uint16_t>& ids,
                                        double* spread_s) const {
  const double wall_ns = static_cast<double>(stamp::wall_clock_ns());
  std::uint64_t lo = ~0ULL, hi = 0;
  for (const auto& [id, v] : vehicles_) {
    if (!v.telemetry || (!ids.empty() && std::find(ids.begin(), ids.end(), id) == ids.end()))
      continue;
    const double rate = v.status ? v.status->clock_rate() : 1.0;
    const double since_ns =
        std::max(0.0, wall_ns - static_cast<double>(v.telemetry->publish_stamp_ns()));
    const std::uint64_t now =
        v.telemetry->sample_stamp_ns() + static_cast<std::uint64_t>(since_ns * rate);
    lo = std::min(lo, now);
    hi = std::max(hi, now);
  }
  if (spread_s) *spread_s = hi == 0 ? 0.0 : static_cast<double>(hi - lo) * 1e-9;
  return hi;
}

std::size_t SwarmView::with_status() const {
  std::size_t n = 0;
  for (const auto& [id, v] : vehicles_) n += v.status.has_value();
  return n;
}

std::size_t SwarmView::status_writers() const {
  idl::dds::SubscriptionMatchedStatus matched;
  status_->get_subscription_matched_status(matched);
  return static_cast<std::size_t>(std::max(matched.current_count, 0));
}

Listened listen_until_settled(SwarmView& view, double max_s, double quiet_s) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(clock::now() - start).count(); };
  std::size_t writers = 0, vehicles = 0;
  double changed_at = 0;
  Listened out;
  while (seconds() < max_s) {
    view.poll();
    const std::size_t w = view.status_writers(), v = view.with_status();
    if (w != writers || v != vehicles) {
      writers = w;
      vehicles = v;
      changed_at = seconds();
    }
    if (vehicles > 0 && seconds() - changed_at >= quiet_s) {
      out.settled = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  out.seconds = seconds();
  return out;
}

std::string status_table(const SwarmView& view, std::chrono::steady_clock::time_point now) {
  std::string out = fmt::format("{:>5} {:<15} {:<8} {:<4} {:>22} {:>8} {:>8}  {}\n", "id", "mode",
                                "state", "link", "position_m", "dist_y", "age_s", "failsafe");
  for (const auto& [id, v] : view.vehicles()) {
    std::string pos = "-";
    double dist = 0;
    if (v.telemetry) {
      const msg::Vec3& p = v.telemetry->position_m();
      pos = fmt::format("{:6.2f} {:6.2f} {:6.2f}", p.x(), p.y(), p.z());
      dist = v.telemetry->disturbance_m_s2().y();
    }
    out += fmt::format("{:>5} {:<15} {:<8} {:<4} {:>22} {:8.3f} {:8.2f}  {}\n", id, v.mode_name(),
                       to_string(v.state()), v.link_name(), pos, dist,
                       std::chrono::duration<double>(now - v.last_seen).count(), v.failsafe_text());
  }
  return out;
}

}  // namespace swarm::gs
