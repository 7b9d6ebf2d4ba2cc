// MCU self-test of the sensor port, run under QEMU: MAVLink bytes arrive on USART1 (QEMU's
// -serial, fed from a file by the host test), the receive interrupt puts them in the ring, the
// main loop drains it through the flight core's MAVLink decoder, sleeping (WFI) while it is empty.
// A HEARTBEAT whose custom_mode is kEndMarker ends the run; the image then prints one JSON line:
// what it decoded and every counter of the decoder and the driver. tests/mcu/mcu_sensor_test.cpp
// writes the stream and judges the line.
#include <cstdint>

#include "json_line.hpp"
#include "semihosting.hpp"
#include "swarm/firmware/bytes.hpp"
#include "swarm/firmware/mavlink.hpp"
#include "usart.hpp"

namespace {

using namespace swarm;
constexpr std::uint32_t kEndMarker = 0x454E4421;  // "END!"

}  // namespace

extern "C" int app_main() {
  mcu::Usart& port = mcu::Usart::get(mcu::Usart::Port::k1);
  port.start(115200);
  asm volatile("cpsie i" ::: "memory");
  // One byte out: the port is listening (bytes that arrive before the USART is enabled are lost,
  // on the part as in QEMU), so the host test starts its stream on it.
  const std::uint8_t ready = 'R';
  port.write(&ready, 1);
  fw::MavlinkDecoder decoder;
  std::uint64_t flows = 0, quality_sum = 0, distance_sum_mm = 0, heartbeats = 0;
  for (;;) {
    std::uint8_t byte;
    for (;;) {
      // Interrupts masked between the check and the sleep, so a byte that arrives in between
      // wakes the WFI instead of waiting in the ring for the next one.
      asm volatile("cpsid i" ::: "memory");
      if (port.read(byte)) break;
      asm volatile("wfi\n cpsie i" ::: "memory");
    }
    asm volatile("cpsie i" ::: "memory");
    if (decoder.push(byte) != fw::MavlinkPush::kMessage) continue;
    const fw::MavlinkMessage& m = decoder.message();
    fw::MavlinkOpticalFlow flow;
    if (fw::mavlink_read(m, flow)) {
      ++flows;
      quality_sum += flow.quality;
      distance_sum_mm += static_cast<std::uint64_t>(flow.ground_distance * 1000.0f + 0.5f);
    } else if (m.id == fw::kMavlinkHeartbeat) {
      ++heartbeats;
      if (fw::le::u32(m.payload) == kEndMarker) break;
    }
  }
  const fw::MavlinkDecoderCounters& c = decoder.counters();
  mcu::JsonLine line;
  line.field("messages", c.messages);
  line.field("optical_flow", static_cast<std::int64_t>(flows));
  line.field("heartbeats", static_cast<std::int64_t>(heartbeats));
  line.field("quality_sum", static_cast<std::int64_t>(quality_sum));
  line.field("distance_sum_mm", static_cast<std::int64_t>(distance_sum_mm));
  line.field("bad_crc", c.bad_crc);
  line.field("bad_length", c.bad_length);
  line.field("unknown", c.unknown);
  line.field("unsupported", c.unsupported);
  line.field("skipped_bytes", c.skipped_bytes);
  line.field("ring_pauses", port.pauses());
  line.field("hardware_overruns", port.hardware_overruns());
  mcu::semihosting::write(line.finish());
  return 0;
}
