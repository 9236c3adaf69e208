#include "common/time/clock.h"

#include <gtest/gtest.h>

namespace kestrel::time {
namespace {

TEST(Clock, SecondsConversionRoundsToNearestNanosecond) {
  EXPECT_EQ(from_s(1.5), 1'500'000'000);
  EXPECT_EQ(from_s(-0.25), -250'000'000);
  EXPECT_EQ(from_s(1e-9 * 0.6), 1);
  EXPECT_DOUBLE_EQ(to_s(2'500'000), 0.0025);
  for (int64_t t_ns : {int64_t{0}, int64_t{17}, int64_t{123'456'789'012}}) {
    EXPECT_EQ(from_s(to_s(t_ns)), t_ns);
  }
}

TEST(Clock, WallClockIsUnixEpochAndSleepsToDeadline) {
  WallClock clock;
  const int64_t t0 = clock.now_ns();
  EXPECT_GT(t0, from_s(1.6e9));  // after 2020
  EXPECT_TRUE(clock.sleep_until_ns(t0 + 2 * kNsPerMs));
  EXPECT_GE(clock.now_ns(), t0 + 2 * kNsPerMs);
}

TEST(Clock, ManualClockMovesOnlyWhenTold) {
  ManualClock clock(100);
  EXPECT_EQ(clock.now_ns(), 100);
  EXPECT_FALSE(clock.sleep_until_ns(200));
  clock.advance_ns(150);
  EXPECT_TRUE(clock.sleep_until_ns(200));
  clock.set_ns(5);
  EXPECT_EQ(clock.now_ns(), 5);
}

}  // namespace
}  // namespace kestrel::time
