// radio_reliability end to end: the bridge's RetryQueue and the vehicle's CommandGate over a
// simulated lossy, reordering link with a fixed seed, with an attacker replaying and forging.
#include "radio_reliability_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

namespace swarm::fw {
namespace {

using namespace reliability_test;

struct Frame {
  std::uint32_t arrive_ms = 0;
  std::uint32_t session = 0;
  std::uint32_t sequence = 0;
  std::uint8_t payload[kMaxCommandPayloadBytes] = {};
  std::size_t length = 0;
  MacTag tag;
  bool injected = false;  // sent by the attacker, not the bridge
};

// Deterministic content per sequence, so the vehicle can check what it executes.
std::size_t fill_payload(std::uint32_t sequence, std::uint8_t* out) {
  const std::size_t length = sequence % (kMaxCommandPayloadBytes + 1);
  for (std::size_t i = 0; i < length; ++i) out[i] = static_cast<std::uint8_t>(sequence * 31 + i);
  return length;
}

// Loss, delay and reordering from one seeded mt19937 (its output sequence is fixed by the
// standard, unlike the distributions, so the run is the same everywhere).
class Link {
 public:
  explicit Link(std::uint32_t seed) : rng_(seed) {}
  bool lost() { return next() % 100 < kLossPercent; }
  // 150 ms nominal plus up to 100 ms of jitter, which reorders frames sent close together.
  std::uint32_t delay_ms() { return 150 + next() % 100; }
  std::uint32_t pick(std::uint32_t n) { return next() % n; }

 private:
  // mt19937 yields 32-bit values in a possibly wider result_type.
  std::uint32_t next() { return static_cast<std::uint32_t>(rng_()); }

