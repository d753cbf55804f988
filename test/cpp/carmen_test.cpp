// SPDX-License-Identifier: BSD-3-Clause
// CARMEN reader: beam angles, odometry chaining that never leaks the corrected pose, bad lines, time backsteps.
#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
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

// ---- Damaged lines (issue 16): each line is checked against its own declared counts, skipped with its line number
// and reason, and counted by reason; no damaged line shifts columns into an accepted scan.

namespace
{
alandr::io::CarmenLog readString(const std::string& text)
{
  std::istringstream in(text);
  return alandr::io::readCarmenLog(in, "t.log");
}

bool anyWarningHas(const alandr::io::CarmenLog& log, const std::string& needle)
{
  for (const auto& w : log.warnings)
  {
    if (w.find(needle) != std::string::npos)
    {
      return true;
    }
  }
  return false;
}

std::string allWarnings(const alandr::io::CarmenLog& log)
{
  std::string s;
  for (const auto& w : log.warnings)
  {
    s += w + "\n";
  }
  return s;
}

const char* GOOD_SCAN = "FLASER 3 1 2 3 5 6 0.5 5 6 0.5 7.0 h 7.0\n";
}  // namespace

TEST(CarmenDamagedLine, OneRangeTooManyOrTooFewIsSkippedNotShifted)
{
  // 3 declared ranges and 4 given: read naively, the timestamp would be the odometry heading 0.5.
  const auto log = readString(std::string(GOOD_SCAN) + "FLASER 3 1 2 3 4 5 6 0.5 5 6 0.5 8.0 h 8.0\n" +
                              "FLASER 3 1 2 5 6 0.5 5 6 0.5 9.0 h 9.0\n" + GOOD_SCAN);
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_EQ(log.scans[1].timestamp, 7.0);
  EXPECT_EQ(log.skipped_lines, 2);
  EXPECT_EQ(log.skipped.at("field_count"), 2);
  EXPECT_TRUE(anyWarningHas(log, "t.log:2: FLASER declares 3 ranges, so 14 fields, but has 15")) << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "t.log:3: FLASER declares 3 ranges, so 14 fields, but has 13")) << allWarnings(log);
}

TEST(CarmenDamagedLine, BadNumberAndBadBeamCountAreNamed)
{
  const auto log =
      readString(std::string(GOOD_SCAN) + "FLASER 3 1 2.O 3 5 6 0.5 5 6 0.5 8.0 h 8.0\n" +
                 "FLASER 3 1 2 3 5 6 0.5 5 6 0.5 8.0x h 8.0\n" + "FLASER 3.0 1 2 3 5 6 0.5 5 6 0.5 8 h 8\n" +
                 "FLASER 0 5 6 0.5 5 6 0.5 8 h 8\n" + "PARAM robot_frontlaser_offset 0.1cm\n");
  ASSERT_EQ(log.scans.size(), 1u);
  EXPECT_EQ(log.skipped.at("bad_number"), 3);
  EXPECT_EQ(log.skipped.at("bad_beam_count"), 2);
  EXPECT_EQ(log.frontlaser_offset_m, 0.0);
  EXPECT_TRUE(anyWarningHas(log, "t.log:2: range 2 is not a number: '2.O'")) << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "t.log:3: ipc_timestamp is not a number: '8.0x'")) << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "t.log:4: FLASER beam count is not a whole number from 1 to 100000: '3.0'"))
      << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "t.log:6: robot_frontlaser_offset is not a number: '0.1cm'")) << allWarnings(log);
}

TEST(CarmenDamagedLine, NanRangeIsANoReturnAndTheScanIsKept)
{
  const auto log = readString("FLASER 3 1 nan 3 5 6 0.5 5 6 0.5 7.0 h 7.0\nFLASER 3 NaN 2 inf 5 6 0.5 5 6 0.5 8 h 8\n");
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_EQ(log.skipped_lines, 0);
  EXPECT_EQ(log.nan_ranges, 2);
  EXPECT_EQ(log.scans[0].ranges[0], 1.0);
  EXPECT_TRUE(std::isinf(log.scans[0].ranges[1]) && log.scans[0].ranges[1] > 0) << "+inf: no return (REP 117)";
  EXPECT_GE(log.scans[0].ranges[1], alandr::io::CARMEN_NO_RETURN_RANGE);
  EXPECT_TRUE(std::isinf(log.scans[1].ranges[0]) && std::isinf(log.scans[1].ranges[2]));
}

