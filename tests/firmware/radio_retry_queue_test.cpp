// The bridge's side of radio_reliability: the RetryQueue's exact backoff schedule, its capacity and
// its guard that keeps every command in flight inside the vehicle's window.
#include "radio_reliability_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace swarm::fw {
namespace {

using namespace reliability_test;

TEST(RetryConfig, DefaultsAreValidAndBadValuesAreCaught) {
  const RetryConfig def;
  EXPECT_EQ(def.initial_timeout_ms, 400u);
  EXPECT_EQ(def.backoff_factor, 2u);
  EXPECT_EQ(def.max_timeout_ms, 3200u);
  EXPECT_EQ(def.max_attempts, 6);
  EXPECT_TRUE(retry_config_valid(def));
  RetryConfig c = def;
  c.initial_timeout_ms = 0;
  EXPECT_FALSE(retry_config_valid(c));
  c = def;
  c.backoff_factor = 0;
  EXPECT_FALSE(retry_config_valid(c));
  c = def;
  c.max_timeout_ms = 399;
  EXPECT_FALSE(retry_config_valid(c));
  c = def;
  c.max_timeout_ms = kMaxRetryTimeoutMs + 1;
  EXPECT_FALSE(retry_config_valid(c));
  c = def;
  c.max_attempts = 0;
  EXPECT_FALSE(retry_config_valid(c));
  c.max_attempts = kMaxRetryAttempts + 1;
  EXPECT_FALSE(retry_config_valid(c));
}

// Expects exactly one action at now_ms and nothing else due then.
void expect_only(RetryQueue& q, std::uint32_t now_ms, RetryEvent event, std::uint32_t sequence,
                 int attempt) {
  const RetryAction a = q.due(now_ms);
  EXPECT_EQ(a.event, event) << "at " << now_ms;
  EXPECT_EQ(a.sequence, sequence) << "at " << now_ms;
  EXPECT_EQ(a.attempt, attempt) << "at " << now_ms;
  EXPECT_EQ(q.due(now_ms).event, RetryEvent::kNone) << "at " << now_ms;
}

void expect_nothing(RetryQueue& q, std::uint32_t now_ms) {
  EXPECT_EQ(q.due(now_ms).event, RetryEvent::kNone) << "at " << now_ms;
}

// A refused push spends no sequence number: once `acked` frees the way, the next push gets
// `next`.
void expect_refused_until_acked(RetryQueue& q, PushResult refusal, std::uint32_t acked,
                                std::uint32_t next) {
  EXPECT_EQ(q.push(nullptr, 0), refusal);
  EXPECT_EQ(q.next_sequence(), next);
  ASSERT_TRUE(q.ack(acked));
  std::uint32_t got = 0;
  ASSERT_EQ(q.push(nullptr, 0, &got), PushResult::kQueued);
  EXPECT_EQ(got, next);
}

// Default config: waits of 400, 800, 1600, 3200 (cap), 3200, 3200 ms after sends 1..6.
void check_default_schedule(std::uint32_t t0) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg);
  const std::uint8_t payload[2] = {1, 2};
  ASSERT_EQ(q.push(payload, sizeof payload), PushResult::kQueued);
  const std::uint32_t send_at[] = {0, 400, 1200, 2800, 6000, 9200};
  for (int i = 0; i < 6; ++i) {
    if (i > 0) expect_nothing(q, t0 + send_at[i] - 1);
    expect_only(q, t0 + send_at[i], RetryEvent::kSend, 1, i + 1);
  }
  expect_nothing(q, t0 + 12399);
  expect_only(q, t0 + 12400, RetryEvent::kFailed, 1, 6);
  EXPECT_TRUE(q.empty());
  expect_nothing(q, t0 + 100000);
  EXPECT_EQ(q.counters().sent, 1u);
  EXPECT_EQ(q.counters().retries, 5u);
  EXPECT_EQ(q.counters().failed, 1u);
  EXPECT_EQ(q.counters().acked, 0u);
  EXPECT_FALSE(q.ack(1));  // a late ack after giving up completes nothing
  EXPECT_EQ(q.counters().unknown_acks, 1u);
}

TEST(RetryQueue, BackoffScheduleIsExact) { check_default_schedule(1000); }

TEST(RetryQueue, BackoffScheduleIsExactAcrossTheClockWrap) {
  check_default_schedule(0xffffffffu - 3000u);
}

