// The emulated air under loss and load: losses and MAC retries, the shared channel's bandwidth, the
// serial line and the bounded transmit buffer shape what arrives when.
#include <cstddef>
#include <random>

#include "radio_air_test_support.hpp"

namespace swarm::bridge::test {
namespace {

// ---- Loss and retries --------------------------------------------------------------------------

TEST(RadioAir, LossIsRetriedAndOnlyFourLostAttemptsInARowFail) {
  AirConfig config;
  config.loss = 0.2;
  config.mac_retries = 3;
  config.seed = 42;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  constexpr int kSends = 40000;
  for (int i = 0; i < kSends; ++i) {
    h.send(veh, tx_request(static_cast<std::uint8_t>(1 + i % 255), kCoordAddr, {1, 2, 3, 4}),
           (1 + i) * 100 * kMs);
  }
  h.drain();

  const auto st = h.frames<fw::XbeeTransmitStatus>(veh);
  ASSERT_EQ(st.size(), static_cast<std::size_t>(kSends));
  int failed = 0, first_try = 0;
  std::uint64_t retries = 0;
  for (const auto& s : st) {
    retries += s.frame.retry_count;
    if (s.frame.delivery_status != kDeliverySuccess) {
      ++failed;
      EXPECT_EQ(s.frame.delivery_status, kDeliveryNetworkAckFailure);
      EXPECT_EQ(s.frame.retry_count, 3);
    } else if (s.frame.retry_count == 0) {
      ++first_try;
    }
  }
  // 0.2^4 = 0.0016: 64 expected, sigma 8.
  EXPECT_GE(failed, 32);
  EXPECT_LE(failed, 96);
  EXPECT_NEAR(static_cast<double>(first_try) / kSends, 0.8, 0.01);
  // Expected retries per send: 0.2 + 0.04 + 0.008 = 0.248.
  EXPECT_NEAR(static_cast<double>(retries) / kSends, 0.248, 0.01);
  const ModuleStats& s = h.air.stats(veh);
  EXPECT_EQ(s.retries, retries);
  EXPECT_EQ(s.deliveries_failed, static_cast<std::uint64_t>(failed));
  EXPECT_EQ(s.deliveries_ok, static_cast<std::uint64_t>(kSends - failed));
  EXPECT_EQ(s.transmissions, kSends + retries);
  EXPECT_EQ(h.frames<fw::XbeeReceivePacket>(coord).size(), s.deliveries_ok);
  EXPECT_EQ(s.buffer_overflows, 0u);
}

TEST(RadioAir, TotalLossFailsEveryUnicastAfterAllRetries) {
  AirConfig config;
  config.loss = 1.0;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true);
  const std::size_t veh = h.add(vehicle_addr(1), false);
  for (int i = 0; i < 20; ++i) h.send(veh, tx_request(9, kCoordAddr, {1}), (1 + i) * kS);
  // Retries can be switched off per frame.
  h.send(veh, tx_request(10, kCoordAddr, {1}, kTransmitOptionDisableRetries), 30 * kS);
  h.drain();
  const auto st = h.frames<fw::XbeeTransmitStatus>(veh);
  ASSERT_EQ(st.size(), 21u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(st[i].frame.delivery_status, kDeliveryNetworkAckFailure);
    EXPECT_EQ(st[i].frame.retry_count, 3);
    EXPECT_EQ(st[i].frame.frame_id, 9);
  }
  EXPECT_EQ(st[20].frame.delivery_status, kDeliveryNetworkAckFailure);
  EXPECT_EQ(st[20].frame.retry_count, 0);
  EXPECT_TRUE(h.frames<fw::XbeeReceivePacket>(coord).empty());
  EXPECT_EQ(h.air.stats(veh).transmissions, 20u * 4u + 1u);
  EXPECT_EQ(h.air.stats(veh).retries, 60u);
  EXPECT_EQ(h.air.stats(veh).deliveries_failed, 21u);
}

// ---- Bandwidth and queueing --------------------------------------------------------------------

struct LoadResult {
  std::vector<double> latency_ms;
  double utilisation = 0.0;
  std::uint64_t overflows = 0;
  std::size_t overflow_statuses = 0;
  std::size_t max_depth = 0;
  std::size_t received = 0;
};

// Vehicles send 40-byte packets to the coordinator at rate_hz each, phases at random, for 20 s.
LoadResult run_load(std::size_t vehicles, double rate_hz) {
  Harness h;
  const std::size_t coord = h.add(kCoordAddr, true);
  std::vector<std::size_t> veh;
  for (std::size_t i = 0; i < vehicles; ++i) veh.push_back(h.add(vehicle_addr(i + 1), false));
  struct Send {
    std::int64_t t_ns;
    std::size_t module;
  };
  std::vector<Send> sends;
  std::mt19937_64 phase_rng(7);
  const auto period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  for (std::size_t v : veh) {
    const std::int64_t phase_ns =
        static_cast<std::int64_t>(phase_rng() % static_cast<std::uint64_t>(period_ns));
    for (std::int64_t t = kS + phase_ns; t < 21 * kS; t += period_ns) sends.push_back({t, v});
  }
  std::sort(sends.begin(), sends.end(), [](const Send& a, const Send& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.module < b.module;
  });
  h.run_until(kS);  // the utilisation counts from here
  for (const Send& s : sends) {
    h.send(s.module, tx_request(1, kCoordAddr, stamped(s.t_ns, 40)), s.t_ns);
  }
  h.run_until(21 * kS);

  LoadResult r;
  r.utilisation = h.air.channel_utilisation();
  const auto rx = h.frames<fw::XbeeReceivePacket>(coord);
  r.latency_ms = latencies_ms(rx);
  r.received = rx.size();
  for (std::size_t v : veh) {
    r.overflows += h.air.stats(v).buffer_overflows;
    r.max_depth = std::max(r.max_depth, h.air.stats(v).max_queue_depth);
    for (const auto& s : h.frames<fw::XbeeTransmitStatus>(v)) {
      if (s.frame.delivery_status == kDeliveryResourceError) ++r.overflow_statuses;
    }
  }
  return r;
}

TEST(RadioAir, SharedChannelBelowCapacityKeepsLatencyNearNominal) {
  // 10 vehicles x 2 Hz x (40 + 30 overhead) bytes over 20 kbit/s: 56 % of the channel.
  const LoadResult r = run_load(10, 2.0);
  EXPECT_NEAR(r.utilisation, (40.0 + 30.0) * 8.0 * 20.0 / 20000.0, 0.02);
  EXPECT_EQ(r.overflows, 0u);
  ASSERT_GE(r.received, 395u);  // 400 sent, the last few still in flight at the end
  EXPECT_GE(mean(r.latency_ms), 150.0);
  EXPECT_LE(mean(r.latency_ms), 185.0);
  EXPECT_LE(percentile(r.latency_ms, 0.95), 260.0);
}

TEST(RadioAir, OverloadedChannelGrowsQueuesLatencyAndOverflows) {
  // 10 vehicles x 10 Hz x 70 bytes on the air: 2.8 times what 20 kbit/s carries.
  const LoadResult r = run_load(10, 10.0);
  EXPECT_GT(r.utilisation, 0.97);
  EXPECT_LE(r.utilisation, 1.0 + 1e-9);
  // The channel carries 20000 / 560 = 35.7 packets/s whatever is offered.
  EXPECT_NEAR(static_cast<double>(r.received), 20.0 * 20000.0 / 560.0, 15.0);
  EXPECT_EQ(r.max_depth, AirConfig{}.tx_buffer_frames);
  EXPECT_GT(r.overflows, 500u);
  // The last refusals may still be crossing the serial line when the run stops.
  EXPECT_NEAR(static_cast<double>(r.overflow_statuses), static_cast<double>(r.overflows), 10.0);
  // A full buffer of 10 ahead, served at a tenth of the channel: seconds, not 150 ms.
  EXPECT_GT(percentile(r.latency_ms, 0.5), 1500.0);
}

TEST(RadioAir, SerialLineLimitsABurst) {
  AirConfig config;
  config.uart_bps = 38400;
  config.bandwidth_bps = 1e9;  // only the serial lines matter here
  config.jitter_ms = 0;
  Harness h(config);
  const std::size_t coord = h.add(kCoordAddr, true, kAp1);
  const std::size_t veh = h.add(vehicle_addr(1), false, kAp1);
  Bytes burst;
  for (int i = 0; i < 5; ++i) {
    const Bytes w = wire(kAp1, tx_request(1, kCoordAddr, stamped(kS, 60)));
    burst.insert(burst.end(), w.begin(), w.end());
  }
  h.feed_raw(veh, burst, kS);
  h.drain();
  const auto lat = latencies_ms(h.frames<fw::XbeeReceivePacket>(coord));
  ASSERT_EQ(lat.size(), 5u);
  // Alone, a packet takes the configured latency, serial time included.
  EXPECT_NEAR(lat[0], 150.0, 0.1);
  // The next ones queue behind it on the vehicle's line: 78 bytes at 3840 bytes/s each.
  for (std::size_t i = 1; i < lat.size(); ++i) {
    EXPECT_NEAR(lat[i] - lat[i - 1], 78.0 / 3840.0 * 1e3, 0.01);
  }
}

}  // namespace
}  // namespace swarm::bridge::test
