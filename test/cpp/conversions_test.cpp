// SPDX-License-Identifier: BSD-3-Clause
// LaserScan -> SLAM points with inf / NaN / below range_min beams (as cartographer_ros'
// LaserScanToPointCloudWithInfinityAndNaN); LaserScan -> the localiser's RangeScan (inf/NaN kept, a 683-beam URG
// scan, wrong lengths, zero or non-finite angles); pose/transform/covariance/occupancy messages. No ROS master.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "alandr/nodes/conversions.h"

using alandr::Pose2D;
using namespace alandr::nodes;

namespace
{
/// A scan of n beams, every range `range`.
sensor_msgs::LaserScan laserScan(float angle_min, float angle_max, float increment, float range_min, float range_max,
                                 size_t n, float range)
{
  sensor_msgs::LaserScan s;
  s.header.frame_id = "laser";
  s.angle_min = angle_min;
  s.angle_max = angle_max;
  s.angle_increment = increment;
  s.range_min = range_min;
  s.range_max = range_max;
  s.ranges.assign(n, range);
  return s;
}

/// The simulator's Hokuyo (DESIGN.md): 683 beams over +-1.396 rad, 0.05 .. 5 m.
sensor_msgs::LaserScan simLikeScan()
{
  return laserScan(-1.39626336098f, 1.39626336098f, 0.00409061554819f, 0.05f, 5.0f, 683, 2.0f);
}

/// A Hokuyo URG-04LX as urg_node reports it: 683 beams 2 pi / 1024 apart whose angle_max lies 682.67 increments past
/// angle_min (the driver rounds the span, not the beam count).
sensor_msgs::LaserScan urgScan()
{
  const float increment = static_cast<float>(2.0 * M_PI / 1024.0), angle_min = -2.0862138f;
  sensor_msgs::LaserScan s = laserScan(angle_min, angle_min + 682.67f * increment, increment, 0.02f, 5.6f, 683, 1.5f);
  s.header.stamp.fromSec(12.5);
  return s;
}
}  // namespace

TEST(Conversions, LaserScanWithInfinityNaNAndShortBeams)
{
  sensor_msgs::LaserScan s = simLikeScan();
  s.ranges[0] = std::numeric_limits<float>::infinity();  // REP 117: no return
  s.ranges[1] = -std::numeric_limits<float>::infinity();
  s.ranges[2] = std::numeric_limits<float>::quiet_NaN();
  s.ranges[3] = 0.01f;  // below range_min
  s.ranges[4] = 0.0f;
  s.ranges[5] = 7.0f;  // above range_max
  alandr::slam::ScanFilterParams fp;
  fp.laser_min_dist = 0.1;
  fp.laser_max_dist = 30.0;
  const auto f = alandr::slam::filterScan(toRawScan(s), Pose2D(0.2, 0.0, 0.0), fp);
  ASSERT_TRUE(f.ok) << f.error;
  EXPECT_EQ(f.points_base.size(), 683u - 6u);
  EXPECT_EQ(f.dropped_inf, 2);
  EXPECT_EQ(f.dropped_nan, 1);
  EXPECT_EQ(f.dropped_nonpositive, 1);
  EXPECT_EQ(f.dropped_out_of_sensor_range, 2);
  // Beam 341 (near straight ahead): 2 m from the laser, which is 0.2 m ahead of the base.
  const double a = s.angle_min + 341 * static_cast<double>(s.angle_increment);
  EXPECT_NEAR(f.points_base[341 - 6].x(), 0.2 + 2.0 * std::cos(a), 1e-5);
  EXPECT_NEAR(f.points_base[341 - 6].y(), 2.0 * std::sin(a), 1e-5);
}

TEST(Conversions, SimulatorScanGeometryIsAccepted)
{
  sensor_msgs::LaserScan s = simLikeScan();
  s.intensities.assign(100, 1.0f);  // wrong length: ignored with a warning
  const auto f = alandr::slam::filterScan(toRawScan(s), Pose2D(), alandr::slam::ScanFilterParams());
  EXPECT_TRUE(f.ok) << f.error;
  EXPECT_EQ(f.warnings.size(), 1u);
  s.ranges.resize(600);
  EXPECT_FALSE(alandr::slam::filterScan(toRawScan(s), Pose2D(), alandr::slam::ScanFilterParams()).ok);
}

