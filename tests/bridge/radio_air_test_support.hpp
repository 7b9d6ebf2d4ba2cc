// The radio air tests' frames and harness: XBee API frames built and framed as a flight core's
// radio writes them, RF data stamped with its send time, and the radio-sim driver loop with what
// every port wrote decoded and time-stamped.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "swarm/bridge/radio_air.hpp"

namespace swarm::bridge::test {

using Bytes = std::vector<std::uint8_t>;
using fw::XbeeApiMode;

inline constexpr XbeeApiMode kAp1 = XbeeApiMode::kUnescaped;
inline constexpr XbeeApiMode kAp2 = XbeeApiMode::kEscaped;
inline constexpr std::uint64_t kCoordAddr = 0x0013A20040000001ull;
inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr std::int64_t kS = 1'000'000'000;

inline std::uint64_t vehicle_addr(std::size_t i) { return 0x0013A20041000000ull + i; }

inline Bytes tx_request(std::uint8_t frame_id, std::uint64_t destination64, const Bytes& rf,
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

inline Bytes at_command(std::uint8_t frame_id, const char* cmd, const Bytes& parameter = {}) {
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

inline Bytes wire(XbeeApiMode mode, const Bytes& frame_data) {
  std::uint8_t buf[fw::kXbeeMaxEncodedFrame];
  const std::size_t n =
      fw::xbee_encode(mode, frame_data.data(), frame_data.size(), buf, sizeof buf);
  EXPECT_NE(n, 0u);
  return Bytes(buf, buf + n);
}

// RF data that carries its own send time, so latency needs no bookkeeping.
inline Bytes stamped(std::int64_t send_ns, std::size_t length) {
  Bytes rf(length, 0x55);
  for (std::size_t i = 0; i < 8 && i < length; ++i) {
    rf[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(send_ns) >> (56 - 8 * i));
  }
  return rf;
}

inline std::int64_t stamp_of(const fw::XbeeReceivePacket& p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v = (v << 8) | p.rf_data[i];
  return static_cast<std::int64_t>(v);
}

inline bool contains(const Bytes& haystack, const Bytes& needle) {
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

inline double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

inline double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

inline std::vector<double> latencies_ms(const std::vector<Timed<fw::XbeeReceivePacket>>& packets) {
  std::vector<double> out;
  for (const auto& p : packets) {
    out.push_back(static_cast<double>(p.t_ns - stamp_of(p.frame)) / static_cast<double>(kMs));
  }
  return out;
}

// `count` unicasts of `length` stamped bytes from module `from` to the coordinator (module
// `coordinator`), one every `period_ns`, the air drained after: their latencies there [ms].
inline std::vector<double> coordinator_latencies_ms(Harness& h, std::size_t from,
                                                    std::size_t coordinator, int count,
                                                    std::int64_t period_ns, std::size_t length) {
  for (int i = 0; i < count; ++i) {
    const std::int64_t t = (1 + i) * period_ns;
    h.send(from, tx_request(1, kCoordAddr, stamped(t, length)), t);
  }
  h.drain();
  return latencies_ms(h.frames<fw::XbeeReceivePacket>(coordinator));
}

}  // namespace swarm::bridge::test
