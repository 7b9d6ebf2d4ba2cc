// The pure parts of `swarm-gs serve`: the trails, the Foxglove scene it derives, how the dashboard
// reads a page's command (the token, and every way a request can be wrong), and the Foxglove layout
// that ships with it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "swarm/groundstation/dashboard.hpp"
#include "swarm/groundstation/live_channels.hpp"
#include "swarm/groundstation/scene.hpp"
#include "swarm/idl/core_msgs.hpp"

namespace {

using namespace swarm::gs::web;
using nlohmann::json;

TEST(Trails, KeepAPointPerSpacingAndNoneOlderThanTheWindow) {
  Trails t(1.0, 0.1);
  for (int i = 0; i <= 30; ++i)
    t.add(7, static_cast<std::uint64_t>(i) * 50'000'000, {i * 1.0, 0, 0});
  // Every other sample (0.05 s apart, spacing 0.1 s), the last second of them: 1.0-1.5 s.
  const auto& points = t.of(7);
  ASSERT_EQ(points.size(), 11u);
  EXPECT_DOUBLE_EQ(points.front().x, 10);
  EXPECT_DOUBLE_EQ(points.back().x, 30);
  EXPECT_TRUE(t.of(8).empty());
}

TEST(Scene, AnEntityPerVehicleWithAPositionColouredByItsState) {
  std::vector<SceneVehicle> v(4);
  v[0] = {1, Point{1, 2, 1}, Point{1, 2, 1.5}, "OK", "hold", true};
  v[1] = {2, Point{2, 0, 0}, std::nullopt, "OK", "disarmed", false};
  v[2] = {3, Point{3, 0, 1}, std::nullopt, "LOST", "hold", true};
  v[3] = {4, std::nullopt, std::nullopt, "OK", "unknown", false};  // no telemetry yet
  Trails trails;
  trails.add(1, 0, {0, 2, 1});
  trails.add(1, 300'000'000, {1, 2, 1});
  const json s = scene_update(v, trails, 1'500'000'000);
  ASSERT_EQ(s["entities"].size(), 3u);
  EXPECT_EQ(s["entities"][0]["id"], "vehicle/1");
  EXPECT_EQ(s["entities"][0]["frame_id"], "world");
  EXPECT_EQ(s["entities"][0]["timestamp"], (json{{"sec", 1}, {"nsec", 500000000}}));
  EXPECT_EQ(s["entities"][0]["spheres"][0]["pose"]["position"],
            (json{{"x", 1}, {"y", 2}, {"z", 1}}));
  // Its trail (a line strip) and the line to its reference (a line list).
  ASSERT_EQ(s["entities"][0]["lines"].size(), 2u);
  EXPECT_EQ(s["entities"][0]["lines"][0]["type"], 0);
  EXPECT_EQ(s["entities"][0]["lines"][0]["points"].size(), 2u);
  EXPECT_EQ(s["entities"][0]["lines"][1]["type"], 2);
  EXPECT_EQ(s["entities"][0]["lines"][1]["points"][1], (json{{"x", 1}, {"y", 2}, {"z", 1.5}}));
  EXPECT_EQ(s["entities"][1]["lines"].size(), 0u);
  // Flying green, on the ground grey, lost red.
  auto green = [&](int i) { return s["entities"][i]["spheres"][0]["color"]["g"].get<double>(); };
  auto red = [&](int i) { return s["entities"][i]["spheres"][0]["color"]["r"].get<double>(); };
  EXPECT_GT(green(0), red(0));
  EXPECT_NEAR(green(1), red(1), 0.1);
  EXPECT_GT(red(2), green(2));
  EXPECT_EQ(s["entities"][2]["texts"][0]["text"], "3 hold LOST");

  const json f = frame_transforms(v, 42);
  ASSERT_EQ(f["transforms"].size(), 3u);
  EXPECT_EQ(f["transforms"][2]["child_frame_id"], "vehicle/3");
  EXPECT_EQ(f["transforms"][2]["parent_frame_id"], "world");
  EXPECT_EQ(f["transforms"][2]["translation"], (json{{"x", 3}, {"y", 0}, {"z", 1}}));
}

// Every field the builders write is in the schema, and the schema requires nothing they leave out.
void expect_matches(const json& schema, const json& value, const std::string& where) {
  if (schema.value("type", "") == "object") {
    ASSERT_TRUE(value.is_object()) << where;
    for (const auto& [k, v] : value.items()) {
      ASSERT_TRUE(schema["properties"].contains(k)) << where << "." << k << " is not in the schema";
      expect_matches(schema["properties"][k], v, where + "." + k);
    }
    for (const auto& k : schema["required"]) EXPECT_TRUE(value.contains(k)) << where << "." << k;
  } else if (schema.value("type", "") == "array") {
    ASSERT_TRUE(value.is_array()) << where;
    for (const auto& v : value) expect_matches(schema["items"], v, where + "[]");
  } else if (schema.value("type", "") == "number") {
    EXPECT_TRUE(value.is_number()) << where;
  } else if (schema.value("type", "") == "integer") {
    EXPECT_TRUE(value.is_number_integer()) << where;
  } else if (schema.value("type", "") == "string") {
    EXPECT_TRUE(value.is_string()) << where;
  } else if (schema.value("type", "") == "boolean") {
    EXPECT_TRUE(value.is_boolean()) << where;
  }
}

TEST(Scene, WhatItWritesMatchesTheSchemasItAdvertises) {
  const json scene_schema = json::parse(scene_update_schema());
  const json transforms_schema = json::parse(frame_transforms_schema());
  EXPECT_EQ(scene_schema["title"], "foxglove.SceneUpdate");
  EXPECT_EQ(transforms_schema["title"], "foxglove.FrameTransforms");
  std::vector<SceneVehicle> v = {{5, Point{1, 1, 1}, Point{2, 2, 2}, "CONFLICT", "hold", true}};
  Trails trails;
  trails.add(5, 0, {0, 0, 0});
  trails.add(5, 1'000'000'000, {1, 1, 1});
  expect_matches(scene_schema, scene_update(v, trails, 7), "scene");
  expect_matches(transforms_schema, frame_transforms(v, 7), "transforms");
}

const std::string kToken = "0123456789abcdef0123456789abcdef";

json command(const std::string& kind, json vehicles) {
  return {
      {"op", "command"}, {"token", kToken}, {"request", 9}, {"kind", kind}, {"vehicles", vehicles}};
}

TEST(DashboardCommand, AWellFormedCommandWithTheTokenIsTaken) {
  json c = command("takeoff", {1, 3});
  c["altitude_m"] = 1.5;
  const ParsedCommand p = parse_command(c.dump(), kToken, 4);
  ASSERT_TRUE(p.command) << p.message;
  EXPECT_EQ(p.command->client, 4u);
  EXPECT_EQ(p.command->kind, swarm::msg::CMD_TAKEOFF);
  EXPECT_EQ(p.command->vehicles, (std::vector<std::uint16_t>{1, 3}));
  EXPECT_FLOAT_EQ(p.command->altitude_m, 1.5f);
  EXPECT_EQ(p.command->request, 9);
  for (const char* k : {"arm", "disarm", "takeoff", "hold", "land", "emergency"}) {
    ASSERT_TRUE(command_kind(k)) << k;
    EXPECT_STREQ(command_name(*command_kind(k)), k);
  }
}

TEST(DashboardCommand, EveryWrongRequestIsRefusedSayingWhat) {
  struct Case {
    std::string text, error, message;
  };
  json no_token = command("land", {1});
  no_token.erase("token");
  json wrong_token = command("land", {1});
  wrong_token["token"] = "0123456789abcdef0123456789abcdee";
  json high = command("takeoff", {1});
  high["altitude_m"] = 9;
  json text_altitude = command("takeoff", {1});
  text_altitude["altitude_m"] = "high";
  const std::vector<Case> cases = {
      {"{not json", "bad_request", "not a JSON object"},
      {R"({"op": "launch"})", "bad_request", "unknown op \"launch\""},
      {no_token.dump(), "not_authorised", "commands need the token printed when serve started"},
      {wrong_token.dump(), "not_authorised", "commands need the token printed when serve started"},
      {command("fly", {1}).dump(), "bad_request",
       "kind: 'fly' is not arm, disarm, takeoff, hold, land or emergency"},
      {command("land", json::array()).dump(), "bad_request",
       "vehicles: not a non-empty array of vehicle ids"},
      {command("land", {0}).dump(), "bad_request", "vehicles: 0 is not a vehicle id (1-65535)"},
      {command("land", {70000}).dump(), "bad_request",
       "vehicles: 70000 is not a vehicle id (1-65535)"},
      {command("land", {"2"}).dump(), "bad_request",
       "vehicles: \"2\" is not a vehicle id (1-65535)"},
      {high.dump(), "bad_request", "altitude_m: outside 0.3-4 m (0: the vehicle's)"},
      {text_altitude.dump(), "bad_request", "altitude_m: not a number"},
  };
  for (const Case& c : cases) {
    const ParsedCommand p = parse_command(c.text, kToken, 1);
    EXPECT_FALSE(p.command) << c.text;
    EXPECT_EQ(p.error, c.error) << c.text;
    EXPECT_EQ(p.message, c.message) << c.text;
  }
}

// The state a page draws: every vehicle as status --json shows it, with its trail and health, the
// bridge's link statistics, the flight volume the vehicles announce.
TEST(DashboardState, CarriesTheVehiclesTheirTrailsTheLinksAndTheVolume) {
  using namespace swarm;
  const auto now = std::chrono::steady_clock::now();
  std::map<std::uint16_t, gs::VehicleView> vehicles;
  gs::VehicleView& v = vehicles[2];
  v.id = 2;
  v.last_seen = now - std::chrono::milliseconds(300);
  msg::Telemetry t;
  t.vehicle_id(2);
  t.position_m(idl::vec3(1.0, 2.0, 0.5));
  t.mode(msg::MODE_HOLD);
  t.sample_stamp_ns(1234567890123456789ULL);
  v.telemetry = t;
  msg::Status st;
  st.vehicle_id(2);
  st.mode(msg::MODE_HOLD);
  st.link(msg::LINK_XBEE);
  st.health(msg::kHealthLinkDegraded);
  msg::VehicleLimits limits;
  limits.volume_min_m(idl::vec3(-5, -5, 0));
  limits.volume_max_m(idl::vec3(5, 5, 3));
  st.limits(limits);
  v.status = st;
  vehicles[3].id = 3;  // heard of, nothing received yet
  Trails trails;
  trails.add(2, 0, {0.123456, 2, 0.5});
  trails.add(2, 500'000'000, {1, 2, 0.5});
  std::map<std::uint16_t, msg::LinkStats> links;
  links[2].vehicle_id(2);
  links[2].link(msg::LINK_XBEE);
  links[2].frames_good(120);
  links[2].retries(4);
  links[2].latency_estimate_s(0.08f);

  const json j = state_json(vehicles, trails, links, now);
  EXPECT_EQ(j["op"], "state");
  ASSERT_EQ(j["vehicles"].size(), 2u);
  const json& a = j["vehicles"][0];
  EXPECT_EQ(a["id"], 2);
  EXPECT_EQ(a["mode"], "hold");
  EXPECT_EQ(a["link"], "xbee");
  EXPECT_EQ(a["position_m"], (json{1.0, 2.0, 0.5}));
  EXPECT_EQ(a["stamp_ns"], "1234567890123456789");
  EXPECT_EQ(a["health"], msg::kHealthLinkDegraded);
  EXPECT_TRUE(a["airborne"].get<bool>());
  EXPECT_NEAR(a["last_seen_s"].get<double>(), 0.3, 1e-6);
  EXPECT_EQ(a["trail"], (json{{0.12, 2.0, 0.5}, {1.0, 2.0, 0.5}}));
  const json& b = j["vehicles"][1];
  EXPECT_EQ(b["mode"], "unknown");
  EXPECT_TRUE(b["position_m"].is_null());
  EXPECT_TRUE(b["health"].is_null());
  EXPECT_FALSE(b["airborne"].get<bool>());
  ASSERT_EQ(j["links"].size(), 1u);
  EXPECT_EQ(j["links"][0]["vehicle"], 2);
  EXPECT_EQ(j["links"][0]["link"], "xbee");
  EXPECT_EQ(j["links"][0]["frames_good"], 120);
  EXPECT_EQ(j["links"][0]["retries"], 4);
  EXPECT_NEAR(j["links"][0]["latency_estimate_s"].get<double>(), 0.08, 1e-6);
  EXPECT_EQ(j["volume"]["min_m"], (json{-5.0, -5.0, 0.0}));
  EXPECT_EQ(j["volume"]["max_m"], (json{5.0, 5.0, 3.0}));
}

// Every topic the shipped Foxglove layout names is one `swarm-gs serve` advertises.
TEST(FoxgloveLayout, NamesOnlyTopicsTheServerAdvertises) {
  std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/configs/foxglove/swarm-layout.json");
  const json layout = json::parse(in, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(layout.is_object()) << "configs/foxglove/swarm-layout.json is not JSON";
  std::set<std::string> served = {kSceneTopic, kTransformsTopic};
  for (const auto& t : swarm::gs::swarm_topics()) served.insert(t.topic);
  // A message path's topic ends where its filter or first field begins.
  auto topic_of = [](const std::string& path) { return path.substr(0, path.find_first_of("{.")); };
  std::vector<std::string> named;
  for (const auto& [id, panel] : layout["configById"].items()) {
    if (panel.contains("topics"))
      for (const auto& [topic, settings] : panel["topics"].items()) named.push_back(topic);
    if (panel.contains("topicPath")) named.push_back(topic_of(panel["topicPath"]));
    if (panel.contains("paths"))
      for (const auto& p : panel["paths"]) named.push_back(topic_of(p["value"]));
  }
  EXPECT_GE(named.size(), 5u);
  for (const std::string& t : named) EXPECT_TRUE(served.count(t)) << t;
  // And every panel the layout places is configured.
  std::function<void(const json&)> placed = [&](const json& node) {
    if (node.is_string()) {
      EXPECT_TRUE(layout["configById"].contains(node.get<std::string>())) << node;
      return;
    }
    placed(node["first"]);
    placed(node["second"]);
  };
  placed(layout["layout"]);
}

}  // namespace
