#include "swarm/groundstation/playback.hpp"

#include <algorithm>

#include "swarm/groundstation/cdr_decode.hpp"
#include "swarm/groundstation/swarm_view.hpp"

namespace swarm::gs::web {

Playback::Playback(const std::string& path, double scene_hz)
    : scene_every_ns_(static_cast<std::uint64_t>(1e9 / scene_hz)) {
  mcap::McapReader reader(path);
  reader.read([&](const mcap::McapMessage& m) { messages_.push_back(m); });
  schemas_ = reader.schemas();
  channels_ = reader.channels();
  std::stable_sort(messages_.begin(), messages_.end(),
                   [](const mcap::McapMessage& a, const mcap::McapMessage& b) {
                     return a.log_time_ns < b.log_time_ns;
                   });
}

double Playback::duration_s() const {
  if (messages_.empty()) return 0;
  return static_cast<double>(messages_.back().log_time_ns - messages_.front().log_time_ns) / 1e9;
}

void Playback::advertise(FoxgloveServer& server) {
  for (const auto& [id, c] : channels_) {
    FoxgloveChannel fc{c.topic, c.message_encoding, "", "", ""};
    auto s = schemas_.find(c.schema_id);
    if (s != schemas_.end()) {
      fc.schema_name = s->second.name;
      fc.schema = s->second.data;
      fc.schema_encoding = s->second.encoding;
    }
    served_[id] = server.add_channel(fc);
  }
  scene_.emplace(server);
}

void Playback::follow(const mcap::McapMessage& m) {
  const auto c = channels_.find(m.channel_id);
  if (c == channels_.end()) return;
  if (c->second.topic == idl::kTelemetryTopic) {
    msg::Telemetry t;
    if (!decode_cdr<msg::TelemetryPubSubType>(m.data.data(), m.data.size(), t)) return;
    SceneVehicle& v = vehicles_[t.vehicle_id()];
    v.id = t.vehicle_id();
    v.position_m = Point{t.position_m().x(), t.position_m().y(), t.position_m().z()};
    v.reference_m = Point{t.reference_m().x(), t.reference_m().y(), t.reference_m().z()};
    v.mode = to_string(t.mode());
    v.airborne = airborne(t.mode());
    trails_.add(v.id, m.log_time_ns, *v.position_m);
  } else if (c->second.topic == idl::kStatusTopic) {
    msg::Status s;
    if (!decode_cdr<msg::StatusPubSubType>(m.data.data(), m.data.size(), s)) return;
    SceneVehicle& v = vehicles_[s.vehicle_id()];
    v.id = s.vehicle_id();
    // Liveliness is not in a file; a vehicle that said its id is taken is still a conflict.
    v.state = (s.health() & msg::kHealthDuplicateId) ? "CONFLICT" : "OK";
  }
}

void Playback::publish_scene(std::uint64_t t_ns) {
  std::vector<SceneVehicle> vehicles;
  for (const auto& [id, v] : vehicles_) vehicles.push_back(v);
  scene_->publish(vehicles, trails_, t_ns);
}

bool Playback::play_until(FoxgloveServer& server, double file_s) {
  if (messages_.empty()) return false;
  const std::uint64_t first = messages_.front().log_time_ns;
  const std::uint64_t until = first + static_cast<std::uint64_t>(std::max(0.0, file_s) * 1e9);
  std::uint64_t last_ns = 0;
  while (next_ < messages_.size() && messages_[next_].log_time_ns <= until) {
    const mcap::McapMessage& m = messages_[next_++];
    follow(m);
    server.publish(served_.at(m.channel_id), m.log_time_ns, m.data.data(), m.data.size());
    last_ns = m.log_time_ns;
    if (m.log_time_ns >= next_scene_ns_) {
      publish_scene(m.log_time_ns);
      next_scene_ns_ = m.log_time_ns + scene_every_ns_;
    }
  }
  if (last_ns) server.time(last_ns);
  return next_ < messages_.size();
}

}  // namespace swarm::gs::web
