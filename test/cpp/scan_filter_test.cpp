// SPDX-License-Identifier: BSD-3-Clause
// Every bad-input case of a scan (NaN, inf, zero/negative, outside [range_min, range_max], laser_min/max_dist,
// length mismatch with the angles, intensities of another length), the throttle used for repeated warnings, and the
// thinning of points by spacing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "alandr/common/throttle.h"
#include "alandr/slam/scan_filter.h"

using alandr::Pose2D;
using alandr::slam::filterScan;
using alandr::slam::RawScan;
using alandr::slam::ScanFilterParams;

namespace
{
RawScan makeScan(const std::vector<float>& ranges)
{
  RawScan s;
  s.angle_min = -0.5;
  s.angle_increment = 0.25;
  s.angle_max = s.angle_min + s.angle_increment * (static_cast<double>(ranges.size()) - 1);
  s.range_min = 0.05;
  s.range_max = 5.0;
  s.ranges = ranges;
  return s;
}
ScanFilterParams params()
{
  ScanFilterParams p;
  p.laser_min_dist = 0.1;
  p.laser_max_dist = 4.0;
  return p;
}
const float NaN = std::numeric_limits<float>::quiet_NaN();
const float Inf = std::numeric_limits<float>::infinity();
}  // namespace

TEST(ScanFilter, DropsEachBadBeamAndCountsWhy)
{
  const auto f =
      filterScan(makeScan({1.0f, NaN, Inf, -Inf, 0.0f, -1.0f, 0.03f, 6.0f, 0.08f, 4.5f, 2.0f}), Pose2D(), params());
  ASSERT_TRUE(f.ok) << f.error;
  EXPECT_EQ(f.points_base.size(), 2u);
  EXPECT_EQ(f.dropped_nan, 1);
  EXPECT_EQ(f.dropped_inf, 2);
  EXPECT_EQ(f.dropped_nonpositive, 2);
  EXPECT_EQ(f.dropped_out_of_sensor_range, 2) << "0.03 < range_min and 6.0 > range_max";
  EXPECT_EQ(f.dropped_min_dist, 1) << "0.08 < laser_min_dist";
  EXPECT_EQ(f.dropped_max_dist, 1) << "4.5 > laser_max_dist";
  for (const auto& p : f.points_base)
  {
    EXPECT_TRUE(p.allFinite());
  }
  // First beam: 1 m at -0.5 rad.
  EXPECT_NEAR(f.points_base[0].x(), std::cos(-0.5), 1e-6);
  EXPECT_NEAR(f.points_base[0].y(), std::sin(-0.5), 1e-6);
}

TEST(ScanFilter, PointsAreInTheBaseFrame)
{
  const auto f = filterScan(makeScan({1.0f, 1.0f, 1.0f, 1.0f, 1.0f}), Pose2D(0.2, 0.1, alandr::PI / 2), params());
  ASSERT_TRUE(f.ok);
  // Beam 2 is at angle 0 in the laser frame: 1 m along the laser's x = base's y.
  EXPECT_NEAR(f.points_base[2].x(), 0.2, 1e-9);
  EXPECT_NEAR(f.points_base[2].y(), 1.1, 1e-9);
}

TEST(ScanFilter, LengthDisagreeingWithAnglesRejectsTheScan)
{
  RawScan s = makeScan({1.0f, 1.0f, 1.0f, 1.0f, 1.0f});
  s.angle_max = s.angle_min + 10 * s.angle_increment;  // says 11 beams, has 5
  const auto f = filterScan(s, Pose2D(), params());
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.error.find("ranges has 5"), std::string::npos) << f.error;
  // Explicit angles of another length.
  RawScan e = makeScan({1.0f, 1.0f, 1.0f});
  e.angles = {0.0, 0.1};
  EXPECT_FALSE(filterScan(e, Pose2D(), params()).ok);
}

TEST(ScanFilter, BadGeometryRejectsTheScanWithAMessage)
{
  RawScan s = makeScan({1.0f, 1.0f});
  s.angle_increment = 0.0;
  auto f = filterScan(s, Pose2D(), params());
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.error.find("angle_increment"), std::string::npos) << f.error;
  s = makeScan({1.0f, 1.0f});
  s.angle_min = NaN;
  EXPECT_FALSE(filterScan(s, Pose2D(), params()).ok);
  EXPECT_FALSE(filterScan(makeScan({}), Pose2D(), params()).ok) << "no ranges";
}

TEST(ScanFilter, IntensitiesOfAnotherLengthOnlyWarn)
{
  RawScan s = makeScan({1.0f, 2.0f, 3.0f});
  s.intensities_size = 7;
  const auto f = filterScan(s, Pose2D(), params());
  EXPECT_TRUE(f.ok);
  EXPECT_EQ(f.points_base.size(), 3u);
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_NE(f.warnings[0].find("intensities has 7"), std::string::npos) << f.warnings[0];
  s.intensities_size = 3;
  EXPECT_TRUE(filterScan(s, Pose2D(), params()).warnings.empty());
}

TEST(ScanFilter, UnusableSensorLimitsFallBackToLaserDistances)
{
  RawScan s = makeScan({1.0f, 3.0f});
  s.range_min = 2.0;
  s.range_max = 1.0;  // inverted
  const auto f = filterScan(s, Pose2D(), params());
  EXPECT_TRUE(f.ok);
  EXPECT_EQ(f.points_base.size(), 2u);
  EXPECT_FALSE(f.warnings.empty());
}

TEST(ThinPoints, KeepsAPointOnlyWhenItLiesTheSpacingFromTheLastKept)
{
  // Points 0.1 m apart along x, then a jump back to the start: spacing 0.25 keeps x = 0, 0.3, 0.6 (0.1 and 0.2 are too
  // close to 0; 0.4 and 0.5 to 0.3), and the point back at the start, 0.6 m from the last kept.
  std::vector<Eigen::Vector2d> in;
  for (int i = 0; i <= 6; ++i)
  {
    in.emplace_back(0.1 * i, 0.0);
  }
  in.emplace_back(0.0, 0.0);
  std::vector<Eigen::Vector2d> out(3, Eigen::Vector2d(9.0, 9.0));  // cleared first
  alandr::slam::thinPoints(in, 0.25, out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_DOUBLE_EQ(out[0].x(), 0.0);
  EXPECT_NEAR(out[1].x(), 0.3, 1e-12);
  EXPECT_NEAR(out[2].x(), 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(out[3].x(), 0.0);
  alandr::slam::thinPoints(in, 0.0, out);
  EXPECT_EQ(out.size(), in.size());  // spacing 0 keeps every point, also repeated ones
  alandr::slam::thinPoints({}, 0.25, out);
  EXPECT_TRUE(out.empty());
}

TEST(Throttle, AtMostOncePerPeriodAndReArmsOnClockJumpBack)
{
  alandr::Throttle t(5.0);
  EXPECT_TRUE(t.ready(100.0));
  EXPECT_FALSE(t.ready(101.0));
  EXPECT_FALSE(t.ready(104.9));
  EXPECT_TRUE(t.ready(105.0));
  EXPECT_EQ(t.suppressedBefore(), 2);
  EXPECT_TRUE(t.ready(50.0)) << "time went backwards (looping bag): warn again";
}
