// The coordinator's and the vehicle's byte stream: every byte through the API-frame decoder (both
// modes), every frame it delivers through every parser, and a parsed transmit request encoded again.
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "swarm/firmware/xbee_frame.hpp"

using namespace swarm::fw;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (XbeeApiMode mode : {XbeeApiMode::kEscaped, XbeeApiMode::kUnescaped}) {
    XbeeDecoder decoder(mode);
    for (std::size_t i = 0; i < size; ++i) {
      if (decoder.push(data[i]) != XbeePush::kFrame) continue;
      const std::uint8_t* f = decoder.frame_data();
      const std::size_t n = decoder.frame_length();
      XbeeTransmitRequest tx;
      XbeeTransmitStatus ts;
      XbeeReceivePacket rx;
      XbeeAtCommand at;
      XbeeAtCommandResponse ar;
      xbee_parse(f, n, ts);
      xbee_parse(f, n, at);
      xbee_parse(f, n, ar);
      if (xbee_parse(f, n, tx) == XbeeParseError::kOk) {
        std::uint8_t wire[kXbeeMaxEncodedFrame];
        xbee_encode(mode, tx, wire, sizeof wire);
      }
      xbee_parse(f, n, rx);
    }
  }
  return 0;
}
