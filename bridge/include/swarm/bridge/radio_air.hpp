// Emulated XBee ZigBee modules and the air between them, for `swarm-bridge radio-sim`: the pure
// logic, no I/O, no threads, no clock.
// The timing model, refusals and AT commands: bridge/docs/radio-air.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "swarm/firmware/xbee_frame.hpp"

namespace swarm::bridge {

// Delivery status values of the Transmit Status (0x8B) as Digi's ZigBee manual numbers them.
inline constexpr std::uint8_t kDeliverySuccess = 0x00;
inline constexpr std::uint8_t kDeliveryNetworkAckFailure = 0x21;  // every attempt was lost
inline constexpr std::uint8_t kDeliveryAddressNotFound = 0x24;    // no module has that address
inline constexpr std::uint8_t kDeliveryResourceError = 0x32;      // the transmit buffer was full
inline constexpr std::uint8_t kDeliveryPayloadTooLarge = 0x74;    // RF data above NP, not sent
// Discovery status values.
inline constexpr std::uint8_t kDiscoveryNone = 0x00;
inline constexpr std::uint8_t kDiscoveryAddress = 0x01;
inline constexpr std::uint8_t kDiscoveryRoute = 0x02;
// Receive options of the Receive Packet (0x90).
inline constexpr std::uint8_t kReceiveAcknowledged = 0x01;
inline constexpr std::uint8_t kReceiveBroadcast = 0x02;
// Transmit Request option bit 0: no retries and no route repair for this frame.
inline constexpr std::uint8_t kTransmitOptionDisableRetries = 0x01;
// AT Command Response status values.
inline constexpr std::uint8_t kAtOk = 0x00;
inline constexpr std::uint8_t kAtInvalidCommand = 0x02;
inline constexpr std::uint8_t kAtInvalidParameter = 0x03;

// ZigBee's 64-bit destination 0 always means the coordinator, whatever its own address is.
inline constexpr std::uint64_t kCoordinator64 = 0;
inline constexpr std::size_t kMaxNodeIdentifierChars = 20;  // NI, as on a real module

struct AirConfig {
  double bandwidth_bps = 20000.0;   // effective shared channel rate, see the timing model
  std::size_t overhead_bytes = 30;  // per packet on the air, on top of the RF data
  double latency_ms = 150.0;        // mean one-way delay at an idle channel, serial to serial
  double jitter_ms = 20.0;          // half-width of the uniform jitter on that delay
  double loss = 0.0;         // probability one over-the-air attempt (or broadcast copy) is lost
  unsigned mac_retries = 3;  // ZigBee: 3 MAC retries per hop
  // IEEE 802.15.4 at 2.4 GHz: macAckWaitDuration 54 symbols = 864 us; backoff up to
  // (2^5 - 1) * 320 us on the last retry, uniform from 0 up to this bound here.
  double mac_ack_wait_ms = 0.864;
  double mac_backoff_max_ms = 2.24;
  double route_discovery = 0.0;  // probability a unicast needs a route discovery first
  double route_discovery_min_ms = 500.0;
  double route_discovery_max_ms = 800.0;
  // An unknown 64-bit destination costs one discovery broadcast on the air (overhead bytes only)
  // and then this long before the module gives up with 0x24.
  double address_discovery_timeout_ms = 800.0;
  std::uint64_t seed = 1;
  std::size_t max_rf_payload = 84;            // unicast, what NP reports (no encryption)
  std::size_t max_broadcast_rf_payload = 92;  // broadcast
  std::size_t tx_buffer_frames = 10;          // per module, the frame on the air included
  double uart_bps = 115200.0;                 // 0: ideal serial line
};

struct ModuleStats {
  std::uint64_t frames_in = 0;  // good API frames read from the serial port
  // Frames the module ignored: bad checksum, bad length, bad escape, cut short by a new frame, or
  // a known frame type whose fields do not parse.
  std::uint64_t frames_bad = 0;
  std::uint64_t garbage_bytes = 0;       // bytes outside any frame
  std::uint64_t frames_unsupported = 0;  // good frames of a type the module does not handle
  std::uint64_t transmit_requests = 0;
  std::uint64_t transmissions = 0;  // over-the-air attempts, retries and discovery included
  std::uint64_t bytes_on_air = 0;   // of those attempts, overhead included
  std::uint64_t deliveries_ok = 0;
  std::uint64_t deliveries_failed = 0;  // every failure status, whether or not it was reported
  std::uint64_t retries = 0;
  std::uint64_t buffer_overflows = 0;   // refused with 0x32
  std::uint64_t oversize = 0;           // refused with 0x74
  std::size_t max_queue_depth = 0;      // of the transmit buffer
  std::uint64_t packets_received = 0;   // Receive Packets emitted
  std::uint64_t broadcasts_missed = 0;  // broadcast copies lost on the way to this module
};

struct AirStats {
  std::int64_t busy_ns = 0;  // channel occupied, completed transmissions only
  std::uint64_t transmissions = 0;
};

class RadioAir {
 public:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