  static constexpr std::uint32_t kLossPercent = 20;
  std::mt19937 rng_;
};

// Moves frames that have arrived by now_ms out of `in_flight` into `arrived`, in arrival order
// (ties in send order).
void take_arrived(std::vector<Frame>& in_flight, std::uint32_t now_ms,
                  std::vector<Frame>& arrived) {
  arrived.clear();
  std::vector<Frame> keep;
  for (const Frame& f : in_flight) (f.arrive_ms <= now_ms ? arrived : keep).push_back(f);
  in_flight.swap(keep);
  for (std::size_t i = 1; i < arrived.size(); ++i) {
    for (std::size_t j = i; j > 0 && arrived[j].arrive_ms < arrived[j - 1].arrive_ms; --j) {
      std::swap(arrived[j], arrived[j - 1]);
    }
  }
}

TEST(RadioLink, ThousandCommandsOverALossyLinkRunExactlyOnceAndAreAllAcked) {
  constexpr int kCommands = 1000;
  constexpr std::uint32_t kTickMs = 5;
  constexpr std::uint32_t kGiveUpMs = 3600u * 1000u;
  const MacKey key = test_key();

  // At 20% loss each way a send is acked with probability 0.64; 20 sends all fail with
  // probability 0.36^20 ~ 1e-9, so over 1000 commands none is expected to fail.
  RetryConfig cfg;
  cfg.max_attempts = 20;
  ASSERT_TRUE(retry_config_valid(cfg));
  RetryQueue bridge;
  bridge.init(&cfg);
  // The vehicle persisted the previous session (kSession - 1) and boots with floor = that + 1;
  // with floor 0 the attacker's first replay of that session's traffic would be executed (see
  // CommandGate.WithoutAFloorAFreshGateTakesAnyAuthenticSession).
  CommandGate vehicle;
  vehicle.init(key, kVehicle, kSession);
  AnswerCache answers;  // what the vehicle repeats to a resend
  int answers_missing = 0;

  Link link(20240611u);
  std::vector<Frame> to_vehicle;
  std::vector<Frame> to_bridge;
  std::vector<Frame> arrived;
  std::vector<Frame> recorded;  // what an eavesdropper captured of the bridge's sends
  std::vector<int> executions(kCommands + 1, 0);

  // Traffic the attacker captured from the bridge's previous session.
  for (std::uint32_t s = 1; s <= 20; ++s) {
    Frame f;
    f.session = kSession - 1;
    f.sequence = s;
    f.length = fill_payload(s, f.payload);
    f.tag = compute_tag(key, MacDomain::kCommand, kVehicle, f.session, s, f.payload, f.length);
    f.injected = true;
    recorded.push_back(f);
  }

  int pushed = 0;
  int failed = 0;
  int payload_mismatches = 0;
  int genuine_refused = 0;  // bridge frames the gate answered other than execute/duplicate
  int forged_sent = 0;
  int stale_sent = 0;
  int bad_acks = 0;
  std::uint32_t now = 0;
  for (; now < kGiveUpMs; now += kTickMs) {
    // Bridge: queue new commands as fast as the queue takes them, then send what is due.
    while (pushed < kCommands) {
      std::uint8_t payload[kMaxCommandPayloadBytes];
      const std::size_t length = fill_payload(bridge.next_sequence(), payload);
      if (bridge.push(payload, length) != PushResult::kQueued) break;
      ++pushed;
    }
    for (RetryAction a = bridge.due(now); a.event != RetryEvent::kNone; a = bridge.due(now)) {
      if (a.event == RetryEvent::kFailed) {
        ++failed;
        continue;
      }
      Frame f;
      f.session = kSession;
      f.sequence = a.sequence;
      f.length = a.payload_length;
      std::memcpy(f.payload, a.payload, a.payload_length);
      f.tag = compute_tag(key, MacDomain::kCommand, kVehicle, kSession, a.sequence, f.payload,
                          f.length);
      if (link.pick(10) == 0) recorded.push_back(f);
      if (link.lost()) continue;
      f.arrive_ms = now + link.delay_ms();
      to_vehicle.push_back(f);
      // The radio sometimes delivers a frame twice.
      if (link.pick(50) == 0) {
        f.arrive_ms += 20;
        to_vehicle.push_back(f);
      }
    }

    // Attacker: replays captured frames and sends forgeries, now and then.
    if (link.pick(40) == 0) {
      Frame f = recorded[link.pick(static_cast<std::uint32_t>(recorded.size()))];
      f.injected = true;
      f.arrive_ms = now + 1;
      if (f.session != kSession) ++stale_sent;
      to_vehicle.push_back(f);
    }
    if (link.pick(40) == 0) {
      Frame f;
      f.session = kSession;
      f.sequence = bridge.next_sequence();
      f.length = fill_payload(f.sequence, f.payload);
      for (int i = 0; i < kMacBytes; ++i)
        f.tag.bytes[i] = static_cast<std::uint8_t>(link.pick(256));
      f.injected = true;
      f.arrive_ms = now + 1;
      ++forged_sent;
      to_vehicle.push_back(f);
    }

    // Vehicle: gate every arrived command; ack executed ones and duplicates.
    take_arrived(to_vehicle, now, arrived);
    for (const Frame& f : arrived) {
      const CommandVerdict v = vehicle.check(f.session, f.sequence, f.payload, f.length, f.tag);
      MacTag ack_tag = vehicle.ack_tag(f.session, f.sequence);
      if (v == CommandVerdict::kDuplicate) {
        const std::uint8_t* kept = nullptr;
        std::size_t kept_length = 0;
        if (answers.find(f.session, f.sequence, &kept, &kept_length) != AnswerLookup::kFound ||
            kept_length != sizeof ack_tag.bytes) {
          ++answers_missing;
        } else {
          std::memcpy(ack_tag.bytes, kept, kept_length);
        }
      }
      if (v == CommandVerdict::kExecute) {
        answers.expect(f.session, f.sequence);
        answers.keep(f.session, f.sequence, ack_tag.bytes, sizeof ack_tag.bytes);
        if (f.sequence >= 1 && f.sequence <= static_cast<std::uint32_t>(kCommands)) {
          ++executions[f.sequence];
        }
        std::uint8_t expected[kMaxCommandPayloadBytes];
        const std::size_t len = fill_payload(f.sequence, expected);
        if (len != f.length || std::memcmp(expected, f.payload, len) != 0) ++payload_mismatches;
      } else if (v != CommandVerdict::kDuplicate) {
        if (!f.injected) ++genuine_refused;
        continue;
      }
      if (link.lost()) continue;
      Frame ack;
      ack.session = f.session;
      ack.sequence = f.sequence;
      ack.tag = ack_tag;
      ack.arrive_ms = now + link.delay_ms();
      to_bridge.push_back(ack);
    }

    // Bridge: only an ack with a valid tag for this session completes a command.
    take_arrived(to_bridge, now, arrived);
    for (const Frame& a : arrived) {
      if (!verify_tag(key, MacDomain::kAck, kVehicle, kSession, a.sequence, nullptr, 0, a.tag)) {
        ++bad_acks;
        continue;
      }
      bridge.ack(a.sequence);
    }

    if (pushed == kCommands && bridge.empty() && to_vehicle.empty() && to_bridge.empty()) break;
  }

  ASSERT_LT(now, kGiveUpMs) << "the exchange did not finish";
  for (std::size_t s = 1; s <= static_cast<std::size_t>(kCommands); ++s) {
    EXPECT_EQ(executions[s], 1) << "sequence " << s;
  }
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(payload_mismatches, 0);
  EXPECT_EQ(genuine_refused, 0);  // in particular, no resend ever fell out of the window
  EXPECT_EQ(bad_acks, 0);
  EXPECT_EQ(answers_missing, 0);  // every resend found the answer it was given

  const RetryCounters& rc = bridge.counters();
  EXPECT_EQ(rc.sent, static_cast<std::uint32_t>(kCommands));
  EXPECT_EQ(rc.acked, static_cast<std::uint32_t>(kCommands));
  EXPECT_EQ(rc.failed, 0u);
  // 36% of sends go unanswered (0.56 resends per command), and a round trip with jitter can
  // exceed the first timeout, so resends are well above 0.3 per command but not a storm.
  EXPECT_GT(rc.retries, static_cast<std::uint32_t>(kCommands / 3));
  EXPECT_LT(rc.retries, static_cast<std::uint32_t>(2 * kCommands));
  // Resends after a lost ack, duplicated frames and replays were answered, not executed.
  EXPECT_GT(rc.unknown_acks, 0u);

  const CommandGateCounters& gc = vehicle.counters();
  EXPECT_EQ(gc.executed, static_cast<std::uint32_t>(kCommands));
  EXPECT_GT(gc.duplicates, 0u);
  EXPECT_EQ(gc.forged, static_cast<std::uint32_t>(forged_sent));
  EXPECT_GT(forged_sent, 0);
  EXPECT_EQ(gc.stale_session, static_cast<std::uint32_t>(stale_sent));
  EXPECT_GT(stale_sent, 0);
  EXPECT_EQ(gc.sessions_started, 1u);
  // For whoever reads the XML report: how hard the link worked.
  RecordProperty("simulated_ms", static_cast<int>(now));
  RecordProperty("resends", static_cast<int>(rc.retries));
  RecordProperty("vehicle_duplicates", static_cast<int>(gc.duplicates));
  RecordProperty("vehicle_too_old", static_cast<int>(gc.too_old));
}

}  // namespace
}  // namespace swarm::fw
