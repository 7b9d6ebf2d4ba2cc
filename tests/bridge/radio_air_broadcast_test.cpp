// The emulated air beyond one known unicast: broadcast (and its loss, per receiver), route
// discovery, unknown destinations and oversize payloads, as a module handles them.
#include "radio_air_test_support.hpp"

namespace swarm::bridge::test {
namespace {

// ---- Broadcast ---------------------------------------------------------------------------------

TEST(RadioAir, BroadcastReachesEveryOtherModule) {
  Harness h;
  std::vector<std::size_t> all = {h.add(kCoordAddr, true)};
  for (std::size_t i = 1; i <= 4; ++i) {
    all.push_back(h.add(vehicle_addr(i), false, i % 2 ? kAp1 : kAp2));
  }
  const std::size_t sender = all[2];
  h.send(sender, tx_request(5, fw::kXbeeBroadcast64, {'a', 'l', 'l'}), kS);
  h.drain();
  for (std::size_t m : all) {
    const auto rx = h.frames<fw::XbeeReceivePacket>(m);
    if (m == sender) {
      EXPECT_TRUE(rx.empty());
      continue;
    }
    ASSERT_EQ(rx.size(), 1u) << m;
    EXPECT_EQ(rx[0].frame.source64, vehicle_addr(2));
    EXPECT_EQ(rx[0].frame.options, kReceiveBroadcast);
    EXPECT_GE(rx[0].t_ns - kS, 130 * kMs);
    EXPECT_LE(rx[0].t_ns - kS, 170 * kMs);
  }
  const auto st = h.frames<fw::XbeeTransmitStatus>(sender);
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].frame.delivery_status, kDeliverySuccess);
  EXPECT_EQ(st[0].frame.retry_count, 0);
  EXPECT_EQ(h.air.stats(sender).transmissions, 1u);  // once on the air for all receivers
}

TEST(RadioAir, BroadcastLossIsPerReceiverAndNeverReported) {
  AirConfig config;
  config.loss = 0.3;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t v1 = h.add(vehicle_addr(1), false);
  const std::size_t v2 = h.add(vehicle_addr(2), false);
  constexpr int kSends = 2000;
  for (int i = 0; i < kSends; ++i) {
    h.send(coord, tx_request(1, fw::kXbeeBroadcast64, {1}), (1 + i) * 100 * kMs);
  }
  h.drain();
  const auto st = h.frames<fw::XbeeTransmitStatus>(coord);
  ASSERT_EQ(st.size(), static_cast<std::size_t>(kSends));
  EXPECT_TRUE(std::all_of(st.begin(), st.end(), [](const auto& s) {
    return s.frame.delivery_status == kDeliverySuccess && s.frame.retry_count == 0;
  }));
  for (std::size_t v : {v1, v2}) {
    const std::size_t got = h.frames<fw::XbeeReceivePacket>(v).size();
    EXPECT_NEAR(static_cast<double>(got) / kSends, 0.7, 0.04);
    EXPECT_EQ(got + h.air.stats(v).broadcasts_missed, static_cast<std::size_t>(kSends));
  }
  // Independent: the two receivers do not miss the same copies.
  EXPECT_NE(h.air.stats(v1).broadcasts_missed, h.air.stats(v2).broadcasts_missed);
}

// ---- Route discovery, unknown destinations, oversize -------------------------------------------

TEST(RadioAir, RouteDiscoveryAddsASpike) {
  AirConfig config;
  config.route_discovery = 1.0;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  const auto lat = coordinator_latencies_ms(h, veh, coord, 50, 2 * kS, 10);
  ASSERT_EQ(lat.size(), 50u);
  for (double l : lat) {
    EXPECT_GE(l, 150.0 - 20.0 + 500.0 - 0.01);
    EXPECT_LE(l, 150.0 + 20.0 + 800.0 + 0.01);
  }
  EXPECT_GT(percentile(lat, 0.9) - percentile(lat, 0.1), 150.0);  // spread over 500-800 ms
  for (const auto& s : h.frames<fw::XbeeTransmitStatus>(veh)) {
    EXPECT_EQ(s.frame.delivery_status, kDeliverySuccess);
    EXPECT_EQ(s.frame.discovery_status, kDiscoveryRoute);
  }
}

TEST(RadioAir, RouteDiscoveryProbabilityIsPerTransmission) {
  AirConfig config;
  config.route_discovery = 0.25;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  constexpr int kSends = 800;
  const auto lat = coordinator_latencies_ms(h, veh, coord, kSends, 2 * kS, 10);
  ASSERT_EQ(lat.size(), static_cast<std::size_t>(kSends));
  const auto spikes = std::count_if(lat.begin(), lat.end(), [](double l) { return l > 600.0; });
  const auto normal = std::count_if(lat.begin(), lat.end(), [](double l) { return l <= 170.01; });
  EXPECT_NEAR(static_cast<double>(spikes) / kSends, 0.25, 0.05);
  EXPECT_EQ(spikes + normal, kSends);
}

TEST(RadioAir, UnknownDestinationFailsWithAddressNotFound) {
  Harness h;
  h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  h.send(veh, tx_request(4, 0x0013A200DEADBEEFull, {1, 2}), kS);
  h.send(veh, tx_request(5, vehicle_addr(1), {1, 2}), kS);  // itself: not over the air
  h.drain();
  const auto st = h.frames<fw::XbeeTransmitStatus>(veh);
  ASSERT_EQ(st.size(), 2u);
  for (const auto& s : st) {
    EXPECT_EQ(s.frame.delivery_status, kDeliveryAddressNotFound);
    EXPECT_EQ(s.frame.discovery_status, kDiscoveryAddress);
    EXPECT_GE(s.t_ns - kS, 800 * kMs);
    EXPECT_LE(s.t_ns - kS, 900 * kMs);
  }
  EXPECT_EQ(h.air.stats(veh).deliveries_failed, 2u);
}

TEST(RadioAir, OversizeRfDataIsRefusedWithoutSending) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  h.send(veh, tx_request(1, kCoordAddr, Bytes(85, 0xAA)), kS);
  h.send(veh, tx_request(2, kCoordAddr, Bytes(84, 0xAA)), kS);
  h.send(veh, tx_request(3, fw::kXbeeBroadcast64, Bytes(93, 0xAA)), kS);
  h.send(veh, tx_request(4, fw::kXbeeBroadcast64, Bytes(92, 0xAA)), kS);
  h.drain();
  const auto st = h.frames<fw::XbeeTransmitStatus>(veh);
  ASSERT_EQ(st.size(), 4u);
  auto status_of = [&](std::uint8_t id) {
    for (const auto& s : st) {
      if (s.frame.frame_id == id) return s.frame.delivery_status;
    }
    return std::uint8_t{0xFF};
  };
  EXPECT_EQ(status_of(1), kDeliveryPayloadTooLarge);
  EXPECT_EQ(status_of(2), kDeliverySuccess);
  EXPECT_EQ(status_of(3), kDeliveryPayloadTooLarge);
  EXPECT_EQ(status_of(4), kDeliverySuccess);
  const auto rx = h.frames<fw::XbeeReceivePacket>(coord);
  ASSERT_EQ(rx.size(), 2u);
  EXPECT_EQ(rx[0].frame.rf_length + rx[1].frame.rf_length, 84u + 92u);
  EXPECT_EQ(h.air.stats(veh).oversize, 2u);
  EXPECT_EQ(h.air.stats(veh).transmissions, 2u);
}

}  // namespace
}  // namespace swarm::bridge::test
