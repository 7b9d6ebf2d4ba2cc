// What the ground station knows of the swarm: every vehicle seen on DDS, its latest telemetry and
// status, and whether it is alive. Liveliness comes from the status topic's QoS (the vehicle's
// control loop asserts it); a vehicle whose status writer loses liveliness is LOST until it
// writes again. Two processes claiming one id are a CONFLICT.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "swarm/groundstation/path.hpp"
#include "swarm/idl/dds.hpp"

namespace swarm::gs {

enum class VehicleState { kOk, kLost, kConflict };
const char* to_string(VehicleState s);
const char* to_string(msg::FlightMode m);
// The modes in which the vehicle is off the ground (or may be).
bool airborne(msg::FlightMode m);
// The limits a vehicle announces in its status.
VehicleLimits limits_of(const msg::Status& s);

struct VehicleView {
  std::uint16_t id = 0;
  std::optional<msg::Telemetry> telemetry;
  std::optional<msg::Status> status;
  std::chrono::steady_clock::time_point last_seen{};
  std::set<std::uint64_t> instances;  // process instances seen with this id
  bool alive = true;
  idl::dds::InstanceHandle_t status_writer;  // the writer whose liveliness is this vehicle's
  VehicleState state() const;
  // The mode of the newer of the last status and the last telemetry (both stamped on the swarm
  // clock); none before either has arrived.
  std::optional<msg::FlightMode> mode() const;
  // to_string(mode()), or "unknown".
  const char* mode_name() const;
  const char* link_name() const;  // "dds" or "xbee"
  // What a failsafe did, from the last status: "link lost: land", "-" if nothing (or no status).
  std::string failsafe_text() const;
};

class SwarmView {
 public:
  explicit SwarmView(idl::Participant& participant);
  // Takes everything that arrived. Call it from the thread that owns the view.
  void poll();
  const std::map<std::uint16_t, VehicleView>& vehicles() const { return vehicles_; }
  // Number of vehicles that have sent a status.
  std::size_t with_status() const;
  // Status writers matched so far (vehicle processes, bridges): what discovery has found.
  std::size_t status_writers() const;
  // The swarm clock now, estimated from telemetry: a sample's stamp plus the wall time since it
  // was published, at the vehicle's clock rate. From the given vehicles' latest samples (all
  // vehicles if none given): the latest estimate, and in spread_s how far the estimates differ
  // (vehicles that do not share one clock). 0 before any telemetry.
  std::uint64_t swarm_clock_ns(const std::vector<std::uint16_t>& ids = {},
                               double* spread_s = nullptr) const;
  // Samples dropped because their writer may not speak for the vehicle they name (a vehicle's
  // identity publishing as another, on a secured domain: Participant::speaks_for).
  std::size_t impostor_samples() const { return impostor_samples_; }

 private:
  // Liveliness changes arrive on a DDS thread; they are queued and applied in poll(). The
  // participant keeps the listener as long as the reader it listens to, which outlives the view.
  struct LivelinessListener : idl::dds::DataReaderListener {
    void on_liveliness_changed(idl::dds::DataReader*,
                               const idl::dds::LivelinessChangedStatus& status) override;
    std::mutex mutex;
    std::deque<std::pair<idl::dds::InstanceHandle_t, bool>> events;  // writer, alive
  };

  VehicleView& at(std::uint16_t id);
  std::shared_ptr<LivelinessListener> liveliness_ = std::make_shared<LivelinessListener>();
  const idl::Participant& participant_;
  idl::dds::DataReader* telemetry_;
  idl::dds::DataReader* status_;
  std::size_t impostor_samples_ = 0;
  std::map<std::uint16_t, VehicleView> vehicles_;
};

// How long a command for "all" listened for the swarm: until discovery had settled (for quiet_s,
// after the first vehicle, no status writer matched and no vehicle reported anew) or max_s passed.
struct Listened {
  double seconds = 0;
  bool settled = false;
};
Listened listen_until_settled(SwarmView& view, double max_s, double quiet_s);

// The swarm as a table: one row per vehicle (id, mode, state, link, position, disturbance, age,
// failsafe), ages counted to `now`.
std::string status_table(const SwarmView& view, std::chrono::steady_clock::time_point now);

}  // namespace swarm::gs