TEST(CarmenDamagedLine, NonFiniteReferencePoseOrTimestampIsSkipped)
{
  const auto log = readString(std::string(GOOD_SCAN) + "FLASER 3 1 2 3 5 6 inf 5 6 0.5 8 h 8\n" +
                              "FLASER 3 1 2 3 nan 6 0.5 5 6 0.5 8 h 8\n" + "FLASER 3 1 2 3 5 6 0.5 5 6 0.5 -inf h 8\n" +
                              "ODOM 1 inf 0 0 0 0 1 h 1\n" + GOOD_SCAN);
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_EQ(log.skipped.at("non_finite"), 4);
  EXPECT_TRUE(anyWarningHas(log, "t.log:2: reference theta is not finite: 'inf'")) << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "t.log:5: ODOM y is not finite: 'inf'")) << allWarnings(log);
  for (const auto& s : log.scans)
  {
    EXPECT_TRUE(std::isfinite(s.reference_pose.theta));
  }
}

TEST(CarmenDamagedLine, OdomWithAMissingFieldIsSkipped)
{
  const auto log = readString("ODOM 1 0 0 0 0 0 0 h 0\nODOM 2 0 0 0 0 1 h 1\n" + std::string(GOOD_SCAN));
  ASSERT_EQ(log.scans.size(), 1u);
  EXPECT_EQ(log.skipped.at("field_count"), 1);
  EXPECT_NEAR(log.scans[0].odom_pose.x, 1.0, 1e-12) << "the damaged ODOM line must not be used";
  EXPECT_TRUE(anyWarningHas(log, "t.log:2: ODOM has 9 fields, 10 expected")) << allWarnings(log);
}

TEST(CarmenDamagedLine, WarningsAreCappedButTheTotalsByReasonAreNot)
{
  std::string text = GOOD_SCAN;
  for (int i = 0; i < 30; ++i)
  {
    text += "ODOM 1 2\n";
  }
  const auto log = readString(text);
  EXPECT_EQ(log.skipped.at("field_count"), 30);
  EXPECT_EQ(log.warnings.size(), 20u);
  EXPECT_EQ(log.warnings_not_kept, 10);
  const std::string summary = alandr::io::carmenReadSummary(log);
  EXPECT_NE(summary.find("skipped 30 lines"), std::string::npos) << summary;
  EXPECT_NE(summary.find("field_count 30"), std::string::npos) << summary;
  EXPECT_NE(summary.find("10 more warnings"), std::string::npos) << summary;
  EXPECT_EQ(alandr::io::carmenSkippedJson(log),
            "\"skipped_lines\": {\"field_count\": 30, \"bad_beam_count\": 0, \"bad_number\": 0, \"non_finite\": 0, "
            "\"truncated_file\": 0}, \"skipped_lines_total\": 30");
}

