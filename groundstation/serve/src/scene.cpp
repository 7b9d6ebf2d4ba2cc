#include "swarm/groundstation/scene.hpp"

#include <cmath>

namespace swarm::gs::web {

namespace {

using nlohmann::json;

json time_json(std::uint64_t ns) {
  return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}};
}
// Millimetres are what a view can show; the full double would triple the size of every message.
double mm(double v) { return std::round(v * 1000.0) / 1000.0; }
json vec3(const Point& p) { return {{"x", mm(p.x)}, {"y", mm(p.y)}, {"z", mm(p.z)}}; }
json identity_rotation() { return {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}; }
json pose(const Point& p) { return {{"position", vec3(p)}, {"orientation", identity_rotation()}}; }
json colour(const std::array<double, 4>& c) {
  return {{"r", c[0]}, {"g", c[1]}, {"b", c[2]}, {"a", c[3]}};
}
json line(int type, const std::vector<Point>& points, const std::array<double, 4>& c,
          double thickness) {
  json pts = json::array();
  for (const Point& p : points) pts.push_back(vec3(p));
  return {{"type", type},  // 0 LINE_STRIP, 2 LINE_LIST
          {"pose", pose({0, 0, 0})},
          {"thickness", thickness},
          {"scale_invariant", true},
          {"points", pts},
          {"color", colour(c)},
          {"colors", json::array()},
          {"indices", json::array()}};
}

