// Emulated XBee modules and air (swarm-bridge radio-sim): frames go in and come out of each
// module's serial port as real XBee API frames, in that module's API mode; a unicast arrives after
// the configured latency and its sender gets the Transmit Status; losses, MAC retries, route
// discovery, the shared channel's bandwidth and the bounded transmit buffer shape what arrives
// when; AT queries, bad input, broadcast and oversize payloads behave like a module. Every run is
// seeded, and the driver loop below is the one the radio-sim process runs: advance to
// next_event_ns(), take the output.
#include "swarm/bridge/radio_air.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace swarm::bridge {
namespace {

using Bytes = std::vector<std::uint8_t>;
using fw::XbeeApiMode;

constexpr XbeeApiMode kAp1 = XbeeApiMode::kUnescaped;
constexpr XbeeApiMode kAp2 = XbeeApiMode::kEscaped;
constexpr std::uint64_t kCoordAddr = 0x0013A20040000001ull;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

std::uint64_t vehicle_addr(std::size_t i) { return 0x0013A20041000000ull + i; }

Bytes tx_request(std::uint8_t frame_id, std::uint64_t destination64, const Bytes& rf,
                 std::uint8_t options = 0) {
  fw::XbeeTransmitRequest r;
  r.frame_id = frame_id;
  r.destination64 = destination64;
  r.options = options;
  std::copy(rf.begin(), rf.end(), r.rf_data);
  r.rf_length = rf.size();
  std::uint8_t buf[fw::kXbeeMaxFrameData];
  const std::size_t n = fw::xbee_build(r, buf, sizeof buf);
  EXPECT_NE(n, 0u);
  return Bytes(buf, buf + n);
}

Bytes at_command(std::uint8_t frame_id, const char* cmd, const Bytes& parameter = {}) {
  fw::XbeeAtCommand c;
  c.frame_id = frame_id;
  c.command[0] = static_cast<std::uint8_t>(cmd[0]);
  c.command[1] = static_cast<std::uint8_t>(cmd[1]);
  std::copy(parameter.begin(), parameter.end(), c.parameter);
  c.parameter_length = parameter.size();
  std::uint8_t buf[fw::kXbeeMaxFrameData];
  const std::size_t n = fw::xbee_build(c, buf, sizeof buf);
  return Bytes(buf, buf + n);
}

Bytes wire(XbeeApiMode mode, const Bytes& frame_data) {
  std::uint8_t buf[fw::kXbeeMaxEncodedFrame];
  const std::size_t n =
      fw::xbee_encode(mode, frame_data.data(), frame_data.size(), buf, sizeof buf);
  EXPECT_NE(n, 0u);
  return Bytes(buf, buf + n);
}

// RF data that carries its own send time, so latency needs no bookkeeping.
Bytes stamped(std::int64_t send_ns, std::size_t length) {
  Bytes rf(length, 0x55);
  for (std::size_t i = 0; i < 8 && i < length; ++i) {
    rf[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(send_ns) >> (56 - 8 * i));
  }
  return rf;
}

std::int64_t stamp_of(const fw::XbeeReceivePacket& p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v = (v << 8) | p.rf_data[i];
  return static_cast<std::int64_t>(v);
}

bool contains(const Bytes& haystack, const Bytes& needle) {
  return std::search(haystack.begin(), haystack.end(), needle.begin(), needle.end()) !=
         haystack.end();
}

template <typename T>
struct Timed {
  std::int64_t t_ns;
  T frame;
};

// The radio-sim driver loop, with what every port wrote decoded and time-stamped on the way.
class Harness {
 public:
  explicit Harness(const AirConfig& config = {}) : air(config) {}

  std::size_t add(std::uint64_t address64, bool coordinator, XbeeApiMode mode = kAp2,
                  const std::string& ni = "") {
    const std::size_t i = air.add_module(address64, coordinator, ni, mode);
    decoders_.emplace_back(mode);
    frames_.emplace_back();
    raw_.emplace_back();
    return i;
  }

