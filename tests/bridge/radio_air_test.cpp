// Emulated XBee modules and air (swarm-bridge radio-sim): frames go in and come out of each
// module's serial port as real XBee API frames, in that module's API mode; a unicast arrives after
// the configured latency and its sender gets the Transmit Status; AT queries and bad input behave
// like a module; configurations it cannot emulate are refused, and every run is seeded. The driver
// loop (radio_air_test_support.hpp) is the one the radio-sim process runs: advance to
// next_event_ns(), take the output.
#include "radio_air_test_support.hpp"

namespace swarm::bridge::test {
namespace {

// ---- Unicast -----------------------------------------------------------------------------------

TEST(RadioAir, UnicastArrivesAfterLatencyAndSenderGetsStatus) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  const Bytes rf = {'h', 'e', 'l', 'l', 'o'};
  h.send(veh, tx_request(7, kCoordAddr, rf), 1 * kS);
  h.drain();

  const auto rx = h.frames<fw::XbeeReceivePacket>(coord);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_EQ(rx[0].frame.source64, vehicle_addr(1));
  EXPECT_EQ(rx[0].frame.source16, h.air.address16(veh));
  EXPECT_EQ(rx[0].frame.options, kReceiveAcknowledged);
  EXPECT_EQ(Bytes(rx[0].frame.rf_data, rx[0].frame.rf_data + rx[0].frame.rf_length), rf);
  const std::int64_t latency_ns = rx[0].t_ns - 1 * kS;
  EXPECT_GE(latency_ns, 130 * kMs);
  EXPECT_LE(latency_ns, 170 * kMs);

  const auto st = h.frames<fw::XbeeTransmitStatus>(veh);
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].frame.frame_id, 7);
  EXPECT_EQ(st[0].frame.delivery_status, kDeliverySuccess);
  EXPECT_EQ(st[0].frame.retry_count, 0);
  EXPECT_EQ(st[0].frame.discovery_status, kDiscoveryNone);
  EXPECT_EQ(st[0].frame.destination16, 0x0000);  // the coordinator's
  EXPECT_EQ(h.frame_count(veh), 1u);
  EXPECT_EQ(h.air.stats(veh).deliveries_ok, 1u);
  EXPECT_EQ(h.air.stats(coord).packets_received, 1u);

  // Frame id 0: delivered, no status.
  h.send(veh, tx_request(0, kCoordAddr, rf), 3 * kS);
  h.drain();
  EXPECT_EQ(h.frames<fw::XbeeReceivePacket>(coord).size(), 2u);
  EXPECT_EQ(h.frames<fw::XbeeTransmitStatus>(veh).size(), 1u);
  EXPECT_EQ(h.air.next_event_ns(), RadioAir::kNever);
}

TEST(RadioAir, IdleLatencyMeanIsTheConfiguredOneWithinJitter) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  const auto lat = coordinator_latencies_ms(h, veh, coord, 300, 300 * kMs, 40);
  ASSERT_EQ(lat.size(), 300u);
  EXPECT_NEAR(mean(lat), 150.0, 2.0);
  EXPECT_GE(*std::min_element(lat.begin(), lat.end()), 130.0 - 0.01);
  EXPECT_LE(*std::max_element(lat.begin(), lat.end()), 170.0 + 0.01);
  // The jitter really spreads them, rather than every packet taking exactly 150 ms.
  EXPECT_GT(percentile(lat, 0.9) - percentile(lat, 0.1), 20.0);
}

