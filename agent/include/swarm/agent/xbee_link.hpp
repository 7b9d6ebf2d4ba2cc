// A vehicle whose only link is an XBee radio (swarm-agent run --link xbee:DEV), as the MCU will
// fly: API frames on a serial device, compact radio packets (firmware/radio_packets.hpp) to and
// from the ground bridge's coordinator, every command authenticated and executed once
// (radio_reliability.hpp), telemetry kept to the vehicle's link budget (link_budget.hpp).
//
// The fleet sees DDS messages; this link translates. A radio command becomes a Command whose
// issuer is the bridge's session and whose sequence is the radio sequence; a trajectory arrives in
// chunks and becomes one Trajectory whose issuer and sequence are its plan handle. The answers the
// fleet gives go back as authenticated acks; a resend of something already answered gets the same
// answer again from here, without reaching the fleet.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "swarm/agent/fleet_link.hpp"
#include "swarm/agent/vehicle_config.hpp"
#include "swarm/firmware/link_budget.hpp"
#include "swarm/firmware/radio_endpoint.hpp"
#include "swarm/firmware/radio_packets.hpp"
#include "swarm/firmware/radio_reliability.hpp"
#include "swarm/firmware/xbee_frame.hpp"
#include "swarm/idl/radios_config.hpp"
#include "swarm/idl/serial_port.hpp"

namespace swarm::agent {

struct XbeeLinkCounters {
  std::uint64_t frames_good = 0;
  std::uint64_t frames_bad = 0;        // checksum, length, escape errors of the decoder
  std::uint64_t packets_bad = 0;       // RF data that is not a packet for this vehicle, or one it cannot read
  std::uint64_t forged = 0;            // commands whose tag did not verify
  std::uint64_t replayed = 0;          // too old or of an older session
  std::uint64_t duplicates = 0;        // resends answered again
  std::uint64_t telemetry_sent = 0;
  std::uint64_t telemetry_skipped = 0; // left out to keep to the budget
  std::uint64_t bytes_sent = 0;
  std::uint64_t reconnects = 0;
};

class XbeeLink : public FleetLink {
 public:
  // The stamps of the fleet are epoch_ns + control step * period_s (the vehicle's own clock).
  XbeeLink(std::string device, int baud, fw::XbeeApiMode mode, const idl::RadioEntry& radio,
           const RadioBudget& budget, double period_s, std::uint64_t epoch_ns);

  // Reads what the radio received and turns it into commands and trajectories for the fleet. The
  // device going away is logged and it is reopened, every half second, until it is back.
  void poll();

  bool take_command(msg::Command& c) override;
  bool take_trajectory(msg::Trajectory& t) override;
  void send_ack(const msg::CommandAck& a) override;
  void send_telemetry(const msg::Telemetry& t) override;
  void send_status(const msg::Status& s) override;
  void send_truth(const msg::SimTruth&) override {}
  bool duplicate(std::uint16_t) const override { return false; }
  msg::LinkKind kind() const override { return msg::LINK_XBEE; }

  // What the decoder, the endpoint and the budget counted, with this link's own counts.
  XbeeLinkCounters counters() const;
  const fw::CommandGateCounters& gate_counters() const { return endpoint_.gate_counters(); }

 private:
  using clock = std::chrono::steady_clock;
  using RadioRef = fw::RadioRef;
  void receive(const std::uint8_t* rf, std::size_t length);
  void on_command(const fw::RadioRef& ref, const fw::CommandBody& body);
  void on_chunk(const fw::RadioRef& ref, const fw::TrajectoryChunkBody& chunk);
  // Sends the ack of (session, sequence), which the endpoint keeps to answer a resend with.
  void answer(const fw::RadioRef& ref, const fw::AckBody& body);
  void send_answer(const std::uint8_t* bytes, std::size_t n);
  std::uint32_t now_ms() const;
  void transmit(const std::uint8_t* rf, std::size_t length);
  bool open();
  std::uint32_t step_of(std::uint64_t stamp_ns) const;
  std::uint64_t stamp_of(std::uint32_t step) const;

  std::string device_;
  int baud_;
  fw::XbeeApiMode mode_;
  idl::RadioEntry radio_;
  double period_s_;
  std::uint64_t epoch_ns_;
  std::unique_ptr<idl::SerialPort> port_;
  clock::time_point next_open_{};
  fw::XbeeDecoder decoder_;
  // Decoding, authentication, replay window and the answers kept for resends (the MCU's too).
  fw::RadioEndpoint endpoint_;
  XbeeLinkCounters counters_;  // reconnects, bytes and telemetry sent: the rest is derived

  std::deque<msg::Command> commands_;
  std::deque<msg::Trajectory> trajectories_;
  // Plans being assembled from their chunks, by handle, and the last few complete ones (a start
  // names one of them).
  struct Plan {
    std::uint16_t chunk_count = 0;
    std::uint32_t start_step = 0;  // a load and start at once
    std::uint64_t touched = 0;     // when a chunk last came: the stalest is dropped first
    std::map<std::uint16_t, std::vector<fw::RadioTrajectoryPoint>> chunks;
  };
  std::map<std::uint16_t, Plan> assembling_;
  std::uint64_t chunks_seen_ = 0;
  std::map<std::uint16_t, std::vector<msg::TrajectoryPoint>> loaded_;
  std::deque<std::uint16_t> loaded_order_;
  // The fleet's answer to a trajectory goes to the radio packet that completed or started it:
  // by (plan handle, start stamp).
  std::map<std::pair<std::uint16_t, std::uint64_t>, std::deque<RadioRef>> trajectory_refs_;

  // Acks first, then status, telemetry with what is left (firmware/link_budget.hpp).
  fw::LinkBudgetConfig budget_config_;
  fw::LinkBudget link_budget_;
  clock::time_point started_{};
  std::tuple<int, std::uint32_t, std::uint64_t, bool, bool> last_status_news_{-1, 0, 0, false, false};
};

}  // namespace swarm::agent
