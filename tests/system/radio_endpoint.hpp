// The host side of an XBee module on one of the radio emulator's ptys, as a test plays the bridge
// or a vehicle itself: RF data goes out in Transmit Requests and comes in from Receive Packets, and
// reliable packets are signed and checked with a vehicle's key as the real ends do.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "swarm/firmware/radio_packets.hpp"
#include "swarm/firmware/xbee_frame.hpp"
#include "swarm/idl/serial_port.hpp"

namespace swarm::test {

class RadioEndpoint {
 public:
  explicit RadioEndpoint(const std::string& device) : port_(device, 115200) {}

  void send(std::uint64_t destination64, const std::vector<std::uint8_t>& rf) {
    fw::XbeeTransmitRequest tx;
    tx.frame_id = 1;
    tx.destination64 = destination64;
    tx.destination16 = fw::kXbeeUnknown16;
    std::memcpy(tx.rf_data, rf.data(), rf.size());
    tx.rf_length = rf.size();
    std::uint8_t wire[fw::kXbeeMaxEncodedFrame];
    const std::size_t w = fw::xbee_encode(fw::XbeeApiMode::kEscaped, tx, wire, sizeof wire);
    ASSERT_GT(w, 0u);
    port_.write(wire, w);
  }

  // The next Receive Packet within timeout_ms that `accept` takes; the others are dropped.
  std::optional<fw::XbeeReceivePacket> receive(int timeout_ms,
                                               const std::function<bool(const fw::XbeeReceivePacket&)>& accept) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      while (at_ < length_) {
        if (decoder_.push(buf_[at_++]) != fw::XbeePush::kFrame) continue;
        fw::XbeeReceivePacket rx;
        if (fw::xbee_parse(decoder_.frame_data(), decoder_.frame_length(), rx) != fw::XbeeParseError::kOk) continue;
        if (accept(rx)) return rx;
      }
      port_.wait_readable(10);
      length_ = port_.read(buf_, sizeof buf_);
      at_ = 0;
    }
    return std::nullopt;
  }

 private:
  idl::SerialPort port_;
  fw::XbeeDecoder decoder_{fw::XbeeApiMode::kEscaped};
  std::uint8_t buf_[256] = {};
  std::size_t length_ = 0, at_ = 0;  // bytes read and not yet decoded (a frame may end mid-read)
};

// A reliable packet (command, chunk or ack) with its tag: what the bridge or the vehicle sends.
inline std::vector<std::uint8_t> signed_packet(fw::RadioPacketType type, const fw::ReliableFields& link,
                                               const std::uint8_t* body, std::size_t body_length,
                                               const fw::MacKey& key, fw::MacDomain domain) {
  std::vector<std::uint8_t> p(fw::kMaxRfPayloadBytes);
  const std::size_t n = fw::encode_reliable(type, link, body, body_length, p.data(), p.size());
  EXPECT_GT(n, 0u);
  p.resize(n);
  const fw::MacSpan span = fw::mac_span(p.data(), n);
  fw::write_tag(p.data(), n, fw::compute_tag(key, domain, link.vehicle_id, link.session, link.sequence, span.data,
                                             span.length));
  return p;
}

}  // namespace swarm::test
