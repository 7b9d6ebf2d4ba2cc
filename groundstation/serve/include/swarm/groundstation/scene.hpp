// The swarm as Foxglove's 3D panel draws it, in Foxglove's well-known schemas (JSON encoding):
// foxglove.SceneUpdate (one entity per vehicle: a sphere coloured by its state, its trail, a line
// to its reference and its id as a label) and foxglove.FrameTransforms (a frame per vehicle,
// "vehicle/<id>" in "world"). Pure: built from what the caller knows of each vehicle.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "swarm/groundstation/geometry.hpp"

namespace swarm::gs::web {

using Point = Point3;  // the planner's

struct SceneVehicle {
  std::uint16_t id = 0;
  std::optional<Point> position_m;  // none before the first telemetry
  std::optional<Point> reference_m;
  std::string state = "OK";  // OK, LOST, CONFLICT
  std::string mode;          // "hover", ...
  bool airborne = false;
};

// The recent path of each vehicle: a point at most every `spacing_s`, none older than `keep_s`.
class Trails {
 public:
  explicit Trails(double keep_s = 10.0, double spacing_s = 0.25)
      : keep_ns_(static_cast<std::uint64_t>(keep_s * 1e9)),
        spacing_ns_(static_cast<std::uint64_t>(spacing_s * 1e9)) {}
  void add(std::uint16_t id, std::uint64_t t_ns, const Point& p);
  const std::deque<Point>& of(std::uint16_t id) const;

 private:
  struct Trail {
    std::deque<std::pair<std::uint64_t, Point>> stamped;
    std::deque<Point> points;
  };
  std::uint64_t keep_ns_, spacing_ns_;
  std::map<std::uint16_t, Trail> trails_;
};

inline constexpr const char* kWorldFrame = "world";
std::string vehicle_frame(std::uint16_t id);  // "vehicle/3"

// Colour by state: flying green, on the ground grey, LOST red, CONFLICT magenta.
std::array<double, 4> state_colour(const SceneVehicle& v);

nlohmann::json scene_update(const std::vector<SceneVehicle>& vehicles, const Trails& trails,
                            std::uint64_t stamp_ns);
nlohmann::json frame_transforms(const std::vector<SceneVehicle>& vehicles, std::uint64_t stamp_ns);

// The JSON Schemas (draft 2020-12) of what scene_update and frame_transforms write: the channels'
// "jsonschema" schemas.
const std::string& scene_update_schema();
const std::string& frame_transforms_schema();

}  // namespace swarm::gs::web