  // Throws std::invalid_argument for a configuration no real link could have.
  explicit RadioAir(const AirConfig& config = {});

  // Returns the module's index. Throws std::invalid_argument for a reserved or duplicate address,
  // a second coordinator or a node identifier longer than 20 characters.
  std::size_t add_module(std::uint64_t address64, bool is_coordinator,
                         const std::string& node_identifier,
                         fw::XbeeApiMode api_mode = fw::kDefaultApiMode);

  // Bytes the module's user wrote to its serial port at now_ns. Runs the air until now_ns first.
  // Time never goes back: an earlier now_ns is taken as the latest one seen.
  void feed(std::size_t module, const std::uint8_t* bytes, std::size_t count, std::int64_t now_ns);
  void advance(std::int64_t now_ns);
  // Wire bytes (in the module's API mode) the module has finished writing to its serial port by the
  // latest time seen; each call returns them once.
  std::vector<std::uint8_t> take_output(std::size_t module);
  // When something next happens: a frame arriving, a transmission starting or ending, output ready.
  // At or before the latest time seen when output is waiting to be taken; kNever when idle.
  std::int64_t next_event_ns() const;

  std::size_t module_count() const { return modules_.size(); }
  std::uint64_t address64(std::size_t module) const { return modules_.at(module).address64; }
  std::uint16_t address16(std::size_t module) const { return modules_.at(module).address16; }
  fw::XbeeApiMode api_mode(std::size_t module) const { return modules_.at(module).api_mode; }
  const ModuleStats& stats(std::size_t module) const { return modules_.at(module).stats; }
  std::size_t queue_depth(std::size_t module) const { return modules_.at(module).tx.size(); }
  const AirStats& air_stats() const { return air_stats_; }
  // Busy time over the time since the first feed() or advance(); 0 before any time has passed.
  double channel_utilisation() const;
  const AirConfig& config() const { return config_; }

 private:
  enum class TxKind : std::uint8_t { kUnicast, kBroadcast, kUnknown };

  struct TxJob {
    std::uint8_t frame_id = 0;
    std::uint16_t destination16 = fw::kXbeeUnknown16;
    std::vector<std::uint8_t> rf_data;
    std::size_t request_wire_bytes = 0;  // the Transmit Request as it crossed the serial line
    TxKind kind = TxKind::kUnicast;
    std::size_t target = 0;  // unicast only
    unsigned max_attempts = 1;
    unsigned attempts = 0;
    bool last_attempt_lost = false;
    std::uint8_t discovery_status = kDiscoveryNone;
    std::int64_t accepted_ns = 0;
    std::int64_t ready_ns = 0;    // when the next attempt may take the channel
    std::int64_t airtime_ns = 0;  // of the attempt on the air
    std::uint64_t order = 0;      // FIFO tie-break between modules ready at the same time
    bool on_air = false;
  };

  struct PendingOutput {
    std::int64_t done_ns = 0;  // last byte has crossed the serial line
    std::vector<std::uint8_t> wire;
  };

