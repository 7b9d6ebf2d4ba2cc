// What `swarm-gs serve` puts on its Foxglove channels from a live swarm:
// - one channel per swarm topic, carrying each DDS sample's CDR bytes as they arrived (schema:
//   the IDL text, "omgidl"; encoding "cdr"), exactly what a recording stores, so Foxglove decodes
//   live data and recordings with one schema;
// - the derived "swarm/scene" (foxglove.SceneUpdate) and "swarm/transforms"
//   (foxglove.FrameTransforms), so the 3D panel shows the swarm with no set-up.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm/groundstation/foxglove_server.hpp"
#include "swarm/groundstation/recorder.hpp"
#include "swarm/groundstation/scene.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs::web {

inline constexpr const char* kSceneTopic = "swarm/scene";
inline constexpr const char* kTransformsTopic = "swarm/transforms";

// The swarm's topics as raw bytes into the server. `participant` must not use the generated types
// (its topics are registered raw, as the recorder's are).
class TopicRelay {
 public:
  TopicRelay(idl::Participant& participant, FoxgloveServer& server,
             const std::vector<RecordedTopic>& topics);
  // Forwards every sample that has arrived; returns how many.
  std::size_t poll();

 private:
  struct Relayed {
    idl::dds::DataReader* reader;
    std::uint32_t channel;
  };
  FoxgloveServer& server_;
  std::vector<Relayed> relayed_;
};

// The derived scene channels.
class SceneChannels {
 public:
  explicit SceneChannels(FoxgloveServer& server);
  // Publishes both messages, stamped stamp_ns, if anyone is subscribed.
  void publish(const std::vector<SceneVehicle>& vehicles, const Trails& trails,
               std::uint64_t stamp_ns);

 private:
  FoxgloveServer& server_;
  std::uint32_t scene_, transforms_;
};

// Each vehicle of the view as the scene draws it.
std::vector<SceneVehicle> scene_vehicles(const SwarmView& view);

}  // namespace swarm::gs::web
