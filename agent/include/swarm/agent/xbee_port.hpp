// An XBee module on a serial device, as a radio vehicle's board sees it: API frames in (the RF
// data of each Receive Packet is handed on), Transmit Requests out to the coordinator. The device
// going away is logged and it is reopened, every half second, until it is back.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "swarm/firmware/xbee_frame.hpp"
#include "swarm/serial/serial_port.hpp"

namespace swarm::agent {

struct XbeePortCounters {
  std::uint64_t frames_good = 0;
  std::uint64_t frames_bad = 0;  // checksum, length, escape errors of the decoder
  std::uint64_t bytes_sent = 0;
  std::uint64_t reconnects = 0;
};

class XbeePort {
 public:
  // Throws serial::SerialError for a device that is not there at all: a typo should stop the vehicle
  // from starting.
  XbeePort(std::string device, int baud, fw::XbeeApiMode mode, std::uint16_t vehicle_id);

  // Every Receive Packet read since the last call, its RF data to `rf`.
  void poll(const std::function<void(const std::uint8_t* rf, std::size_t length)>& rf);
  void transmit(const std::uint8_t* rf, std::size_t length);

  XbeePortCounters counters() const;

 private:
  bool open();

  std::string device_;
  int baud_;
  fw::XbeeApiMode mode_;
  std::uint16_t vehicle_id_;  // for the log
  std::unique_ptr<serial::SerialPort> port_;
  std::chrono::steady_clock::time_point next_open_{};
  fw::XbeeDecoder decoder_;
  XbeePortCounters counters_;  // bytes and reconnects: the frames are the decoder's
};

}  // namespace swarm::agent