TEST(RadioAir, DestinationZeroIsTheCoordinatorAndCoordinatorReachesVehicles) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t v1 = h.add(vehicle_addr(1), false);
  const std::size_t v2 = h.add(vehicle_addr(2), false);
  h.send(v1, tx_request(1, kCoordinator64, {1, 2, 3}), 1 * kS);
  h.send(coord, tx_request(2, vehicle_addr(2), {4, 5}), 1 * kS);
  h.drain();
  ASSERT_EQ(h.frames<fw::XbeeReceivePacket>(coord).size(), 1u);
  const auto at_v2 = h.frames<fw::XbeeReceivePacket>(v2);
  ASSERT_EQ(at_v2.size(), 1u);
  EXPECT_EQ(at_v2[0].frame.source64, kCoordAddr);
  EXPECT_EQ(at_v2[0].frame.source16, 0x0000);
  EXPECT_TRUE(h.frames<fw::XbeeReceivePacket>(v1).empty());
  const auto st = h.frames<fw::XbeeTransmitStatus>(coord);
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].frame.destination16, h.air.address16(v2));
}

// ---- API modes ---------------------------------------------------------------------------------

TEST(RadioAir, EachPortSpeaksItsOwnApiMode) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true, kAp2);
  const std::size_t veh = h.add(vehicle_addr(1), false, kAp1);
  const Bytes reserved = {0x7E, 0x7D, 0x11, 0x13, 0x41};
  h.send(veh, tx_request(1, kCoordAddr, reserved), 1 * kS);
  h.drain();
  // AP=2 escapes every reserved byte of the payload on the coordinator's port.
  EXPECT_TRUE(contains(h.raw(coord), {0x7D, 0x5E, 0x7D, 0x5D, 0x7D, 0x31, 0x7D, 0x33, 0x41}));
  EXPECT_EQ(std::count(h.raw(coord).begin(), h.raw(coord).end(), 0x7E), 1);
  auto rx = h.frames<fw::XbeeReceivePacket>(coord);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_EQ(Bytes(rx[0].frame.rf_data, rx[0].frame.rf_data + rx[0].frame.rf_length), reserved);

  // The reply, written escaped on the AP=2 port, comes out raw on the AP=1 port.
  h.send(coord, tx_request(2, vehicle_addr(1), reserved), 2 * kS);
  h.drain();
  EXPECT_TRUE(contains(h.raw(veh), reserved));
  rx = h.frames<fw::XbeeReceivePacket>(veh);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_EQ(Bytes(rx[0].frame.rf_data, rx[0].frame.rf_data + rx[0].frame.rf_length), reserved);
  EXPECT_EQ(h.undecodable(coord), 0u);
  EXPECT_EQ(h.undecodable(veh), 0u);
  EXPECT_EQ(h.air.stats(coord).frames_bad, 0u);
  EXPECT_EQ(h.air.stats(veh).frames_bad, 0u);
}

TEST(RadioAir, PublishedFrameIsAcceptedAndReportedInAp2) {
  // Digi's example Transmit Request (AP=1) to 0013A200400A0127 "TxData0A".
  const Bytes published = {0x7E, 0x00, 0x16, 0x10, 0x01, 0x00, 0x13, 0xA2, 0x00,
                           0x40, 0x0A, 0x01, 0x27, 0xFF, 0xFE, 0x00, 0x00, 0x54,
                           0x78, 0x44, 0x61, 0x74, 0x61, 0x30, 0x41, 0x13};
  Harness h;
  const std::size_t coord = h.add(0x0013A200400A0127ull, true, kAp2);
  const std::size_t veh = h.add(vehicle_addr(1), false, kAp1);
  h.feed_raw(veh, published, 1 * kS);
  h.drain();
  const auto rx = h.frames<fw::XbeeReceivePacket>(coord);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_EQ(std::string(rx[0].frame.rf_data, rx[0].frame.rf_data + rx[0].frame.rf_length),
            "TxData0A");
}

// ---- AT commands -------------------------------------------------------------------------------

