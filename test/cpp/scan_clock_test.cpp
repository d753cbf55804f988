// SPDX-License-Identifier: BSD-3-Clause
// ScanClock (include/alandr/common/scan_clock.h): a stale scan is dropped while the clock runs on; only the clock
// going back is a time jump, whatever the stamps; after a restart, the scans stamped before it are dropped.
#include <gtest/gtest.h>

#include "alandr/common/scan_clock.h"

namespace
{
using alandr::ScanClock;
using alandr::ScanOrder;

TEST(ScanClock, FirstScanAndNewerScansAreTaken)
{
  ScanClock<double> clock;
  EXPECT_EQ(clock.classify(5.0, 5.0), ScanOrder::NEWER);
  clock.take(5.0, 5.0);
  EXPECT_EQ(clock.classify(5.1, 5.1), ScanOrder::NEWER);
  // a scan that waited for tf: handled later than stamped, still newer
  EXPECT_EQ(clock.classify(5.1, 9.0), ScanOrder::NEWER);
}

TEST(ScanClock, StaleScansAreDroppedNotTimeJumps)
{
  ScanClock<double> clock;
  clock.take(10.0, 10.0);
  // a publisher stamping 2 s in the past, again and again, while the clock runs on: never a reset
  for (int k = 1; k <= 9; ++k)
  {
    const double now = 10.0 + 0.1 * k;
    EXPECT_EQ(clock.classify(now - 2.0, now), ScanOrder::STALE) << k;
    clock.take(now, now);  // the good publisher's scan of the same time
  }
  EXPECT_EQ(clock.classify(clock.lastStamp(), 11.0), ScanOrder::STALE);  // a duplicate
  EXPECT_DOUBLE_EQ(clock.lastStamp(), 10.9);
}

TEST(ScanClock, OnlyTheClockGoingBackIsATimeJump)
{
  ScanClock<double> clock;
  clock.take(75.0, 75.0);
  // a looping bag: the clock restarts at 0.4 s, and so do the stamps
  EXPECT_EQ(clock.classify(0.4, 0.4), ScanOrder::CLOCK_WENT_BACK);
  // the clock went back but the stamp did not: still a jump (the tf buffer holds future transforms)
  EXPECT_EQ(clock.classify(76.0, 70.0), ScanOrder::CLOCK_WENT_BACK);
  clock.take(0.4, 0.4);
  EXPECT_EQ(clock.classify(0.5, 0.5), ScanOrder::NEWER);
  EXPECT_EQ(clock.classify(0.3, 0.5), ScanOrder::STALE);
}

TEST(ScanClock, ScansStampedBeforeARestartAreDropped)
{
  ScanClock<double> clock;
  clock.take(81.6, 81.6);
  // a simulator reset moved the robot at 81.70; the scan of 81.70 (the old view) waits for the odometry of 81.72
  // while the new initial pose arrives at 81.71
  clock.restart(81.71);
  EXPECT_EQ(clock.classify(81.7, 81.72), ScanOrder::BEFORE_RESTART);
  EXPECT_EQ(clock.classify(81.71, 81.72), ScanOrder::BEFORE_RESTART);  // at the restart: not known to be after it
  EXPECT_DOUBLE_EQ(clock.restartStamp(), 81.71);
  EXPECT_EQ(clock.classify(81.8, 81.8), ScanOrder::NEWER);
  clock.take(81.8, 81.8);
  EXPECT_EQ(clock.classify(81.75, 81.9), ScanOrder::STALE);  // older than the last one taken
  EXPECT_EQ(clock.classify(81.9, 81.9), ScanOrder::NEWER);
}

TEST(ScanClock, ARestartBeforeTheFirstScanAndAClockJumpAfterIt)
{
  ScanClock<double> clock;
  clock.restart(3.0);
  EXPECT_EQ(clock.classify(2.9, 3.1), ScanOrder::BEFORE_RESTART);
  EXPECT_EQ(clock.classify(3.1, 3.1), ScanOrder::NEWER);
  // a looping bag after the restart: the clock went back, the scan is taken (and the restart forgotten)
  EXPECT_EQ(clock.classify(0.2, 0.2), ScanOrder::CLOCK_WENT_BACK);
  clock.take(0.2, 0.2);
  EXPECT_EQ(clock.classify(0.3, 0.3), ScanOrder::NEWER);
}
}  // namespace
