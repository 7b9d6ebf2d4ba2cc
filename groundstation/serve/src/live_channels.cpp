#include "swarm/groundstation/live_channels.hpp"

#include "swarm/idl/idl_text.hpp"
#include "swarm/idl/raw_type.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::gs::web {

TopicRelay::TopicRelay(idl::Participant& participant, FoxgloveServer& server,
                       const std::vector<RecordedTopic>& topics)
    : server_(server) {
  for (const RecordedTopic& t : topics) {
    const std::uint32_t channel =
        server.add_channel({t.topic, "cdr", t.type_name, idl::kIdlText, "omgidl"});
    relayed_.push_back(
        {participant.reader(participant.raw_topic(t.topic, t.type_name, t.max_size, t.keyed),
                            t.reader_profile),
         channel});
  }
}

std::size_t TopicRelay::poll() {
  std::size_t n = 0;
  idl::RawSample raw;
  idl::dds::SampleInfo info;
  for (const Relayed& r : relayed_) {
    while (r.reader->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      server_.publish(r.channel, stamp::wall_clock_ns(), raw.bytes.data(), raw.bytes.size());
      ++n;
    }
  }
  return n;
}

SceneChannels::SceneChannels(FoxgloveServer& server)
    : server_(server),
      scene_(server.add_channel(
          {kSceneTopic, "json", "foxglove.SceneUpdate", scene_update_schema(), "jsonschema"})),
      transforms_(server.add_channel({kTransformsTopic, "json", "foxglove.FrameTransforms",
                                      frame_transforms_schema(), "jsonschema"})) {}

void SceneChannels::publish(const std::vector<SceneVehicle>& vehicles, const Trails& trails,
                            std::uint64_t stamp_ns) {
  if (server_.subscribed(scene_)) {
    const std::string j = scene_update(vehicles, trails, stamp_ns).dump();
    server_.publish(scene_, stamp_ns, j.data(), j.size());
  }
  if (server_.subscribed(transforms_)) {
    const std::string j = frame_transforms(vehicles, stamp_ns).dump();
    server_.publish(transforms_, stamp_ns, j.data(), j.size());
  }
}

std::vector<SceneVehicle> scene_vehicles(const SwarmView& view) {
  std::vector<SceneVehicle> out;
  for (const auto& [id, v] : view.vehicles()) {
    SceneVehicle s;
    s.id = id;
    s.state = to_string(v.state());
    s.mode = v.mode_name();
    const auto mode = v.mode();
    s.airborne = mode && airborne(*mode);
    if (v.telemetry) {
      const auto& p = v.telemetry->position_m();
      const auto& r = v.telemetry->reference_m();
      s.position_m = Point{p.x(), p.y(), p.z()};
      s.reference_m = Point{r.x(), r.y(), r.z()};
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace swarm::gs::web
