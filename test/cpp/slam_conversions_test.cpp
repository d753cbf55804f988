// SPDX-License-Identifier: BSD-3-Clause
// LaserScan -> filtered points with inf / NaN / below range_min beams (as cartographer_ros'
// LaserScanToPointCloudWithInfinityAndNaN), pose/transform/covariance/occupancy message conversions. No ROS master.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "alandr/nodes/conversions.h"

using alandr::Pose2D;
using namespace alandr::nodes;

namespace
{
sensor_msgs::LaserScan simLikeScan()
{
  // The simulator's Hokuyo (DESIGN.md): 683 beams over +-1.396 rad, 0.05 .. 5 m.
  sensor_msgs::LaserScan s;
  s.header.frame_id = "laser";
  s.angle_min = -1.39626336098f;
  s.angle_max = 1.39626336098f;
  s.angle_increment = 0.00409061554819f;
  s.range_min = 0.05f;
  s.range_max = 5.0f;
  s.ranges.assign(683, 2.0f);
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
  alandr::grid::OccupancyGrid g(alandr::grid::MapLimits(0.1, Eigen::Vector2d(-1.0, -2.0), 8, 4),
                                alandr::grid::OccupancyGridParams());
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(5.5, 0.5), true);
  nav_msgs::OccupancyGrid m;
  toOccupancyGridMsg(g, m);
  EXPECT_EQ(m.info.width, 8u);
  EXPECT_EQ(m.info.height, 4u);
  EXPECT_NEAR(m.info.origin.position.x, -1.0, 1e-9);
  EXPECT_NEAR(m.info.origin.position.y, -2.0, 1e-9);
  ASSERT_EQ(m.data.size(), 32u);
  EXPECT_EQ(m.data[5], 100);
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
