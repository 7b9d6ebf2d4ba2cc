// The multi-process tests' own tools, checked on plain shell commands: a background command's
// output is complete however late it arrives, and its exit status is the command's.
#include <gtest/gtest.h>

#include <string>

#include "system_test_support.hpp"

namespace {

using swarm::test::BackgroundCommand;

// 100 kB printed at once, finish() called while it is still being read: every byte is kept (the
// reader used to have the stream closed under it, losing the output and at times crashing).
TEST(BackgroundCommand, KeepsOutputThatArrivesAsItFinishes) {
  for (int i = 0; i < 50; ++i) {
    BackgroundCommand c("head -c 100000 /dev/zero | tr '\\0' x");
    ASSERT_TRUE(c.started());
    EXPECT_EQ(c.finish(), 0);
    ASSERT_EQ(c.out().size(), 100000u) << "run " << i;
    EXPECT_EQ(c.out().find_first_not_of('x'), std::string::npos);
  }
}

TEST(BackgroundCommand, GivesTheExitStatusAndStderr) {
  BackgroundCommand c("echo out; echo err >&2; exit 3");
  EXPECT_EQ(c.finish(), 3);
  EXPECT_EQ(c.out(), "out\nerr\n");
  EXPECT_EQ(c.finish(), 3);  // again: the same status, nothing closed twice
}

}  // namespace
