#include "swarm/groundstation/scenario.hpp"

#include <sstream>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "swarm/config/config_reader.hpp"
#include "swarm/config/ids.hpp"

namespace swarm::gs {

namespace {

using config::ConfigError;
using config::ConfigNode;

// Vehicles closer than this at the start would collide on takeoff.
constexpr double kMinStartSpacing_m = 0.5;

ConfigError error_at(const ConfigNode& n, const std::string& key, const std::string& message) {
  return ConfigError(n.file(), n.line(), n.path().empty() ? key : n.path() + "." + key, message);
}

// A vehicle file named relative to the scenario; it must exist.
std::string vehicle_file(const ConfigNode& n, const std::string& scenario_path) {
  const std::string rel = n.string("vehicle", "");
  if (rel.empty()) return "";
  const std::filesystem::path p = std::filesystem::path(scenario_path).parent_path() / rel;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    throw error_at(n, "vehicle",
                   "vehicle file " + p.string() + (ec ? ": " + ec.message() : " not found"));
  }
  return p.string();
}

std::string controller(const ConfigNode& n) {
  return n.choice("controller", "", {"", "mpc", "pid"});
}

// A vehicle's link and firmware, from its own keys or the scenario's (`defaults`).
void link_and_firmware(const ConfigNode& n, ScenarioVehicle& v, const ScenarioVehicle& defaults) {
  v.qemu =
      n.has("firmware") ? n.choice("firmware", "sim", {"sim", "qemu"}) == "qemu" : defaults.qemu;
  if (n.has("link")) {
    v.xbee = n.choice("link", "dds", {"dds", "xbee"}) == "xbee";
    if (v.qemu && !v.xbee)
      throw error_at(n, "link", "firmware: qemu flies on the radio: link: xbee");
  } else {
    v.xbee = defaults.xbee || v.qemu;
  }
}

std::array<double, 3> start(const ConfigNode& n, const std::string& key,
                            const std::array<double, 3>& def) {
  const std::vector<double> v = n.numbers(key, {def[0], def[1], def[2]}, 3, 3, -1000.0, 1000.0);
  if (v[2] < 0) throw error_at(n, key, "z must not be below the ground (0)");
  return {v[0], v[1], v[2]};
}

std::vector<ScenarioVehicle> read_vehicles(const ConfigNode& root, const std::string& path) {
  const std::string default_file = vehicle_file(root, path);
  const std::string default_controller = controller(root);
  ScenarioVehicle defaults;
  link_and_firmware(root, defaults, ScenarioVehicle{});
  std::vector<ScenarioVehicle> out;
  if (root.has("vehicles") && root.has("grid")) {
    throw error_at(root, "grid", "give either vehicles (a list) or grid, not both");
  }
  if (root.has("grid")) {
    const ConfigNode g = root.child("grid");
    const int count = g.integer("count", 3, 1, 1000);
    const int first = g.integer("first_id", 1, 1, 65535);
    if (first + count - 1 > 65535) throw error_at(g, "count", "ids would pass 65535");
    const int columns =
        g.integer("columns", static_cast<int>(std::ceil(std::sqrt(count))), 1, 1000);
    const double spacing = g.number("spacing_m", 1.0, kMinStartSpacing_m, 100.0);
    const std::array<double, 3> origin = start(g, "origin_m", {0, 0, 0});
    for (int k = 0; k < count; ++k) {
      ScenarioVehicle v;
      v.id = static_cast<std::uint16_t>(first + k);
      v.start_m = {origin[0] + spacing * (k % columns), origin[1] + spacing * (k / columns),
                   origin[2]};
      v.vehicle_file = default_file;
      v.controller = default_controller;
      v.xbee = defaults.xbee;
      v.qemu = defaults.qemu;
      out.push_back(v);
    }
    return out;
  }
  const std::vector<ConfigNode> list = root.children("vehicles");
  if (list.empty()) throw error_at(root, "vehicles", "required: a list of vehicles, or grid");
  std::map<int, int> line_of_id;
  for (const ConfigNode& n : list) {
    ScenarioVehicle v;
    if (!n.has("id")) throw error_at(n, "id", "required key missing");
    const int id = n.integer("id", 0, 1, 65535);
    if (auto [it, fresh] = line_of_id.emplace(id, n.line()); !fresh) {
      throw error_at(n, "id",
                     fmt::format("vehicle {} is already listed on line {}", id, it->second));
    }
    v.id = static_cast<std::uint16_t>(id);
    v.start_m = start(n, "start_m", {0, 0, 0});
    v.vehicle_file = n.has("vehicle") ? vehicle_file(n, path) : default_file;
    v.controller = n.has("controller") ? controller(n) : default_controller;
    link_and_firmware(n, v, defaults);
    out.push_back(v);
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const auto& a = out[i].start_m;
      const auto& b = out[j].start_m;
      const double d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      if (d < kMinStartSpacing_m) {
        throw error_at(list[i], "start_m",
                       fmt::format("{:.2f} m from vehicle {}: vehicles start at least {} m apart",
                                   d, out[j].id, kMinStartSpacing_m));
      }
    }
  }
  return out;
}

