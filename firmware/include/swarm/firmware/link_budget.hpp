// What a radio vehicle may send (firmware/radio_packets.hpp over XBee): the link is shared by the
// whole swarm, so each vehicle keeps to a budget of bytes written to its module, framing included.
// Acknowledgements go out regardless (a lost answer costs the bridge a resend, and a command
// waiting behind telemetry is latency), and what they cost comes out of the others' share; the
// status (a heartbeat, and news) goes before telemetry; telemetry takes only what leaves room for
// the next status, up to its own rate.
//
// A token bucket of bytes, refilled at budget_bps / 8 and capped at kBurstBytes. Time is an
// argument (milliseconds of any monotonic clock, wrapping like radio_reliability's).
#pragma once

#include <cstdint>

#include "swarm/firmware/types.hpp"

namespace swarm::fw {

// XBee API framing of a Transmit Request around its RF data: delimiter, length, frame header,
// checksum (AP=2 escapes come on top, rarely).
inline constexpr std::uint32_t kTransmitFramingBytes = 18;

struct LinkBudgetConfig {
  Real budget_bps = 1000;
  Real telemetry_max_hz = 5;
  Real status_interval_s = 5;
};

enum class LinkTraffic : std::uint8_t { kAck, kStatus, kTelemetry };

class LinkBudget {
 public:
  // What the bucket may save up: a status and a telemetry packet, framed.
  static constexpr Real kBurstBytes = 160;
  // Telemetry leaves this much, so that the status always fits when it is due.
  static constexpr Real kStatusReserveBytes = 110;

  void init(const LinkBudgetConfig* config, std::uint32_t now_ms);
  // Whether a packet of rf_bytes of that kind goes out now; if so it is paid for. Acks always go.
  // A status goes early when it carries news; telemetry keeps to telemetry_max_hz.
  bool admit(LinkTraffic kind, std::uint32_t rf_bytes, std::uint32_t now_ms, bool news = false);
  // Whether a packet of that kind is due now (its rate allows it), before it is built: a vehicle
  // asks each control step and builds only what may go. admit() still decides on the bytes.
  bool due(LinkTraffic kind, std::uint32_t now_ms, bool news = false) const;

  Real tokens_bytes() const { return tokens_; }
  std::uint32_t skipped_telemetry() const { return skipped_telemetry_; }

 private:
  void refill(std::uint32_t now_ms);
  const LinkBudgetConfig* config_ = nullptr;
  Real tokens_ = 0;
  std::uint32_t at_ms_ = 0;
  std::uint32_t next_telemetry_ms_ = 0;
  std::uint32_t next_status_ms_ = 0;
  bool status_sent_ = false;
  std::uint32_t skipped_telemetry_ = 0;
};

}  // namespace swarm::fw