// The shared fixture (test_slam_carmen_damaged.py asserts the same): carmen_clean.log with lines damaged.
TEST(CarmenDamagedFixture, SameScansAndOdometryAsTheCleanLogMinusTheDamagedOnes)
{
  const std::string dir = ALANDR_TEST_DATA_DIR;
  const auto clean = readCarmenLogFile(dir + "/carmen_clean.log");
  const auto log = readCarmenLogFile(dir + "/carmen_damaged.log");
  ASSERT_EQ(clean.scans.size(), 12u);
  EXPECT_EQ(clean.skipped_lines, 0);
  const std::vector<size_t> kept = {0, 1, 3, 6, 8, 10, 11};
  ASSERT_EQ(log.scans.size(), kept.size()) << allWarnings(log);
  for (size_t i = 0; i < kept.size(); ++i)
  {
    const auto& a = log.scans[i];
    const auto& b = clean.scans[kept[i]];
    EXPECT_EQ(a.timestamp, b.timestamp);
    EXPECT_EQ(a.reference_pose.x, b.reference_pose.x);
    EXPECT_EQ(a.reference_pose.theta, b.reference_pose.theta);
    // The odometry across a skipped scan or a skipped reset line is the raw one, as in the clean log.
    EXPECT_NEAR(a.odom_pose.x, b.odom_pose.x, 2e-6) << "scan " << kept[i];
    EXPECT_NEAR(a.odom_pose.y, b.odom_pose.y, 2e-6) << "scan " << kept[i];
    EXPECT_NEAR(alandr::angleDiff(a.odom_pose.theta, b.odom_pose.theta), 0.0, 2e-6) << "scan " << kept[i];
    if (kept[i] != 6)
    {
      EXPECT_EQ(a.ranges, b.ranges);
    }
  }
  EXPECT_TRUE(std::isinf(log.scans[3].ranges[1]));
  EXPECT_EQ(log.nan_ranges, 1);
  const std::map<std::string, int> want = {
      {"field_count", 4}, {"bad_beam_count", 1}, {"bad_number", 1}, {"non_finite", 1}, {"truncated_file", 0}};
  EXPECT_EQ(log.skipped, want);
  EXPECT_EQ(log.skipped_lines, 7);
  for (const char* line : {":20:", ":32:", ":38:", ":50:", ":54:", ":57:", ":62:"})
  {
    EXPECT_TRUE(anyWarningHas(log, line)) << line << "\n" << allWarnings(log);
  }
}

namespace
{
std::string writeGzip(const std::string& src_path, const std::string& dst_path, double keep_fraction)
{
  std::ifstream in(src_path);
  std::stringstream text;
  text << in.rdbuf();
  gzFile g = gzopen(dst_path.c_str(), "wb");
  gzwrite(g, text.str().data(), static_cast<unsigned>(text.str().size()));
  gzclose(g);
  const auto size = std::filesystem::file_size(dst_path);
  std::filesystem::resize_file(dst_path, static_cast<uintmax_t>(static_cast<double>(size) * keep_fraction));
  return text.str();
}
}  // namespace

TEST(CarmenTruncatedGzip, KeepsWhatWasReadAndNamesTheFileAndLine)
{
  const std::string dir = ALANDR_TEST_DATA_DIR;
  const std::string gz = testing::TempDir() + "carmen_cut.log.gz";
  writeGzip(dir + "/carmen_clean.log", gz, 0.6);
  alandr::io::CarmenLog log;
  ASSERT_NO_THROW(log = readCarmenLogFile(gz));
  const auto clean = readCarmenLogFile(dir + "/carmen_clean.log");
  ASSERT_GT(log.scans.size(), 2u);
  ASSERT_LT(log.scans.size(), clean.scans.size());
  for (size_t i = 0; i < log.scans.size(); ++i)
  {
    EXPECT_EQ(log.scans[i].timestamp, clean.scans[i].timestamp);
  }
  EXPECT_TRUE(log.truncated);
  EXPECT_EQ(log.skipped.at("truncated_file"), 1);
  EXPECT_TRUE(anyWarningHas(log, gz + ": the gzip data ends early")) << allWarnings(log);
  EXPECT_TRUE(anyWarningHas(log, "line ")) << allWarnings(log);
}

TEST(CarmenTruncatedGzip, NothingUsableReadThrowsSayingWhy)
{
  const std::string dir = ALANDR_TEST_DATA_DIR;
  const std::string gz = testing::TempDir() + "carmen_cut_early.log.gz";
  writeGzip(dir + "/carmen_clean.log", gz, 0.15);
  try
  {
    readCarmenLogFile(gz);
    FAIL() << "expected an exception";
  }
  catch (const std::runtime_error& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find(gz), std::string::npos) << what;
    EXPECT_NE(what.find("no FLASER records"), std::string::npos) << what;
    EXPECT_NE(what.find("gzip data ends early"), std::string::npos) << what;
  }
}