Point3 point(const ConfigNode& n, const std::string& key, const Point3& def) {
  const std::vector<double> v = n.numbers(key, {def.x, def.y, def.z}, 3, 3, -1e4, 1e4);
  return {v[0], v[1], v[2]};
}

// x, y, z triples in one flat list: [x1, y1, z1, x2, y2, z2, ...].
std::vector<Point3> points(const ConfigNode& n, const std::string& key) {
  const std::vector<double> v = n.numbers(key, {}, 0, 3 * 1000, -1e4, 1e4);
  if (v.size() % 3 != 0)
    throw error_at(n, key, "give x, y, z for each point (a multiple of 3 numbers)");
  std::vector<Point3> out;
  for (std::size_t i = 0; i < v.size(); i += 3) out.push_back({v[i], v[i + 1], v[i + 2]});
  return out;
}

void read_plan_step(const ConfigNode& n, MissionStep& s, const std::string& path,
                    double default_lead_s) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  s.governed = n.boolean("governed", false);
  s.allow_partial = n.boolean("allow_partial", false);
  s.lead_s = n.number("lead_s", default_lead_s, 0.2, 600.0);
  s.settle_timeout_s = n.number("settle_timeout_s", 30.0, 1.0, 3600.0);
  if (s.action == MissionStep::Action::kFormation) {
    FormationSpec& f = s.formation;
    const std::string shape =
        n.choice("shape", "", {"line", "column", "grid", "circle", "wedge", "custom"});
    if (shape.empty()) throw error_at(n, "shape", "required key missing");
    parse_shape(shape, &f.shape);
    f.spacing_m = n.number("spacing_m", 1.0, 0.1, 100.0);
    f.radius_m = n.number("radius_m", 0.0, 0.0, 1000.0);
    f.heading_rad = n.number("heading_deg", 0.0, -360.0, 360.0) * kDeg;
    s.centre_given = n.has("centre_m");
    f.centre_m = point(n, "centre_m", {0, 0, 1});
    if (f.shape == FormationSpec::Shape::kCustom) {
      f.offsets_m = points(n, "offsets_m");
      if (f.offsets_m.empty()) throw error_at(n, "offsets_m", "custom: give the slots' offsets");
    }
    s.text = fmt::format("formation {} ({})", shape, config::format_ids(s.agents));
    return;
  }
  PathSpec& p = s.path;
  if (s.action == MissionStep::Action::kGoto) {
    if (!n.has("position_m")) throw error_at(n, "position_m", "required key missing");
    p.kind = PathSpec::Kind::kGoto;
    p.to_m = point(n, "position_m", {});
    s.text = fmt::format("goto ({}, {}, {}) ({})", p.to_m.x, p.to_m.y, p.to_m.z,
                         config::format_ids(s.agents));
    return;
  }
  const std::string kind =
      n.choice("kind", "", {"line", "circle", "sine", "figure8", "waypoints", "file", "rotate"});
  if (kind.empty()) throw error_at(n, "kind", "required key missing");
  parse_path_kind(kind, &p.kind);
  switch (p.kind) {
    case PathSpec::Kind::kLine:
      if (!n.has("to_m")) throw error_at(n, "to_m", "required key missing");
      p.to_m = point(n, "to_m", {});
      p.speed_m_s = n.number("speed_m_s", 0.0, 0.0, 10.0);
      break;
    case PathSpec::Kind::kWaypoints:
      p.waypoints_m = points(n, "waypoints_m");
      if (p.waypoints_m.empty()) throw error_at(n, "waypoints_m", "required: at least one point");
      p.speed_m_s = n.number("speed_m_s", 0.0, 0.0, 10.0);
      break;
    case PathSpec::Kind::kCircle:
      p.radius_m = n.number("radius_m", 1.0, 0.05, 1000.0);
      p.has_centre = n.has("centre_m");
      p.centre_m = point(n, "centre_m", {});
      p.period_s = n.number("period_s", 20.0, 0.5, 1e5);
      p.cycles = n.number("cycles", 1.0, 0.01, 1000.0);
      break;
    case PathSpec::Kind::kSine:
    case PathSpec::Kind::kFigure8:
      p.amplitude_m = n.number("amplitude_m", 0.5, 0.01, 1000.0);
      p.period_s = n.number("period_s", 20.0, 0.5, 1e5);
      p.cycles = n.number("cycles", 1.0, 0.01, 1000.0);
      if (p.kind == PathSpec::Kind::kSine) {
        const std::string axis = n.choice("axis", "y", {"x", "y", "z"});
        p.axis = axis == "x" ? 0 : axis == "y" ? 1 : 2;
      }
      break;
    case PathSpec::Kind::kFile: {
      const std::string rel = n.string("file", "");
      if (rel.empty()) throw error_at(n, "file", "required key missing");
      p.file = (std::filesystem::path(path).parent_path() / rel).string();
      break;
    }
    case PathSpec::Kind::kRotate:
      if (!n.has("angle_deg")) throw error_at(n, "angle_deg", "required key missing");
      p.angle_rad = n.number("angle_deg", 0.0, -3600.0, 3600.0) * kDeg;
      break;
    case PathSpec::Kind::kGoto:
      break;
  }
  s.text = fmt::format("trajectory {} ({})", kind, config::format_ids(s.agents));
}