  void send(std::size_t module, const Bytes& frame_data, std::int64_t at_ns) {
    feed_raw(module, wire(air.api_mode(module), frame_data), at_ns);
  }

  void feed_raw(std::size_t module, const Bytes& bytes, std::int64_t at_ns) {
    run_until(at_ns);
    air.feed(module, bytes.data(), bytes.size(), at_ns);
    collect();
  }

  void run_until(std::int64_t until_ns) {
    for (;;) {
      const std::int64_t next_ns = air.next_event_ns();
      if (next_ns > until_ns) break;
      air.advance(next_ns);
      now_ns_ = std::max(now_ns_, next_ns);
      collect();
    }
    air.advance(until_ns);
    now_ns_ = std::max(now_ns_, until_ns);
    collect();
  }

  // Lets the air settle: everything in flight arrives.
  void drain(std::int64_t after_ns = 10 * kS) { run_until(now_ns_ + after_ns); }

  template <typename T>
  std::vector<Timed<T>> frames(std::size_t module) const {
    std::vector<Timed<T>> out;
    for (const Timed<Bytes>& f : frames_[module]) {
      T parsed;
      if (fw::xbee_parse(f.frame.data(), f.frame.size(), parsed) == fw::XbeeParseError::kOk) {
        out.push_back({f.t_ns, parsed});
      }
    }
    return out;
  }
  std::size_t frame_count(std::size_t module) const { return frames_[module].size(); }
  const Bytes& raw(std::size_t module) const { return raw_[module]; }
  std::int64_t now_ns() const { return now_ns_; }
  // Output a test's own decoder could not read; any is a bug in the module's encoding.
  std::uint32_t undecodable(std::size_t module) const {
    const fw::XbeeDecoderCounters& c = decoders_[module].counters();
    return c.garbage_bytes + c.bad_checksum + c.oversize + c.empty + c.truncated + c.bad_escape;
  }

  RadioAir air;

 private:
  void collect() {
    for (std::size_t m = 0; m < air.module_count(); ++m) {
      const Bytes out = air.take_output(m);
      raw_[m].insert(raw_[m].end(), out.begin(), out.end());
      for (std::uint8_t b : out) {
        if (decoders_[m].push(b) == fw::XbeePush::kFrame) {
          const std::uint8_t* d = decoders_[m].frame_data();
          frames_[m].push_back({now_ns_, Bytes(d, d + decoders_[m].frame_length())});
        }
      }
    }
  }

  std::vector<fw::XbeeDecoder> decoders_;
  std::vector<std::vector<Timed<Bytes>>> frames_;
  std::vector<Bytes> raw_;
  std::int64_t now_ns_ = 0;
};

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

std::vector<double> latencies_ms(const std::vector<Timed<fw::XbeeReceivePacket>>& packets) {
  std::vector<double> out;
  for (const auto& p : packets) {
    out.push_back(static_cast<double>(p.t_ns - stamp_of(p.frame)) / static_cast<double>(kMs));
  }
  return out;
}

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
  for (int i = 0; i < 300; ++i) {
    const std::int64_t t = (1 + i) * 300 * kMs;
    h.send(veh, tx_request(1, kCoordAddr, stamped(t, 40)), t);
  }
  h.drain();
  const auto lat = latencies_ms(h.frames<fw::XbeeReceivePacket>(coord));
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
  for (int i = 0; i < 50; ++i) {
    const std::int64_t t = (1 + i) * 2 * kS;
    h.send(veh, tx_request(1, kCoordAddr, stamped(t, 10)), t);
  }
  h.drain();
  const auto lat = latencies_ms(h.frames<fw::XbeeReceivePacket>(coord));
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
  for (int i = 0; i < kSends; ++i) {
    const std::int64_t t = (1 + i) * 2 * kS;
    h.send(veh, tx_request(1, kCoordAddr, stamped(t, 10)), t);
  }
  h.drain();
  const auto lat = latencies_ms(h.frames<fw::XbeeReceivePacket>(coord));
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
}  // namespace swarm::bridge
