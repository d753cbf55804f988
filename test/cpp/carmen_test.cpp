// SPDX-License-Identifier: BSD-3-Clause
// CARMEN reader: beam angles, odometry chaining that never leaks the corrected pose, bad lines, time backsteps.
#include <gtest/gtest.h>

#include <sstream>

#include "alandr/io/carmen.h"

#ifndef ALANDR_TEST_DATA_DIR
#error "ALANDR_TEST_DATA_DIR must be defined by the build"
#endif

using alandr::PI;
using alandr::io::carmenBeamAngles;
using alandr::io::readCarmenLogFile;

TEST(CarmenBeamAngles, OneDegreeFor180And181)
{
  const auto a180 = carmenBeamAngles(180);
  ASSERT_EQ(a180.size(), 180u);
  EXPECT_NEAR(a180.front(), -PI / 2, 1e-12);
  EXPECT_NEAR(a180.back(), alandr::deg2rad(89.0), 1e-12) << "a 180-reading scan ends at +89 deg, not +90";
  const auto a181 = carmenBeamAngles(181);
  EXPECT_NEAR(a181.back(), PI / 2, 1e-12);
  EXPECT_NEAR(a181[1] - a181[0], alandr::deg2rad(1.0), 1e-12);
}

TEST(CarmenBeamAngles, HalfDegreeFor360And361)
{
  const auto a360 = carmenBeamAngles(360);
  EXPECT_NEAR(a360.front(), -PI / 2, 1e-12);
  EXPECT_NEAR(a360.back(), alandr::deg2rad(89.5), 1e-12);
  const auto a361 = carmenBeamAngles(361);
  EXPECT_NEAR(a361.back(), PI / 2, 1e-12);
}

class CarmenFixture : public ::testing::Test
{
protected:
  alandr::io::CarmenLog log = readCarmenLogFile(std::string(ALANDR_TEST_DATA_DIR) + "/carmen_tiny.log");
};

TEST_F(CarmenFixture, ReadsScansAndParams)
{
  ASSERT_EQ(log.scans.size(), 3u) << "the truncated last FLASER must be skipped";
  EXPECT_NEAR(log.frontlaser_offset_m, 0.1, 1e-12);
  EXPECT_EQ(log.skipped_lines, 2) << "one malformed ODOM and one truncated FLASER";
  EXPECT_FALSE(log.warnings.empty());
  EXPECT_EQ(log.scans[0].ranges.size(), 4u);
  EXPECT_EQ(log.scans[0].angles.size(), 4u);
  EXPECT_NEAR(log.scans[0].ranges[3], 81.9, 1e-12);
  EXPECT_NEAR(log.scans[1].reference_pose.x, 10.1, 1e-12);
  EXPECT_NEAR(log.scans[1].reference_pose.y, 21.2, 1e-12);
}

TEST_F(CarmenFixture, ChainedOdometryDoesNotLeakCorrectedPose)
{
  // Scan 0: raw odometry from the first ODOM line: (0.5, 0, 0).
  const auto& s0 = log.scans[0].odom_pose;
  EXPECT_TRUE(log.scans[0].has_odom);
  EXPECT_NEAR(s0.x, 0.5, 1e-9);
  EXPECT_NEAR(s0.y, 0.0, 1e-9);
  EXPECT_NEAR(s0.theta, 0.0, 1e-9);
  // Scan 1: reset to (10, 20, pi/2), then odometry to (10, 21, pi/2): 1 m forward in the robot frame.
  // The corrected pose moved differently (10.1, 21.2, +0.1 rad): none of that may appear.
  const auto& s1 = log.scans[1].odom_pose;
  EXPECT_NEAR(s1.x, 1.5, 1e-9);
  EXPECT_NEAR(s1.y, 0.0, 1e-9);
  EXPECT_NEAR(s1.theta, 0.0, 1e-9);
  // Scan 2: reset to (10.1, 21.2, 1.67), then a pure rotation of +pi/2: only the rotation is chained.
  const auto& s2 = log.scans[2].odom_pose;
  EXPECT_NEAR(s2.x, 1.5, 1e-9);
  EXPECT_NEAR(s2.y, 0.0, 1e-9);
  EXPECT_NEAR(s2.theta, PI / 2, 1e-9);
}

TEST_F(CarmenFixture, TimeSteppingBackwardsIsCountedNotFatal)
{
  EXPECT_EQ(log.time_backsteps, 1);
  EXPECT_NEAR(log.scans[2].timestamp, 1.995, 1e-12);
}

TEST(CarmenReader, LogWithoutResetsChainsLastOdometry)
{
  std::istringstream in(
      "ODOM 1 1 0 0 0 0 0 h 0\n"
      "FLASER 2 1 1 5 5 0 0 0 0 0.1 h 0.1\n"
      "ODOM 2 1 0 0 0 0 0.2 h 0.2\n"
      "ODOM 3 1 0 0 0 0 0.3 h 0.3\n"
      "FLASER 2 1 1 9 9 1 9 9 1 0.4 h 0.4\n");
  const auto log = alandr::io::readCarmenLog(in);
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_NEAR(log.scans[0].odom_pose.x, 1.0, 1e-9);
  EXPECT_NEAR(log.scans[1].odom_pose.x, 3.0, 1e-9);
  EXPECT_NEAR(log.scans[1].odom_pose.y, 1.0, 1e-9);
}

TEST(CarmenReader, MissingFileAndEmptyLogThrowNamingTheSource)
{
  try
  {
    readCarmenLogFile("/nonexistent/x.log");
    FAIL() << "expected an exception";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.log"), std::string::npos) << e.what();
  }
  std::istringstream empty("# nothing\n");
  EXPECT_THROW(alandr::io::readCarmenLog(empty, "empty"), std::runtime_error);
}
