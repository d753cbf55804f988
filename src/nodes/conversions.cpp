// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/conversions.h"

#include <cmath>
#include <sstream>

namespace alandr
{
namespace nodes
{
slam::RawScan toRawScan(const sensor_msgs::LaserScan& scan)
{
  slam::RawScan r;
  r.angle_min = scan.angle_min;
  r.angle_max = scan.angle_max;
  r.angle_increment = scan.angle_increment;
  r.range_min = scan.range_min;
  r.range_max = scan.range_max;
  r.ranges = scan.ranges;
  r.intensities_size = scan.intensities.size();
  return r;
}

double yawOf(double qx, double qy, double qz, double qw)
{
  return std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
}

Pose2D toPose2D(const geometry_msgs::Transform& t)
{
  return Pose2D(t.translation.x, t.translation.y, yawOf(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w));
}

Pose2D toPose2D(const geometry_msgs::Pose& p)
{
  return Pose2D(p.position.x, p.position.y, yawOf(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w));
}

bool toPose2DChecked(const geometry_msgs::Pose& p, Pose2D& out, std::string* why)
{
  const auto& q = p.orientation;
  const double qn = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  std::ostringstream ss;
  if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y))
  {
    ss << "position (" << p.position.x << ", " << p.position.y << ") is not finite";
  }
  else if (!std::isfinite(qn) || qn < 1e-12)
  {
    ss << "orientation (" << q.x << ", " << q.y << ", " << q.z << ", " << q.w << ") is not a rotation";
  }
  else
  {
    const double n = std::sqrt(qn);  // yawOf() assumes a unit quaternion
    out = Pose2D(p.position.x, p.position.y, yawOf(q.x / n, q.y / n, q.z / n, q.w / n));
    return true;
  }
  if (why)
  {
    *why = ss.str();
  }
  return false;
}

geometry_msgs::Transform toTransformMsg(const Pose2D& p)
{
  geometry_msgs::Transform t;
  t.translation.x = p.x;
  t.translation.y = p.y;
  t.translation.z = 0.0;
  t.rotation.x = 0.0;
  t.rotation.y = 0.0;
  t.rotation.z = std::sin(0.5 * p.theta);
  t.rotation.w = std::cos(0.5 * p.theta);
  return t;
}

geometry_msgs::Pose toPoseMsg(const Pose2D& p)
{
  geometry_msgs::Pose m;
  m.position.x = p.x;
  m.position.y = p.y;
  m.orientation.z = std::sin(0.5 * p.theta);
  m.orientation.w = std::cos(0.5 * p.theta);
  return m;
}

std::array<double, 36> toCovariance6(const Eigen::Matrix3d& c)
{
  std::array<double, 36> out{};
  const int idx[3] = {0, 1, 5};  // x, y, yaw in (x, y, z, roll, pitch, yaw)
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      out[static_cast<size_t>(idx[i] * 6 + idx[j])] = c(i, j);
    }
  }
  out[2 * 6 + 2] = 1e6;
  out[3 * 6 + 3] = 1e6;
  out[4 * 6 + 4] = 1e6;
  return out;
}

void toOccupancyGridMsg(const grid::OccupancyGrid& grid, nav_msgs::OccupancyGrid& msg)
{
  const auto& lim = grid.limits();
  msg.info.resolution = static_cast<float>(lim.resolution());
  msg.info.width = static_cast<uint32_t>(lim.sizeX());
  msg.info.height = static_cast<uint32_t>(lim.sizeY());
  msg.info.origin = toPoseMsg(Pose2D(lim.origin().x(), lim.origin().y(), 0.0));
  const std::vector<int8_t> v = grid.toOccupancyValues();
  msg.data.assign(v.begin(), v.end());
}

bool isValidFrameId(const std::string& frame)
{
  return !frame.empty() && frame.find(' ') == std::string::npos;
}
}  // namespace nodes
}  // namespace alandr