TEST(RetryQueue, TimeoutRunsFromTheActualSend) {
  RetryConfig cfg;
  cfg.max_attempts = 3;
  RetryQueue q;
  q.init(&cfg);
  ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);
  expect_only(q, 5000, RetryEvent::kSend, 1, 1);
  // Polled late (radio busy): the second send happens at 6000, so the next wait of 800 ms runs
  // from there.
  expect_only(q, 6000, RetryEvent::kSend, 1, 2);
  expect_nothing(q, 6799);
  expect_only(q, 6800, RetryEvent::kSend, 1, 3);
  expect_nothing(q, 8399);
  expect_only(q, 8400, RetryEvent::kFailed, 1, 3);
}

TEST(RetryQueue, FactorAndCapAreConfigurable) {
  RetryConfig cfg;
  cfg.initial_timeout_ms = 100;
  cfg.backoff_factor = 3;
  cfg.max_timeout_ms = 1000;
  cfg.max_attempts = 5;
  ASSERT_TRUE(retry_config_valid(cfg));
  RetryQueue q;
  q.init(&cfg);
  ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);
  const std::uint32_t send_at[] = {0, 100, 400, 1300, 2300};  // waits 100, 300, 900, 1000
  for (int i = 0; i < 5; ++i) {
    if (i > 0) expect_nothing(q, send_at[i] - 1);
    expect_only(q, send_at[i], RetryEvent::kSend, 1, i + 1);
  }
  expect_nothing(q, 3299);
  expect_only(q, 3300, RetryEvent::kFailed, 1, 5);

  // Factor 1: a constant timeout.
  cfg.backoff_factor = 1;
  q.init(&cfg);
  ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);
  for (int i = 0; i < 5; ++i)
    expect_only(q, static_cast<std::uint32_t>(100 * i), RetryEvent::kSend, 1, i + 1);
  expect_only(q, 500, RetryEvent::kFailed, 1, 5);
}

TEST(RetryQueue, AckStopsTheRetriesAndOnlyCountsOnce) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg);
  std::uint32_t seq = 0;
  ASSERT_EQ(q.push(nullptr, 0, &seq), PushResult::kQueued);
  EXPECT_EQ(seq, 1u);
  expect_only(q, 0, RetryEvent::kSend, 1, 1);
  expect_only(q, 400, RetryEvent::kSend, 1, 2);
  EXPECT_TRUE(q.ack(1));
  EXPECT_TRUE(q.empty());
  expect_nothing(q, 100000);
  EXPECT_FALSE(q.ack(1));
  EXPECT_FALSE(q.ack(99));
  EXPECT_EQ(q.counters().acked, 1u);
  EXPECT_EQ(q.counters().unknown_acks, 2u);
  EXPECT_EQ(q.counters().retries, 1u);
}

TEST(RetryQueue, HandsOutThePayloadAndLowestSequenceFirst) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg, 500);
  std::uint8_t full[kMaxCommandPayloadBytes];
  for (int i = 0; i < kMaxCommandPayloadBytes; ++i) full[i] = static_cast<std::uint8_t>(255 - i);
  const std::uint8_t small[1] = {0x5a};
  ASSERT_EQ(q.push(full, sizeof full), PushResult::kQueued);
  ASSERT_EQ(q.push(small, sizeof small), PushResult::kQueued);
  ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);
  EXPECT_EQ(q.size(), 3);
  EXPECT_EQ(q.next_sequence(), 503u);

  RetryAction a = q.due(0);
  ASSERT_EQ(a.event, RetryEvent::kSend);
  EXPECT_EQ(a.sequence, 500u);
  ASSERT_EQ(a.payload_length, sizeof full);
  EXPECT_EQ(std::memcmp(a.payload, full, sizeof full), 0);
  a = q.due(0);
  EXPECT_EQ(a.sequence, 501u);
  ASSERT_EQ(a.payload_length, 1u);
  EXPECT_EQ(a.payload[0], 0x5a);
  a = q.due(0);
  EXPECT_EQ(a.sequence, 502u);
  EXPECT_EQ(a.payload_length, 0u);
  expect_nothing(q, 0);

  // 501 is acked; at 400 both others are due again, oldest first.
  ASSERT_TRUE(q.ack(501));
  EXPECT_EQ(q.due(400).sequence, 500u);
  EXPECT_EQ(q.due(400).sequence, 502u);
  expect_nothing(q, 400);
}