TEST(RadioAir, AtQueriesAreAnswered) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true, kAp2, "GROUND");
  const std::size_t veh = h.add(0x0013A2004052AB7Dull, false, kAp1, "MAV-1");
  auto ask = [&](std::size_t m, const char* cmd, const Bytes& param = {}) {
    const std::size_t before = h.frames<fw::XbeeAtCommandResponse>(m).size();
    h.send(m, at_command(0x33, cmd, param), h.now_ns());
    h.drain(kS);
    const auto r = h.frames<fw::XbeeAtCommandResponse>(m);
    EXPECT_EQ(r.size(), before + 1) << cmd;
    fw::XbeeAtCommandResponse last = r.back().frame;
    EXPECT_EQ(last.frame_id, 0x33);
    EXPECT_EQ(last.command[0], cmd[0]);
    EXPECT_EQ(last.command[1], cmd[1]);
    return std::pair{last.status, Bytes(last.data, last.data + last.data_length)};
  };
  EXPECT_EQ(ask(veh, "NP"), std::pair(kAtOk, Bytes{0x00, 84}));
  EXPECT_EQ(ask(veh, "SH"), std::pair(kAtOk, Bytes{0x00, 0x13, 0xA2, 0x00}));
  EXPECT_EQ(ask(veh, "SL"), std::pair(kAtOk, Bytes{0x40, 0x52, 0xAB, 0x7D}));
  EXPECT_EQ(ask(veh, "AP"), std::pair(kAtOk, Bytes{1}));
  EXPECT_EQ(ask(coord, "AP"), std::pair(kAtOk, Bytes{2}));
  EXPECT_EQ(ask(coord, "MY"), std::pair(kAtOk, Bytes{0x00, 0x00}));
  const std::uint16_t my = h.air.address16(veh);
  EXPECT_EQ(ask(veh, "MY"), std::pair(kAtOk, Bytes{static_cast<std::uint8_t>(my >> 8),
                                                   static_cast<std::uint8_t>(my & 0xFF)}));
  EXPECT_EQ(ask(veh, "NI"), std::pair(kAtOk, Bytes{'M', 'A', 'V', '-', '1'}));
  EXPECT_EQ(ask(coord, "np"), std::pair(kAtOk, Bytes{0x00, 84}));
  EXPECT_EQ(ask(veh, "XX").first, kAtInvalidCommand);
  EXPECT_EQ(ask(veh, "NP", {0x10}).first, kAtInvalidParameter);
  EXPECT_EQ(ask(veh, "AP", {0x00}).first, kAtInvalidParameter);

  // Frame id 0: no response.
  const std::size_t before = h.frame_count(veh);
  h.send(veh, at_command(0, "NP"), 10 * kS);
  h.drain(kS);
  EXPECT_EQ(h.frame_count(veh), before);
}

TEST(RadioAir, ApCommandSwitchesTheModeAfterItsResponse) {
  Harness h;
  h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false, kAp1);
  h.send(veh, at_command(1, "AP", {2}), kS);
  h.drain(kS);
  EXPECT_EQ(h.air.api_mode(veh), kAp2);
  // The response went out in AP=1 (the harness decodes this port as AP=1) ...
  const auto r = h.frames<fw::XbeeAtCommandResponse>(veh);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].frame.status, kAtOk);
  // ... and an escaped frame is now understood: frame id 0x7D must be escaped in AP=2.
  const std::uint64_t bad_before = h.air.stats(veh).frames_bad;
  h.feed_raw(veh, wire(kAp2, at_command(0x7D, "AP")), 2 * kS);
  h.drain(kS);
  EXPECT_EQ(h.air.stats(veh).frames_bad, bad_before);
  EXPECT_EQ(h.air.stats(veh).frames_in, 2u);
}

// ---- Bad input ---------------------------------------------------------------------------------