MissionStep read_step(const ConfigNode& n, const std::vector<std::uint16_t>& ids,
                      const std::string& path, double default_lead_s, double default_timeout_s) {
  MissionStep s;
  s.line = n.line();
  const std::string action = n.choice("do", "",
                                      {"arm", "disarm", "takeoff", "hold", "land", "emergency",
                                       "wait", "formation", "trajectory", "goto"});
  static const std::map<std::string, MissionStep::Action> actions = {
      {"arm", MissionStep::Action::kArm},
      {"disarm", MissionStep::Action::kDisarm},
      {"takeoff", MissionStep::Action::kTakeoff},
      {"hold", MissionStep::Action::kHold},
      {"land", MissionStep::Action::kLand},
      {"emergency", MissionStep::Action::kEmergency},
      {"wait", MissionStep::Action::kWait},
      {"formation", MissionStep::Action::kFormation},
      {"trajectory", MissionStep::Action::kTrajectory},
      {"goto", MissionStep::Action::kGoto}};
  if (action.empty()) throw error_at(n, "do", "required key missing");
  s.action = actions.at(action);
  if (s.action == MissionStep::Action::kWait) {
    s.seconds = n.required_number("seconds", 0.0, 1e6);
    s.text = fmt::format("wait {} s", s.seconds);
    return s;
  }
  const std::string agents = n.string("agents", "all");
  try {
    s.agents = config::parse_ids(agents);
  } catch (const std::invalid_argument& e) {
    throw error_at(n, "agents", e.what());
  }
  if (s.agents.empty()) s.agents = ids;
  for (std::uint16_t id : s.agents) {
    if (!std::binary_search(ids.begin(), ids.end(), id)) {
      throw error_at(n, "agents", fmt::format("vehicle {} is not in this scenario", id));
    }
  }
  s.ack_timeout_s = n.number("timeout_s", default_timeout_s, 0.1, 600.0);
  if (s.action == MissionStep::Action::kFormation || s.action == MissionStep::Action::kTrajectory ||
      s.action == MissionStep::Action::kGoto) {
    read_plan_step(n, s, path, default_lead_s);
    return s;
  }
  if (s.action == MissionStep::Action::kTakeoff) {
    const double alt = n.number("altitude_m", 0.0, 0.0, 4.0);
    if (alt != 0 && alt < 0.3)
      throw error_at(n, "altitude_m", "0 (the vehicle's default) or 0.3 to 4 m");
    s.altitude_m = static_cast<float>(alt);
  }
  if (s.action == MissionStep::Action::kTakeoff || s.action == MissionStep::Action::kLand ||
      s.action == MissionStep::Action::kEmergency) {
    s.settle_timeout_s = n.number("settle_timeout_s", 30.0, 1.0, 3600.0);
  }
  s.text = action;
  if (s.altitude_m > 0) s.text += fmt::format(" {} m", s.altitude_m);
  s.text += " (" + config::format_ids(s.agents) + ")";
  return s;
}

}  // namespace