// JSON Schema pieces for the schemas below.
json number() { return {{"type", "number"}}; }
json object(const std::vector<std::pair<std::string, json>>& props) {
  json p = json::object(), required = json::array();
  for (const auto& [k, v] : props) {
    p[k] = v;
    required.push_back(k);
  }
  return {{"type", "object"}, {"properties", p}, {"required", required}};
}
json array_of(const json& items) { return {{"type", "array"}, {"items", items}}; }
json time_schema() {
  return object({{"sec", {{"type", "integer"}, {"minimum", 0}}},
                 {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
json vec3_schema() { return object({{"x", number()}, {"y", number()}, {"z", number()}}); }
json quaternion_schema() {
  return object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
json pose_schema() {
  return object({{"position", vec3_schema()}, {"orientation", quaternion_schema()}});
}
json colour_schema() {
  return object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
json with_title(json schema, const std::string& title) {
  schema["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  schema["title"] = title;
  return schema;
}

}  // namespace

void Trails::add(std::uint16_t id, std::uint64_t t_ns, const Point& p) {
  Trail& t = trails_[id];
  if (!t.stamped.empty() && t_ns < t.stamped.back().first + spacing_ns_) return;
  t.stamped.emplace_back(t_ns, p);
  t.points.push_back(p);
  while (!t.stamped.empty() && t.stamped.front().first + keep_ns_ < t_ns) {
    t.stamped.pop_front();
    t.points.pop_front();
  }
}

const std::deque<Point>& Trails::of(std::uint16_t id) const {
  static const std::deque<Point> none;
  auto it = trails_.find(id);
  return it == trails_.end() ? none : it->second.points;
}

std::string vehicle_frame(std::uint16_t id) { return "vehicle/" + std::to_string(id); }

std::array<double, 4> state_colour(const SceneVehicle& v) {
  if (v.state == "LOST") return {0.90, 0.16, 0.16, 1.0};
  if (v.state == "CONFLICT") return {0.85, 0.20, 0.85, 1.0};
  if (v.airborne) return {0.15, 0.75, 0.30, 1.0};
  return {0.55, 0.58, 0.62, 1.0};
}

json scene_update(const std::vector<SceneVehicle>& vehicles, const Trails& trails,
                  std::uint64_t stamp_ns) {
  json entities = json::array();
  for (const SceneVehicle& v : vehicles) {
    if (!v.position_m) continue;
    const auto c = state_colour(v);
    const Point& p = *v.position_m;
    json lines = json::array();
    const auto& trail = trails.of(v.id);
    if (trail.size() >= 2)
      lines.push_back(line(0, {trail.begin(), trail.end()}, {c[0], c[1], c[2], 0.6}, 2));
    if (v.reference_m) lines.push_back(line(2, {p, *v.reference_m}, {0.95, 0.75, 0.10, 0.9}, 1));
    json spheres =
        json::array({{{"pose", pose(p)}, {"size", vec3({0.3, 0.3, 0.12})}, {"color", colour(c)}}});
    json texts = json::array({{{"pose", pose({p.x, p.y, p.z + 0.25})},
                               {"billboard", true},
                               {"font_size", 14},
                               {"scale_invariant", true},
                               {"color", colour({1, 1, 1, 1})},
                               {"text", std::to_string(v.id) + " " + v.mode + " " + v.state}}});
    entities.push_back({{"timestamp", time_json(stamp_ns)},
                        {"frame_id", kWorldFrame},
                        {"id", vehicle_frame(v.id)},
                        {"lifetime", time_json(0)},
                        {"frame_locked", false},
                        {"metadata", json::array({{{"key", "state"}, {"value", v.state}},
                                                  {{"key", "mode"}, {"value", v.mode}}})},
                        {"arrows", json::array()},
                        {"cubes", json::array()},
                        {"spheres", spheres},
                        {"cylinders", json::array()},
                        {"lines", lines},
                        {"triangles", json::array()},
                        {"texts", texts},
                        {"models", json::array()}});
  }
  return {{"deletions", json::array()}, {"entities", entities}};
}

json frame_transforms(const std::vector<SceneVehicle>& vehicles, std::uint64_t stamp_ns) {
  json transforms = json::array();
  for (const SceneVehicle& v : vehicles) {
    if (!v.position_m) continue;
    transforms.push_back({{"timestamp", time_json(stamp_ns)},
                          {"parent_frame_id", kWorldFrame},
                          {"child_frame_id", vehicle_frame(v.id)},
                          {"translation", vec3(*v.position_m)},
                          {"rotation", identity_rotation()}});
  }
  return {{"transforms", transforms}};
}

const std::string& scene_update_schema() {
  static const std::string text = [] {
    const json empty = array_of(json::object());  // kinds of primitive this server never sends
    const json kv = object({{"key", {{"type", "string"}}}, {"value", {{"type", "string"}}}});
    const json sphere =
        object({{"pose", pose_schema()}, {"size", vec3_schema()}, {"color", colour_schema()}});
    const json line = object({{"type", {{"type", "integer"}, {"enum", {0, 1, 2}}}},
                              {"pose", pose_schema()},
                              {"thickness", number()},
                              {"scale_invariant", {{"type", "boolean"}}},
                              {"points", array_of(vec3_schema())},
                              {"color", colour_schema()},
                              {"colors", array_of(colour_schema())},
                              {"indices", array_of({{"type", "integer"}})}});
    const json text_primitive = object({{"pose", pose_schema()},
                                        {"billboard", {{"type", "boolean"}}},
                                        {"font_size", number()},
                                        {"scale_invariant", {{"type", "boolean"}}},
                                        {"color", colour_schema()},
                                        {"text", {{"type", "string"}}}});
    const json entity = object({{"timestamp", time_schema()},
                                {"frame_id", {{"type", "string"}}},
                                {"id", {{"type", "string"}}},
                                {"lifetime", time_schema()},
                                {"frame_locked", {{"type", "boolean"}}},
                                {"metadata", array_of(kv)},
                                {"arrows", empty},
                                {"cubes", empty},
                                {"spheres", array_of(sphere)},
                                {"cylinders", empty},
                                {"lines", array_of(line)},
                                {"triangles", empty},
                                {"texts", array_of(text_primitive)},
                                {"models", empty}});
    const json deletion = object({{"timestamp", time_schema()},
                                  {"type", {{"type", "integer"}, {"enum", {0, 1}}}},
                                  {"id", {{"type", "string"}}}});
    return with_title(object({{"deletions", array_of(deletion)}, {"entities", array_of(entity)}}),
                      "foxglove.SceneUpdate")
        .dump();
  }();
  return text;
}

const std::string& frame_transforms_schema() {
  static const std::string text = [] {
    const json transform = object({{"timestamp", time_schema()},
                                   {"parent_frame_id", {{"type", "string"}}},
                                   {"child_frame_id", {{"type", "string"}}},
                                   {"translation", vec3_schema()},
                                   {"rotation", quaternion_schema()}});
    return with_title(object({{"transforms", array_of(transform)}}), "foxglove.FrameTransforms")
        .dump();
  }();
  return text;
}

}  // namespace swarm::gs::web
