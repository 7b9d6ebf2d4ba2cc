// The vehicle's side of radio_reliability: the CommandGate authenticates, executes each command
// once, tells duplicates from forgeries and replays and keeps the session rules; the AnswerCache
// repeats the answer already given to a resend.
#include "radio_reliability_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace swarm::fw {
namespace {

using namespace reliability_test;

// ---------------------------------------------------------------------------------------------
// CommandGate

TEST(CommandGate, ExecutesAnAuthenticCommandOnceAndReAcksItsResend) {
  CommandGate gate = make_gate();
  const Command c = make_command(1);
  EXPECT_EQ(deliver(gate, c), CommandVerdict::kExecute);
  EXPECT_TRUE(gate.has_session());
  EXPECT_EQ(gate.session(), kSession);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(deliver(gate, c), CommandVerdict::kDuplicate);
  EXPECT_EQ(gate.counters().executed, 1u);
  EXPECT_EQ(gate.counters().duplicates, 3u);
  EXPECT_EQ(gate.counters().forged, 0u);
  EXPECT_EQ(gate.counters().sessions_started, 1u);
  // The ack the vehicle sends for it verifies at the bridge with the bridge's session.
  EXPECT_TRUE(verify_tag(test_key(), MacDomain::kAck, kVehicle, kSession, 1, nullptr, 0,
                         gate.ack_tag(kSession, 1)));
  EXPECT_FALSE(verify_tag(test_key(), MacDomain::kAck, kVehicle, kSession + 1, 1, nullptr, 0,
                          gate.ack_tag(kSession, 1)));
}

TEST(CommandGate, ARestoredGateRefusesWhatItExecutedBeforeItsRestart) {
  CommandGate before = make_gate();
  for (std::uint32_t seq : {70u, 71u, 100u})
    ASSERT_EQ(deliver(before, make_command(seq)), CommandVerdict::kExecute);
  CommandGate after = make_gate();
  after.restore(before.session(), before.highest());
  EXPECT_EQ(deliver(after, make_command(100)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(after, make_command(71)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(after, make_command(80)), CommandVerdict::kDuplicate)
      << "unknown: counted as executed";
  EXPECT_EQ(deliver(after, make_command(100 - kReplayWindow)), CommandVerdict::kTooOld);
  EXPECT_EQ(deliver(after, make_command(1, kSession - 1)), CommandVerdict::kStaleSession);
  EXPECT_EQ(deliver(after, make_command(101)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(after, make_command(1, kSession + 1)), CommandVerdict::kExecute);
  // A persisted session below the floor is not restored.
  CommandGate floored = make_gate(kSession + 1);
  floored.restore(kSession, 9);
  EXPECT_FALSE(floored.has_session());
}

TEST(CommandGate, ARestoreWithASpentMaskLeavesTheClearedSequencesToExecute) {
  CommandGate gate = make_gate();
  // Up to 10 issued; 8 and 10 are still being resent (bits 2 and 0 clear).
  gate.restore(kSession, 10, ~((std::uint64_t{1} << 2) | std::uint64_t{1}));
  EXPECT_EQ(deliver(gate, make_command(9)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(1)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(8)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(10)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(8)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(11)), CommandVerdict::kExecute);
}

TEST(CommandGate, ForgeriesAreCountedAndChangeNothing) {
  CommandGate gate = make_gate();
  ASSERT_EQ(deliver(gate, make_command(10)), CommandVerdict::kExecute);

  Command bad_tag = make_command(11);
  bad_tag.tag.bytes[3] = static_cast<std::uint8_t>(bad_tag.tag.bytes[3] ^ 1);
  Command wrong_key = make_command(11, kSession, test_key(1));
  Command other_vehicle = make_command(11, kSession, test_key(), kVehicle + 1);
  Command altered_payload = make_command(11);
  altered_payload.payload[0] = 0xc1;
  Command altered_sequence = make_command(11);
  altered_sequence.sequence = 12;
  // A valid ack tag is not a valid command tag for the same numbers.
  Command ack_as_command = make_command(11);
  ack_as_command.length = 0;
  ack_as_command.tag = gate.ack_tag(kSession, 11);
  // A higher session needs a tag too, so a forger cannot reset the window or lock the bridge out.
  Command future_session = make_command(1, kSession + 1);
  future_session.tag.bytes[0] = static_cast<std::uint8_t>(future_session.tag.bytes[0] ^ 0x10);

  for (const Command* c : {&bad_tag, &wrong_key, &other_vehicle, &altered_payload,
                           &altered_sequence, &ack_as_command, &future_session}) {
    EXPECT_EQ(deliver(gate, *c), CommandVerdict::kForged);
  }
  EXPECT_EQ(gate.counters().forged, 7u);
  EXPECT_EQ(gate.counters().executed, 1u);
  EXPECT_EQ(gate.session(), kSession);
  // None of them marked sequence 11 or 12 as seen, or moved the window.
  EXPECT_EQ(deliver(gate, make_command(11)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(12)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(10)), CommandVerdict::kDuplicate);
}

TEST(CommandGate, ReorderedCommandsInsideTheWindowRunOnceEach) {
  CommandGate gate = make_gate();
  const std::uint32_t order[] = {20, 15, 17, 21, 16, 19, 18, 14};
  for (std::uint32_t s : order)
    EXPECT_EQ(deliver(gate, make_command(s)), CommandVerdict::kExecute) << s;
  for (std::uint32_t s : order)
    EXPECT_EQ(deliver(gate, make_command(s)), CommandVerdict::kDuplicate) << s;
  EXPECT_EQ(gate.counters().executed, 8u);
  EXPECT_EQ(gate.counters().duplicates, 8u);
  // Sequences below the first one seen of a session are new too (the first may have been late).
  EXPECT_EQ(deliver(gate, make_command(1)), CommandVerdict::kExecute);
}

TEST(CommandGate, WindowEdgeIsExactlyKReplayWindowBelowTheHighest) {
  CommandGate gate = make_gate();
  const std::uint32_t high = 1000;
  ASSERT_EQ(deliver(gate, make_command(high)), CommandVerdict::kExecute);
  const std::uint32_t oldest_in = high - (kReplayWindow - 1);
  EXPECT_EQ(deliver(gate, make_command(oldest_in)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(oldest_in)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(oldest_in - 1)), CommandVerdict::kTooOld);
  EXPECT_EQ(deliver(gate, make_command(0)), CommandVerdict::kTooOld);
  EXPECT_EQ(gate.counters().too_old, 2u);
  // Moving the top by one pushes the oldest executed one out: it is now too old, not a duplicate.
  ASSERT_EQ(deliver(gate, make_command(high + 1)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(oldest_in)), CommandVerdict::kTooOld);
  EXPECT_EQ(gate.counters().too_old, 3u);
}

TEST(CommandGate, SlidingKeepsWhatWasSeen) {
  CommandGate gate = make_gate();
  for (std::uint32_t s = 1; s <= 10; ++s)
    ASSERT_EQ(deliver(gate, make_command(s)), CommandVerdict::kExecute);
  ASSERT_EQ(deliver(gate, make_command(50)), CommandVerdict::kExecute);  // slide by 40
  for (std::uint32_t s = 1; s <= 10; ++s)
    EXPECT_EQ(deliver(gate, make_command(s)), CommandVerdict::kDuplicate) << s;
  EXPECT_EQ(deliver(gate, make_command(30)), CommandVerdict::kExecute);  // a gap, never seen
  ASSERT_EQ(deliver(gate, make_command(70)), CommandVerdict::kExecute);  // 1..6 fall out
  EXPECT_EQ(deliver(gate, make_command(6)), CommandVerdict::kTooOld);
  EXPECT_EQ(deliver(gate, make_command(7)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(30)), CommandVerdict::kDuplicate);
  EXPECT_EQ(deliver(gate, make_command(50)), CommandVerdict::kDuplicate);
  // A jump of a whole window or more forgets everything below.
  ASSERT_EQ(deliver(gate, make_command(70 + kReplayWindow)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(70)), CommandVerdict::kTooOld);
  EXPECT_EQ(deliver(gate, make_command(71)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(70 + kReplayWindow)), CommandVerdict::kDuplicate);
}

TEST(CommandGate, HigherSessionStartsAFreshWindowAndOlderSessionsAreRefusedForGood) {
  CommandGate gate = make_gate();
  for (std::uint32_t s = 1; s <= 5; ++s)
    ASSERT_EQ(deliver(gate, make_command(s, kSession)), CommandVerdict::kExecute);

  // The bridge restarted: sequence numbers start again under the new session and run.
  const std::uint32_t next = kSession + 60;
  for (std::uint32_t s = 1; s <= 3; ++s)
    EXPECT_EQ(deliver(gate, make_command(s, next)), CommandVerdict::kExecute);
  EXPECT_EQ(gate.session(), next);
  EXPECT_EQ(gate.counters().sessions_started, 2u);

  // Recorded traffic of the old session, new and old sequences alike, is refused without ack.
  for (std::uint32_t s = 1; s <= 8; ++s)
    EXPECT_EQ(deliver(gate, make_command(s, kSession)), CommandVerdict::kStaleSession);
  EXPECT_EQ(deliver(gate, make_command(1, 0)), CommandVerdict::kStaleSession);
  EXPECT_EQ(gate.counters().stale_session, 9u);

  // A third session; the second is now stale as well, and the first still is.
  const std::uint32_t third = next + 1;
  EXPECT_EQ(deliver(gate, make_command(1, third)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(4, next)), CommandVerdict::kStaleSession);
  EXPECT_EQ(deliver(gate, make_command(6, kSession)), CommandVerdict::kStaleSession);
  EXPECT_EQ(gate.counters().executed, 9u);
  EXPECT_EQ(gate.counters().sessions_started, 3u);
  EXPECT_EQ(gate.counters().duplicates, 0u);
}

TEST(CommandGate, FloorRefusesOlderSessionsBeforeAnyCommand) {
  CommandGate gate = make_gate(kSession);
  EXPECT_FALSE(gate.has_session());
  EXPECT_EQ(deliver(gate, make_command(1, kSession - 1)), CommandVerdict::kStaleSession);
  EXPECT_FALSE(gate.has_session());
  EXPECT_EQ(deliver(gate, make_command(1, kSession)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(1, kSession)), CommandVerdict::kDuplicate);
  EXPECT_EQ(gate.counters().stale_session, 1u);

  // Floor = persisted session + 1: the vehicle waits for a new bridge session after a reboot.
  CommandGate strict = make_gate(kSession + 1);
  EXPECT_EQ(deliver(strict, make_command(2, kSession)), CommandVerdict::kStaleSession);
  EXPECT_EQ(deliver(strict, make_command(1, kSession + 1)), CommandVerdict::kExecute);
}

// The documented reboot exposure, pinned so that a change to it is a decision: a gate that knows
// no session and has no floor takes the first authentic one, which may be recorded traffic; the
// real bridge's next (higher) session then refuses that traffic again.
TEST(CommandGate, WithoutAFloorAFreshGateTakesAnyAuthenticSession) {
  CommandGate gate = make_gate();
  EXPECT_EQ(deliver(gate, make_command(3, kSession - 5)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(1, kSession)), CommandVerdict::kExecute);
  EXPECT_EQ(deliver(gate, make_command(4, kSession - 5)), CommandVerdict::kStaleSession);
}

TEST(CommandGate, InitForgetsEverything) {
  CommandGate gate = make_gate();
  ASSERT_EQ(deliver(gate, make_command(1)), CommandVerdict::kExecute);
  gate.init(test_key(), kVehicle);
  EXPECT_FALSE(gate.has_session());
  EXPECT_EQ(gate.counters().executed, 0u);
  EXPECT_EQ(deliver(gate, make_command(1)), CommandVerdict::kExecute);
}

// ---------------------------------------------------------------------------------------------
// AnswerCache

TEST(AnswerCache, AResendGetsTheAnswerGivenOrNothingWhileItIsStillComing) {
  AnswerCache cache;
  const std::uint8_t* bytes = nullptr;
  std::size_t length = 0;
  EXPECT_EQ(cache.find(kSession, 5, &bytes, &length), AnswerLookup::kLost);
  cache.expect(kSession, 5);
  EXPECT_EQ(cache.find(kSession, 5, &bytes, &length), AnswerLookup::kPending);
  const std::uint8_t answer[3] = {0xA1, 0xB2, 0xC3};
  ASSERT_TRUE(cache.keep(kSession, 5, answer, sizeof answer));
  ASSERT_EQ(cache.find(kSession, 5, &bytes, &length), AnswerLookup::kFound);
  ASSERT_EQ(length, sizeof answer);
  EXPECT_EQ(std::memcmp(bytes, answer, length), 0);
  // Another session's sequence 5 is not this one.
  EXPECT_EQ(cache.find(kSession + 1, 5, &bytes, &length), AnswerLookup::kLost);
}

TEST(AnswerCache, HoldsAWholeWindowOfAnswersAndForgetsWhatFellOutOfIt) {
  AnswerCache cache;
  for (std::uint32_t s = 1; s <= static_cast<std::uint32_t>(kReplayWindow); ++s) {
    const std::uint8_t b = static_cast<std::uint8_t>(s);
    cache.expect(kSession, s);
    ASSERT_TRUE(cache.keep(kSession, s, &b, 1));
  }
  const std::uint8_t* bytes = nullptr;
  std::size_t length = 0;
  for (std::uint32_t s = 1; s <= static_cast<std::uint32_t>(kReplayWindow); ++s) {
    ASSERT_EQ(cache.find(kSession, s, &bytes, &length), AnswerLookup::kFound) << s;
    EXPECT_EQ(bytes[0], static_cast<std::uint8_t>(s));
  }
  // Sequence 1 + window takes the slot of 1, which the gate now calls too old anyway.
  cache.expect(kSession, 1 + kReplayWindow);
  EXPECT_EQ(cache.find(kSession, 1, &bytes, &length), AnswerLookup::kLost);
  EXPECT_EQ(cache.find(kSession, 2, &bytes, &length), AnswerLookup::kFound);
}

TEST(AnswerCache, ALateAnswerDoesNotTakeTheSlotOfANewerSequence) {
  AnswerCache cache;
  const std::uint8_t old_answer = 1, new_answer = 2;
  cache.expect(kSession, 3);
  cache.expect(kSession, 3 + kReplayWindow);  // same slot, a window later
  EXPECT_FALSE(cache.keep(kSession, 3, &old_answer, 1));
  ASSERT_TRUE(cache.keep(kSession, 3 + kReplayWindow, &new_answer, 1));
  const std::uint8_t* bytes = nullptr;
  std::size_t length = 0;
  ASSERT_EQ(cache.find(kSession, 3 + kReplayWindow, &bytes, &length), AnswerLookup::kFound);
  EXPECT_EQ(bytes[0], new_answer);
  // Nor does an answer of an older session.
  EXPECT_FALSE(cache.keep(kSession - 1, 3 + kReplayWindow, &old_answer, 1));
  EXPECT_EQ(cache.find(kSession, 3 + kReplayWindow, &bytes, &length), AnswerLookup::kFound);
}

TEST(AnswerCache, AnAnswerLongerThanAFrameIsNotKept) {
  AnswerCache cache;
  std::uint8_t big[kMaxAnswerBytes + 1] = {};
  cache.expect(kSession, 9);
  EXPECT_FALSE(cache.keep(kSession, 9, big, sizeof big));
  const std::uint8_t* bytes = nullptr;
  std::size_t length = 0;
  EXPECT_EQ(cache.find(kSession, 9, &bytes, &length), AnswerLookup::kLost);
  EXPECT_TRUE(cache.keep(kSession, 9, big, kMaxAnswerBytes));
  EXPECT_EQ(cache.find(kSession, 9, &bytes, &length), AnswerLookup::kFound);
  EXPECT_EQ(length, kMaxAnswerBytes);
}

}  // namespace
}  // namespace swarm::fw