const char* to_string(MissionStep::Action a) {
  switch (a) {
    case MissionStep::Action::kArm:
      return "arm";
    case MissionStep::Action::kDisarm:
      return "disarm";
    case MissionStep::Action::kTakeoff:
      return "takeoff";
    case MissionStep::Action::kHold:
      return "hold";
    case MissionStep::Action::kLand:
      return "land";
    case MissionStep::Action::kEmergency:
      return "emergency";
    case MissionStep::Action::kWait:
      return "wait";
    case MissionStep::Action::kFormation:
      return "formation";
    case MissionStep::Action::kTrajectory:
      return "trajectory";
    case MissionStep::Action::kGoto:
      return "goto";
  }
  return "?";
}

msg::CommandKind command_kind(MissionStep::Action a) {
  switch (a) {
    case MissionStep::Action::kArm:
      return msg::CMD_ARM;
    case MissionStep::Action::kDisarm:
      return msg::CMD_DISARM;
    case MissionStep::Action::kTakeoff:
      return msg::CMD_TAKEOFF;
    case MissionStep::Action::kLand:
      return msg::CMD_LAND;
    case MissionStep::Action::kEmergency:
      return msg::CMD_EMERGENCY_LAND;
    case MissionStep::Action::kHold:
    case MissionStep::Action::kWait:
    case MissionStep::Action::kFormation:
    case MissionStep::Action::kTrajectory:
    case MissionStep::Action::kGoto:
      break;
  }
  return msg::CMD_HOLD;
}

std::vector<std::uint16_t> Scenario::ids() const {
  std::vector<std::uint16_t> out;
  for (const ScenarioVehicle& v : vehicles) out.push_back(v.id);
  return out;
}

std::vector<std::uint16_t> Scenario::xbee_ids() const {
  std::vector<std::uint16_t> out;
  for (const ScenarioVehicle& v : vehicles) {
    if (v.xbee) out.push_back(v.id);
  }
  return out;
}

std::vector<std::uint16_t> Scenario::qemu_ids() const {
  std::vector<std::uint16_t> out;
  for (const ScenarioVehicle& v : vehicles) {
    if (v.qemu) out.push_back(v.id);
  }
  return out;
}

// A command prefix, split on spaces ("ip netns exec vehicles").
std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// processes: per-vehicle, one, or how many vehicles each process flies.
std::size_t read_processes(const ConfigNode& root, const std::string& text, std::size_t vehicles) {
  if (text == "per-vehicle") return 1;
  if (text == "one") return std::max<std::size_t>(vehicles, 1);
  std::size_t used = 0;
  int per = 0;
  try {
    per = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || per < 1) {
    throw error_at(
        root, "processes",
        "\"" + text + "\" is neither per-vehicle, one, nor a number of vehicles per process");
  }
  return static_cast<std::size_t>(per);
}

// discovery: simple | server, and the servers a launch with discovery: server starts.
std::optional<idl::DiscoveryConfig> read_discovery(const ConfigNode& root) {
  if (!root.has("discovery")) {
    if (root.has("discovery_server"))
      throw error_at(root, "discovery_server", "a server list needs discovery: server");
    return std::nullopt;
  }
  const std::string mode = root.choice("discovery", "simple", {"simple", "server"});
  const std::string servers = root.string("discovery_server", "");
  if (mode == "simple" && !servers.empty())
    throw error_at(root, "discovery_server", "a server list needs discovery: server");
  try {
    return idl::discovery_config(mode, mode == "server" && servers.empty() ? "127.0.0.1" : servers,
                                 "discovery_server");
  } catch (const idl::DiscoveryError& e) {
    throw error_at(root, "discovery_server", e.message());
  }
}

std::vector<std::vector<const ScenarioVehicle*>> process_groups(const Scenario& s) {
  std::vector<std::vector<const ScenarioVehicle*>> groups;
  bool open = false;  // the last group takes more
  for (const ScenarioVehicle& v : s.vehicles) {
    if (v.xbee) {  // its own radio, or its own MCU image
      groups.push_back({&v});
      open = false;
      continue;
    }
    const ScenarioVehicle* first = open ? groups.back().front() : nullptr;
    if (!first || groups.back().size() >= s.vehicles_per_process ||
        first->vehicle_file != v.vehicle_file || first->controller != v.controller) {
      groups.emplace_back();
      open = true;
    }
    groups.back().push_back(&v);
  }
  return groups;
}

std::size_t dds_processes(const Scenario& s) {
  std::size_t n = 0;
  for (const auto& group : process_groups(s)) n += !group.front()->xbee || group.front()->qemu;
  return n;
}

