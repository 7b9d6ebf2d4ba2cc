// A recording served the way the live swarm is: each of its channels as it was recorded (schema
// and bytes untouched), the derived scene channels rebuilt from its telemetry and status, and the
// protocol's "time" messages saying where playback is. In time order (log time), paced by the
// caller. The whole file is read at start, so a broken file is refused before anyone connects.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swarm/groundstation/foxglove_server.hpp"
#include "swarm/groundstation/live_channels.hpp"
#include "swarm/groundstation/scene.hpp"
#include "swarm/mcap/mcap_reader.hpp"

namespace swarm::gs::web {

class Playback {
 public:
  // Throws mcap::McapReadError naming the file and where it is broken.
  explicit Playback(const std::string& path, double scene_hz = 20);
  // Advertises the file's channels and the scene channels.
  void advertise(FoxgloveServer& server);
  // Publishes every message up to file_s seconds after the first, the scene every 1/scene_hz of
  // file time, and the time. False once everything has been played.
  bool play_until(FoxgloveServer& server, double file_s);

  std::size_t messages() const { return messages_.size(); }
  std::size_t played() const { return next_; }
  double duration_s() const;

 private:
  void follow(const mcap::McapMessage& m);  // telemetry and status into the scene's vehicles
  void publish_scene(std::uint64_t t_ns);

  std::map<std::uint16_t, mcap::McapSchema> schemas_;
  std::map<std::uint16_t, mcap::McapChannel> channels_;
  std::vector<mcap::McapMessage> messages_;        // by log time
  std::map<std::uint16_t, std::uint32_t> served_;  // file channel -> server channel
  std::optional<SceneChannels> scene_;             // once advertised
  std::uint64_t scene_every_ns_;
  std::uint64_t next_scene_ns_ = 0;
  std::size_t next_ = 0;
  std::map<std::uint16_t, SceneVehicle> vehicles_;
  Trails trails_;
};

}  // namespace swarm::gs::web
