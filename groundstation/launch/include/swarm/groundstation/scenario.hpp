// A scenario: which simulated vehicles a launch starts, where, how fast the shared clock runs, and
// the mission steps the ground station flies them through. Read from YAML with the project's strict
// reader (every key documented in configs/scenarios/three.yaml; errors name file, line and key).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "swarm/firmware/xbee_frame.hpp"
#include "swarm/groundstation/formation.hpp"
#include "swarm/groundstation/path_kinds.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs {

struct ScenarioVehicle {
  std::uint16_t id = 0;
  std::array<double, 3> start_m{};  // ENU, on the ground (z = 0) unless it starts in the air
  std::string vehicle_file;         // absolute or relative to the working directory; empty: default
  std::string controller;           // "mpc", "pid" or empty (the vehicle file's)
  bool xbee = false;                // its only link is an XBee radio (link: xbee)
  // firmware: qemu: the flight core runs in the MCU image under QEMU, with a hardware-in-the-loop
  // plant (swarm-agent hil) and the radio (so xbee too); else a simulated vehicle (swarm-agent run).
  bool qemu = false;
};

struct MissionStep {
  enum class Action {
    kArm,
    kDisarm,
    kTakeoff,
    kHold,
    kLand,
    kEmergency,
    kWait,
    kFormation,
    kTrajectory,
    kGoto
  };
  Action action = Action::kWait;
  std::vector<std::uint16_t>
      agents;                // the targets, sorted; every vehicle of the scenario for "all"
  float altitude_m = 0;      // takeoff: 0 means the vehicle's own default
  double seconds = 0;        // wait: simulated seconds
  double ack_timeout_s = 5;  // wall-clock seconds to wait for acknowledgements
  // takeoff/land/emergency: simulated seconds for every target to reach hold (takeoff) or the
  // ground (land, emergency) after accepting.
  double settle_timeout_s = 30;
  // formation, trajectory, goto: what to fly (a formation's centre, when not given, is where the
  // targets are: their mean position), how to start it, what to keep.
  FormationSpec formation;
  bool centre_given = false;
  PathSpec path;
  bool governed = false;
  bool allow_partial = false;
  double lead_s = 2.0;  // simulated seconds between the ready barrier and the start
  std::string text;     // as the scenario wrote it, for logs: "takeoff 1.2 m (1-3)", with its line
  int line = 0;
};

// A plan step's targets fly their plan, and the plan keeps these between every pair.
struct SeparationSpec {
  double separation_m = 0.5;
  double margin_m = 0.15;
};

const char* to_string(MissionStep::Action a);
msg::CommandKind command_kind(MissionStep::Action a);  // not for kWait

// link: xbee: vehicles that reach DDS only through an emulated XBee network (swarm-bridge radio-sim)
// and a bridge, as radio vehicles would.
struct RadioSpec {
  double latency_ms = 150;
  double kbps = 20;
  double loss = 0;
  int mac_retries = 3;
  fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
  std::string radios;  // radios file ("": configs/radios.yaml)
};

struct Scenario {
  std::string source;
  std::string name;
  std::string description;
  double speed = 1.0;
  double duration_s = 0;  // simulated; 0: end with the mission (or on a signal when there is none)
  // processes: per-vehicle (1), one (every vehicle) or N vehicles per swarm-agent process.
  std::size_t vehicles_per_process = 1;
  bool one_process = false;  // processes: one
  // discovery: simple | server, discovery_server: HOST:PORT[,HOST:PORT] (default 127.0.0.1:11811).
  // Unset: the launcher's own (--discovery, the environment), with servers started elsewhere; set
  // to server: the launch starts the servers, on addresses of this host, and stops them last.
  std::optional<idl::DiscoveryConfig> discovery;
  // Command prefixes the launch starts processes through, to put them on another host or network
  // namespace ("ip netns exec vehicles"): the vehicles on DDS, and the radio side (the emulator,
  // the bridge, the radio vehicles, MCU images). Empty: here.
  std::vector<std::string> run_vehicles_with;
  std::vector<std::string> run_radio_with;
  bool xbee =
      false;  // a vehicle is on the radio: the launch starts the radio emulator and the bridge
  RadioSpec radio;
  std::string firmware_image;  // firmware: qemu: the MCU image ("": the mcu build's swarm-fw.elf)
  double discovery_timeout_s = 30;        // wall clock
  std::vector<ScenarioVehicle> vehicles;  // sorted by id
  std::vector<MissionStep> mission;
  SeparationSpec separation;
  std::string record;  // MCAP file the launch records the swarm into ("": none); relative to the
                       // working directory
  std::string secure;  // DDS Security: the credentials folder of scripts/make-certs.sh ("": none)

  std::vector<std::uint16_t> ids() const;
  // The vehicles on the radio, and those of them flown by the MCU image.
  std::vector<std::uint16_t> xbee_ids() const;
  std::vector<std::uint16_t> qemu_ids() const;
};

// The vehicles of each vehicle process, in id order: up to vehicles_per_process of those that fly
// one vehicle file and controller on DDS; a vehicle on a radio (or the MCU image) alone.
std::vector<std::vector<const ScenarioVehicle*>> process_groups(const Scenario& s);
// The processes of those that are DDS participants (simulated vehicles; an MCU image's HIL plant).
std::size_t dds_processes(const Scenario& s);
// The fewest vehicles per process, at least the scenario's, with which its DDS processes and
// `others` participants number at most `budget`; nullopt if none.
std::optional<std::size_t> vehicles_per_process_within(const Scenario& s, std::size_t others,
                                                       std::size_t budget);

// Throws config::ConfigError naming file, line and key for anything wrong, including a vehicle file
// that does not exist, ids used twice, vehicles starting closer than 0.5 m and mission steps naming
// vehicles the scenario does not have.
Scenario load_scenario(const std::string& path);

}  // namespace swarm::gs