TEST(Conversions, PoseRoundTripsThroughMessages)
{
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-10.0, 10.0), a(-alandr::PI, alandr::PI);
  for (int i = 0; i < 1000; ++i)
  {
    const Pose2D p(u(rng), u(rng), a(rng));
    const Pose2D q = toPose2D(toTransformMsg(p));
    const Pose2D r = toPose2D(toPoseMsg(p));
    EXPECT_NEAR(q.x, p.x, 1e-12);
    EXPECT_NEAR(q.y, p.y, 1e-12);
    EXPECT_NEAR(alandr::angleDiff(q.theta, p.theta), 0.0, 1e-9);
    EXPECT_NEAR(alandr::angleDiff(r.theta, p.theta), 0.0, 1e-9);
  }
}

TEST(Conversions, CovarianceGoesToXYYaw)
{
  Eigen::Matrix3d c;
  c << 1, 2, 3, 2, 4, 5, 3, 5, 6;
  const auto c6 = toCovariance6(c);
  EXPECT_EQ(c6[0], 1);
  EXPECT_EQ(c6[1], 2);
  EXPECT_EQ(c6[5], 3);
  EXPECT_EQ(c6[7], 4);
  EXPECT_EQ(c6[11], 5);
  EXPECT_EQ(c6[35], 6);
  EXPECT_EQ(c6[30], 3);
}

TEST(Conversions, OccupancyGridMessage)
{
  const alandr::grid::MapLimits limits(0.1, Eigen::Vector2d(-1.0, -2.0), 8, 4);
  std::vector<float> logodds(32, 0.0f);
  logodds[5] = 2.2f;
  logodds[2] = -0.4f;
  logodds[9] = 1e-6f;
  nav_msgs::OccupancyGrid m;
  toOccupancyGridMsg(limits, logodds, m);
  EXPECT_EQ(m.info.width, 8u);
  EXPECT_EQ(m.info.height, 4u);
  EXPECT_NEAR(m.info.resolution, 0.1, 1e-7);
  EXPECT_NEAR(m.info.origin.position.x, -1.0, 1e-9);
  EXPECT_NEAR(m.info.origin.position.y, -2.0, 1e-9);
  ASSERT_EQ(m.data.size(), 32u);
  EXPECT_EQ(m.data[5], 100);
  EXPECT_EQ(m.data[9], 100);
  EXPECT_EQ(m.data[2], 0);
  EXPECT_EQ(m.data[8 + 2], -1);
}

TEST(Conversions, FrameIds)
{
  EXPECT_TRUE(isValidFrameId("base_link"));
  EXPECT_FALSE(isValidFrameId(""));
  EXPECT_FALSE(isValidFrameId("base link"));
}

TEST(Conversions, RequestedPoseIsCheckedBeforeUse)
{
  geometry_msgs::Pose p;
  p.position.x = 1.0;
  p.position.y = 2.0;
  p.position.z = 0.7;  // ignored
  p.orientation.z = 2.0 * std::sin(0.3);
  p.orientation.w = 2.0 * std::cos(0.3);  // not normalised: still yaw 0.6
  Pose2D out;
  std::string why;
  ASSERT_TRUE(toPose2DChecked(p, out, &why)) << why;
  EXPECT_NEAR(out.x, 1.0, 1e-12);
  EXPECT_NEAR(out.y, 2.0, 1e-12);
  EXPECT_NEAR(out.theta, 0.6, 1e-12);

  geometry_msgs::Pose zero = p;
  zero.orientation.z = 0.0;
  zero.orientation.w = 0.0;
  out = Pose2D(9, 9, 9);
  EXPECT_FALSE(toPose2DChecked(zero, out, &why));
  EXPECT_NE(why.find("orientation"), std::string::npos) << why;
  EXPECT_EQ(out.x, 9.0) << "output untouched on failure";

  geometry_msgs::Pose nan_pos = p;
  nan_pos.position.y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(toPose2DChecked(nan_pos, out, &why));
  EXPECT_NE(why.find("position"), std::string::npos) << why;

  geometry_msgs::Pose inf_q = p;
  inf_q.orientation.x = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(toPose2DChecked(inf_q, out));  // 'why' optional
}

TEST(RangeScanFromMsg, KeepsInfAndNaNBeamsForTheCoreToSkip)
{
  sensor_msgs::LaserScan s = urgScan();
  s.ranges[0] = std::numeric_limits<float>::infinity();
  s.ranges[1] = -std::numeric_limits<float>::infinity();
  s.ranges[2] = std::numeric_limits<float>::quiet_NaN();
  alandr::localization::RangeScan scan;
  std::string error;
  ASSERT_TRUE(rangeScanFromMsg(s, false, scan, error)) << error;
  ASSERT_EQ(scan.ranges.size(), 683u);
  EXPECT_TRUE(std::isinf(scan.ranges[0]) && scan.ranges[0] > 0);
  EXPECT_TRUE(std::isinf(scan.ranges[1]) && scan.ranges[1] < 0);
  EXPECT_TRUE(std::isnan(scan.ranges[2]));
  EXPECT_DOUBLE_EQ(scan.ranges[3], 1.5);
  EXPECT_DOUBLE_EQ(scan.stamp, 12.5);
  EXPECT_NEAR(scan.range_min, 0.02, 1e-7);
  EXPECT_NEAR(scan.range_max, 5.6, 1e-6);
}

