// The answers kept for repeats: a repeat finds its answer; memory stays bounded however long a
// process runs and however many ground stations command it; what was let go is too old, never new.
#include "swarm/idl/answer_memory.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace {

using Memory = swarm::idl::AnswerMemory<std::string>;
using Found = Memory::Found;

TEST(AnswerMemory, ARepeatFindsItsAnswerAndAVariantIsAnotherAnswer) {
  Memory m;
  m.keep(7, 1, 0, "loaded");
  m.keep(7, 1, 99, "scheduled");
  std::string a;
  EXPECT_EQ(m.find(7, 1, 0, &a), Found::kAnswered);
  EXPECT_EQ(a, "loaded");
  EXPECT_EQ(m.find(7, 1, 99, &a), Found::kAnswered);
  EXPECT_EQ(a, "scheduled");
  EXPECT_EQ(m.find(7, 2, 0, &a), Found::kNew);
  EXPECT_EQ(m.find(8, 1, 0, &a), Found::kNew);
}

TEST(AnswerMemory, AGroundStationCommandingForeverKeepsTheMemoryBoundedAndOldRepeatsRefused) {
  Memory m;
  for (std::uint32_t seq = 1; seq <= 100000; ++seq) m.keep(42, seq, 0, "ok");
  EXPECT_EQ(m.size(), Memory::kPerIssuer);
  EXPECT_EQ(m.find(42, 100000, 0, nullptr), Found::kAnswered);
  EXPECT_EQ(m.find(42, 100000 - Memory::kPerIssuer + 1, 0, nullptr), Found::kAnswered);
  EXPECT_EQ(m.find(42, 100000 - Memory::kPerIssuer, 0, nullptr), Found::kTooOld);
  EXPECT_EQ(m.find(42, 1, 0, nullptr), Found::kTooOld) << "let go is too old, never new";
  EXPECT_EQ(m.find(42, 100001, 0, nullptr), Found::kNew);
}

TEST(AnswerMemory, ManyOneShotGroundStationsKeepOnlyTheLatest) {
  Memory m;
  for (std::uint64_t issuer = 1; issuer <= 1000; ++issuer) m.keep(issuer, 1, 0, "ok");
  EXPECT_EQ(m.issuers(), Memory::kIssuers);
  EXPECT_EQ(m.find(1000, 1, 0, nullptr), Found::kAnswered);
  EXPECT_EQ(m.find(1000 - Memory::kIssuers + 1, 1, 0, nullptr), Found::kAnswered);
  // The one that commanded longest ago goes first, even if it had the most answers.
  Memory lru;
  for (std::uint32_t seq = 1; seq <= 5; ++seq) lru.keep(1, seq, 0, "ok");
  for (std::uint64_t issuer = 2; issuer <= Memory::kIssuers; ++issuer) lru.keep(issuer, 1, 0, "ok");
  lru.keep(1, 6, 0, "ok");  // issuer 1 is the most recent again
  lru.keep(100, 1, 0, "ok");
  EXPECT_EQ(lru.find(1, 3, 0, nullptr), Found::kAnswered);
  EXPECT_EQ(lru.find(2, 1, 0, nullptr), Found::kNew);
}

}  // namespace