std::optional<std::size_t> vehicles_per_process_within(const Scenario& s, std::size_t others,
                                                       std::size_t budget) {
  Scenario grouped = s;
  std::size_t sims = 0;
  for (const ScenarioVehicle& v : s.vehicles) sims += !v.xbee;
  // Fewer processes with every vehicle more per process, though not in every step (a process
  // holds one vehicle file and controller): the first that fits.
  while (dds_processes(grouped) + others > budget) {
    if (grouped.vehicles_per_process >= sims) return std::nullopt;
    ++grouped.vehicles_per_process;
  }
  return grouped.vehicles_per_process;
}

Scenario load_scenario(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  Scenario s;
  s.source = path;
  s.name = root.string("name", std::filesystem::path(path).stem().string());
  s.description = root.string("description", "");
  s.speed = root.number("speed", 1.0, 0.01, 100.0);
  s.duration_s = root.number("duration_s", 0.0, 0.0, 1e6);
  s.discovery_timeout_s = root.number("discovery_timeout_s", 30.0, 1.0, 600.0);
  s.vehicles = read_vehicles(root, path);
  const std::string processes = root.string("processes", "per-vehicle");
  s.one_process = processes == "one";
  s.vehicles_per_process = read_processes(root, processes, s.vehicles.size());
  s.discovery = read_discovery(root);
  s.run_vehicles_with = words(root.string("run_vehicles_with", ""));
  s.run_radio_with = words(root.string("run_radio_with", ""));
  s.xbee = !s.xbee_ids().empty();
  if (root.has("radio")) {
    const ConfigNode r = root.child("radio");
    if (!s.xbee) throw error_at(root, "radio", "a radio: section needs a vehicle with link: xbee");
    s.radio.latency_ms = r.number("latency_ms", s.radio.latency_ms, 0.0, 10000.0);
    s.radio.kbps = r.number("kbps", s.radio.kbps, 0.1, 1000.0);
    s.radio.loss = r.number("loss", s.radio.loss, 0.0, 0.9);
    s.radio.mac_retries = r.integer("mac_retries", s.radio.mac_retries, 0, 10);
    s.radio.api_mode = static_cast<fw::XbeeApiMode>(
        r.integer("api_mode", fw::ap_parameter(s.radio.api_mode), 1, 2));
    s.radio.radios = r.string("radios", "");
    if (!s.radio.radios.empty() && std::filesystem::path(s.radio.radios).is_relative()) {
      s.radio.radios = (std::filesystem::path(path).parent_path() / s.radio.radios).string();
    }
  }
  if (s.xbee && s.one_process)
    throw error_at(root, "processes", "link: xbee flies one vehicle per process (one radio each)");
  if (!s.qemu_ids().empty() && s.speed != 1.0) {
    throw error_at(root, "speed", "firmware: qemu runs in real time: speed must be 1");
  }
  s.firmware_image = root.string("firmware_image", "");
  if (!s.firmware_image.empty() && std::filesystem::path(s.firmware_image).is_relative()) {
    s.firmware_image = (std::filesystem::path(path).parent_path() / s.firmware_image).string();
  }
  std::sort(s.vehicles.begin(), s.vehicles.end(),
            [](const ScenarioVehicle& a, const ScenarioVehicle& b) { return a.id < b.id; });
  if (s.one_process) {
    for (const ScenarioVehicle& v : s.vehicles) {
      if (v.vehicle_file != s.vehicles.front().vehicle_file ||
          v.controller != s.vehicles.front().controller) {
        throw error_at(root, "processes",
                       "one process flies one vehicle file and controller; vehicle " +
                           std::to_string(v.id) + " asks for another");
      }
    }
  }
  const std::vector<std::uint16_t> ids = s.ids();
  s.record = root.string("record", "");
  s.secure = root.string("secure", "");
  s.separation.separation_m = root.number("separation_m", 0.5, 0.05, 100.0);
  s.separation.margin_m = root.number("separation_margin_m", 0.15, 0.0, 100.0);
  // A plan's start must reach every vehicle, and their confirmations come back, within half the lead:
  // over the radio that is two crossings of the ~150 ms link for each vehicle, in turn.
  // Answers too: a lossy link may need several of the bridge's resends.
  // Six seconds of wall clock, so that a start survives a resend or a busy machine.
  const double default_lead_s = s.xbee ? 6.0 * s.speed : 2.0;
  const double default_timeout_s = s.xbee ? 20.0 : 5.0;
  for (const ConfigNode& n : root.children("mission")) {
    s.mission.push_back(read_step(n, ids, path, default_lead_s, default_timeout_s));
  }
  root.finish();
  return s;
}

}  // namespace swarm::gs