TEST(RangeScanFromMsg, UrgScanOf683BeamsGetsOneAnglePerBeam)
{
  const sensor_msgs::LaserScan s = urgScan();
  alandr::localization::RangeScan scan, mirrored;
  std::string error;
  ASSERT_TRUE(rangeScanFromMsg(s, false, scan, error)) << error;
  ASSERT_TRUE(rangeScanFromMsg(s, true, mirrored, error)) << error;
  ASSERT_EQ(scan.angles.size(), 683u);
  for (size_t i : {size_t{0}, size_t{341}, size_t{682}})
  {
    const double expected = s.angle_min + static_cast<double>(i) * s.angle_increment;
    EXPECT_NEAR(scan.angles[i], expected, 1e-9) << i;
    EXPECT_NEAR(mirrored.angles[i], -expected, 1e-9) << i;  // a laser mounted upside down
  }
  EXPECT_LT(scan.angles[682], s.angle_max);  // angle_max lies 0.67 increments past the last beam
  EXPECT_LT(s.angle_max - scan.angles[682], s.angle_increment);
}

TEST(RangeScanFromMsg, RefusesScansWhoseLengthTheAnglesDoNotGive)
{
  alandr::localization::RangeScan scan;
  for (size_t n : {size_t{0}, size_t{1}, size_t{681}, size_t{682}, size_t{685}, size_t{1366}})
  {
    sensor_msgs::LaserScan s = urgScan();
    s.ranges.assign(n, 1.0f);
    std::string error;
    EXPECT_FALSE(rangeScanFromMsg(s, false, scan, error)) << n;
    EXPECT_NE(error.find("scan has " + std::to_string(n) + " ranges, its angles give 684"), std::string::npos)
        << n << ": " << error;
  }
  for (size_t n : {size_t{683}, size_t{684}})  // n - 1 within one increment of the 682.67 increments spanned
  {
    sensor_msgs::LaserScan s = urgScan();
    s.ranges.assign(n, 1.0f);
    std::string error;
    EXPECT_TRUE(rangeScanFromMsg(s, false, scan, error)) << n << ": " << error;
  }
}

TEST(RangeScanFromMsg, RefusesZeroOrNonFiniteAngles)
{
  alandr::localization::RangeScan scan;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 4; ++k)
  {
    sensor_msgs::LaserScan s = urgScan();
    if (k == 0)
      s.angle_increment = 0.0f;
    else if (k == 1)
      s.angle_increment = nan;
    else if (k == 2)
      s.angle_min = -inf;
    else
      s.angle_max = nan;
    std::string error;
    EXPECT_FALSE(rangeScanFromMsg(s, false, scan, error)) << k;
    EXPECT_NE(error.find("non-finite or zero angles"), std::string::npos) << k << ": " << error;
  }
}

TEST(OccupancyMapMsg, RoundTripsAndRefusesAWrongDataSize)
{
  alandr::maps::OccupancyMap map;
  map.width = 3;
  map.height = 2;
  map.resolution = 0.05;
  map.origin = Pose2D(-1.0, 2.0, 0.5);
  map.data = {-1, 0, 100, 50, 0, -1};
  const nav_msgs::OccupancyGrid msg = occupancyMapToMsg(map);
  alandr::maps::OccupancyMap back;
  std::string error;
  ASSERT_TRUE(occupancyMapFromMsg(msg, back, error)) << error;
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_NEAR(back.resolution, 0.05, 1e-7);
  EXPECT_NEAR(back.origin.theta, 0.5, 1e-9);
  EXPECT_EQ(back.data, map.data);
  nav_msgs::OccupancyGrid bad = msg;
  bad.data.pop_back();
  EXPECT_FALSE(occupancyMapFromMsg(bad, back, error));
  EXPECT_NE(error.find("map data has 5 cells, width * height = 6"), std::string::npos) << error;
  bad = msg;
  bad.info.width = 0;
  EXPECT_FALSE(occupancyMapFromMsg(bad, back, error));
  EXPECT_NE(error.find("empty map"), std::string::npos) << error;
}