TEST(RetryQueue, FullQueueRefusesUntilAnAckOrAFailureFreesASlot) {
  RetryConfig cfg;
  cfg.max_attempts = 1;
  RetryQueue q;
  q.init(&cfg);
  for (int i = 0; i < kRetryCapacity; ++i) ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued) << i;
  EXPECT_EQ(q.size(), kRetryCapacity);
  EXPECT_EQ(q.push(nullptr, 0), PushResult::kFull);
  expect_refused_until_acked(q, PushResult::kFull, 5, kRetryCapacity + 1);
  EXPECT_EQ(q.push(nullptr, 0), PushResult::kFull);

  for (int i = 0; i < kRetryCapacity; ++i) ASSERT_EQ(q.due(0).event, RetryEvent::kSend);
  const RetryAction failed = q.due(400);
  ASSERT_EQ(failed.event, RetryEvent::kFailed);
  EXPECT_EQ(failed.sequence, 1u);
  EXPECT_EQ(q.push(nullptr, 0), PushResult::kQueued);
}

TEST(RetryQueue, RefusesAPayloadLongerThanAFrameHolds) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg);
  std::uint8_t big[kMaxCommandPayloadBytes + 1] = {};
  EXPECT_EQ(q.push(big, sizeof big), PushResult::kTooLong);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.push(big, kMaxCommandPayloadBytes), PushResult::kQueued);
}

TEST(RetryQueue, KeepsEveryCommandInFlightInsideTheVehiclesWindow) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg);
  ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);  // 1 stays unacked
  for (std::uint32_t s = 2; s <= kReplayWindow; ++s) {
    std::uint32_t got = 0;
    ASSERT_EQ(q.push(nullptr, 0, &got), PushResult::kQueued) << s;
    ASSERT_EQ(got, s);
    ASSERT_TRUE(q.ack(s));
  }
  // 65 would let the vehicle's window pass 1 while 1 is still being retried.
  expect_refused_until_acked(q, PushResult::kWindowBlocked, 1, kReplayWindow + 1);
}

TEST(RetryQueue, TheSpentMaskClearsExactlyWhatIsInFlight) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg);
  EXPECT_EQ(q.highest_issued(), 0u);
  EXPECT_EQ(q.spent_mask(), ~std::uint64_t{0});
  for (int i = 0; i < 6; ++i) ASSERT_EQ(q.push(nullptr, 0), PushResult::kQueued);
  ASSERT_TRUE(q.ack(2));
  ASSERT_TRUE(q.ack(5));
  ASSERT_TRUE(q.ack(6));
  // In flight: 1, 3, 4; bits highest - s = 5, 3, 2.
  EXPECT_EQ(q.highest_issued(), 6u);
  EXPECT_EQ(q.spent_mask(),
            ~((std::uint64_t{1} << 5) | (std::uint64_t{1} << 3) | (std::uint64_t{1} << 2)));
  // Handed to a gate as a grant would: exactly the ones in flight still execute.
  CommandGate gate = make_gate();
  gate.restore(kSession, q.highest_issued(), q.spent_mask());
  for (std::uint32_t s = 1; s <= 6; ++s) {
    const bool in_flight = s == 1 || s == 3 || s == 4;
    EXPECT_EQ(deliver(gate, make_command(s)),
              in_flight ? CommandVerdict::kExecute : CommandVerdict::kDuplicate)
        << s;
  }
}

TEST(RetryQueue, StopsAtTheLastSequenceOfTheSession) {
  const RetryConfig cfg;
  RetryQueue q;
  q.init(&cfg, 0xfffffffeu);
  std::uint32_t got = 0;
  ASSERT_EQ(q.push(nullptr, 0, &got), PushResult::kQueued);
  EXPECT_EQ(got, 0xfffffffeu);
  ASSERT_EQ(q.push(nullptr, 0, &got), PushResult::kQueued);
  EXPECT_EQ(got, 0xffffffffu);
  EXPECT_EQ(q.push(nullptr, 0), PushResult::kSequencesExhausted);
  EXPECT_EQ(q.highest_issued(), 0xffffffffu);
  EXPECT_EQ(q.spent_mask(), ~std::uint64_t{3});
  EXPECT_TRUE(q.ack(0xfffffffeu));
  EXPECT_TRUE(q.ack(0xffffffffu));
  EXPECT_EQ(q.push(nullptr, 0), PushResult::kSequencesExhausted);
}

}  // namespace
}  // namespace swarm::fw