TEST(RadioAir, BadFramesAreCountedAndIgnored) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  Bytes bad_checksum = wire(kAp2, tx_request(1, kCoordAddr, {1, 2, 3}));
  bad_checksum.back() = static_cast<std::uint8_t>(bad_checksum.back() ^ 0x01);
  const Bytes garbage = {0x00, 0x42, 0xFF, 0x10};
  Bytes input = garbage;
  input.insert(input.end(), bad_checksum.begin(), bad_checksum.end());
  // A Transmit Request too short to hold its header, and a frame type a module does not take here.
  const Bytes short_request = wire(kAp2, {0x10, 0x01, 0x00});
  const Bytes receive_packet = wire(kAp2, {0x90, 0, 0, 0, 0, 0, 0, 0, 1, 0xFF, 0xFE, 0x01, 0x41});
  input.insert(input.end(), short_request.begin(), short_request.end());
  input.insert(input.end(), receive_packet.begin(), receive_packet.end());
  h.feed_raw(veh, input, kS);
  h.drain(kS);
  EXPECT_EQ(h.frame_count(veh), 0u);
  EXPECT_EQ(h.frame_count(coord), 0u);
  EXPECT_EQ(h.air.stats(veh).frames_bad, 2u);
  EXPECT_EQ(h.air.stats(veh).garbage_bytes, garbage.size());
  EXPECT_EQ(h.air.stats(veh).frames_unsupported, 1u);
  EXPECT_EQ(h.air.stats(veh).transmissions, 0u);

  // Still working.
  h.send(veh, tx_request(2, kCoordAddr, {9}), 3 * kS);
  h.send(veh, at_command(3, "NP"), 3 * kS);
  h.drain();
  EXPECT_EQ(h.frames<fw::XbeeReceivePacket>(coord).size(), 1u);
  EXPECT_EQ(h.frames<fw::XbeeTransmitStatus>(veh).size(), 1u);
  EXPECT_EQ(h.frames<fw::XbeeAtCommandResponse>(veh).size(), 1u);
  EXPECT_EQ(h.air.stats(veh).frames_in, 4u);  // short request, receive packet and the two above
}

// ---- Configuration and determinism -------------------------------------------------------------

TEST(RadioAir, ImpossibleConfigurationsAreRefused) {
  auto with = [](auto change) {
    AirConfig c;
    change(c);
    return c;
  };
  EXPECT_THROW(RadioAir(with([](AirConfig& c) { c.loss = 1.5; })), std::invalid_argument);
  EXPECT_THROW(RadioAir(with([](AirConfig& c) { c.bandwidth_bps = 0; })), std::invalid_argument);
  EXPECT_THROW(RadioAir(with([](AirConfig& c) { c.jitter_ms = -1; })), std::invalid_argument);
  EXPECT_THROW(RadioAir(with([](AirConfig& c) { c.max_rf_payload = 200; })), std::invalid_argument);
  EXPECT_THROW(RadioAir(with([](AirConfig& c) { c.tx_buffer_frames = 0; })), std::invalid_argument);
  RadioAir air;
  air.add_module(kCoordAddr, true, "GROUND");
  EXPECT_THROW(air.add_module(kCoordAddr, false, ""), std::invalid_argument);
  EXPECT_THROW(air.add_module(vehicle_addr(1), true, ""), std::invalid_argument);
  EXPECT_THROW(air.add_module(fw::kXbeeBroadcast64, false, ""), std::invalid_argument);
  EXPECT_THROW(air.add_module(0, false, ""), std::invalid_argument);
  EXPECT_THROW(air.add_module(vehicle_addr(2), false, std::string(21, 'x')), std::invalid_argument);
  EXPECT_THROW(air.feed(5, nullptr, 0, 0), std::out_of_range);
}

TEST(RadioAir, SameSeedSameRun) {
  auto run = [](std::uint64_t seed) {
    AirConfig config;
    config.loss = 0.3;
    config.route_discovery = 0.1;
    config.seed = seed;
    Harness h(config);
    const std::size_t coord = h.add(kCoordAddr, true);
    const std::size_t v1 = h.add(vehicle_addr(1), false);
    const std::size_t v2 = h.add(vehicle_addr(2), false);
    for (int i = 0; i < 200; ++i) {
      const std::int64_t t = (1 + i) * 37 * kMs;
      h.send(i % 2 ? v1 : v2, tx_request(1, kCoordAddr, stamped(t, 30)), t);
    }
    h.drain();
    return latencies_ms(h.frames<fw::XbeeReceivePacket>(coord));
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

}  // namespace
}  // namespace swarm::bridge::test