  struct Module {
    std::uint64_t address64 = 0;
    std::uint16_t address16 = 0;
    bool is_coordinator = false;
    std::string node_identifier;
    fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
    fw::XbeeDecoder decoder;
    // Counts of decoders replaced by an AP change, so the statistics keep the whole history.
    std::uint64_t earlier_bad = 0;
    std::uint64_t earlier_garbage = 0;
    std::uint64_t malformed = 0;  // decoded fine, fields did not parse
    std::int64_t uart_in_free_ns = 0;
    std::int64_t uart_out_free_ns = 0;
    std::deque<TxJob> tx;
    std::deque<PendingOutput> output;
    ModuleStats stats;
  };

  enum class EventKind : std::uint8_t { kFrameIn, kAirEnd, kEmit };

  struct Event {
    EventKind kind = EventKind::kFrameIn;
    std::size_t module = 0;
    std::vector<std::uint8_t> frame_data;  // kFrameIn, kEmit
  };

  using EventKey = std::pair<std::int64_t, std::uint64_t>;  // time, insertion order

  void run_until(std::int64_t until_ns);
  // The module whose head frame takes the channel next and when; time kNever when none is waiting.
  std::pair<std::int64_t, std::size_t> next_channel_start() const;
  void schedule(std::int64_t at_ns, EventKind kind, std::size_t module,
                std::vector<std::uint8_t> frame_data = {});
  void handle(std::int64_t now_ns, Event& event);
  void handle_frame_in(std::int64_t now_ns, std::size_t module,
                       const std::vector<std::uint8_t>& frame_data);
  void handle_transmit_request(std::int64_t now_ns, std::size_t module,
                               const fw::XbeeTransmitRequest& request,
                               std::size_t request_wire_bytes);
  void handle_at_command(std::int64_t now_ns, std::size_t module, const fw::XbeeAtCommand& command);
  void start_attempt(std::int64_t now_ns, std::size_t module);
  void end_attempt(std::int64_t now_ns, std::size_t module);
  void prepare_head(std::int64_t now_ns, std::size_t module);
  void finish_head(std::int64_t now_ns, std::size_t module);
  // Delay after the air so that an idle channel gives latency_ms serial to serial, jitter included,
  // for a Receive Packet of receive_wire_bytes on the receiver's port.
  std::int64_t post_air_delay_ns(const TxJob& job, std::size_t receive_wire_bytes);
  std::vector<std::uint8_t> receive_packet_frame(std::size_t sender, std::uint8_t options,
                                                 const std::vector<std::uint8_t>& rf_data) const;
  std::size_t receive_wire_bytes(const TxJob& job, std::size_t sender, std::size_t receiver) const;
  void send_status(std::int64_t at_ns, std::size_t module, std::uint8_t frame_id,
                   std::uint16_t destination16, unsigned retries, std::uint8_t delivery,
                   std::uint8_t discovery);
  // Schedules the Receive Packet on the receiver's port and returns when it is emitted.
  std::int64_t deliver(std::int64_t now_ns, std::size_t receiver, std::size_t sender,
                       std::uint8_t options, const TxJob& job);
  void emit_now(std::int64_t now_ns, std::size_t module,
                const std::vector<std::uint8_t>& frame_data);
  void refresh_decoder_stats(Module& module);

  std::int64_t uart_ns(std::size_t bytes) const;
  std::int64_t airtime_ns(std::size_t rf_bytes) const;
  double uniform01();
  bool chance(double probability);
  std::int64_t uniform_ns(double min_ms, double max_ms);

  AirConfig config_;
  std::mt19937_64 rng_;
  std::vector<Module> modules_;
  std::map<EventKey, Event> events_;
  std::uint64_t next_order_ = 0;
  std::int64_t now_ns_ = 0;
  std::int64_t first_ns_ = 0;
  bool started_ = false;
  std::int64_t channel_free_ns_ = 0;
  AirStats air_stats_;
};

}  // namespace swarm::bridge
