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

void toOccupancyGridMsg(const grid::MapLimits& limits, const std::vector<float>& logodds, nav_msgs::OccupancyGrid& msg)
{
  msg.info.resolution = static_cast<float>(limits.resolution());
  msg.info.width = static_cast<uint32_t>(limits.sizeX());
  msg.info.height = static_cast<uint32_t>(limits.sizeY());
  msg.info.origin = toPoseMsg(Pose2D(limits.origin().x(), limits.origin().y(), 0.0));
  msg.data.resize(logodds.size());
  for (size_t k = 0; k < logodds.size(); ++k)
  {
    const float l = logodds[k];
    msg.data[k] = static_cast<int8_t>(l == 0.0f ? -1 : (l > 0.0f ? 100 : 0));
  }
}

bool isValidFrameId(const std::string& frame)
{
  return !frame.empty() && frame.find(' ') == std::string::npos;
}

bool occupancyMapFromMsg(const nav_msgs::OccupancyGrid& msg, maps::OccupancyMap& map, std::string& error)
{
  const size_t cells = static_cast<size_t>(msg.info.width) * msg.info.height;
  if (msg.info.width == 0 || msg.info.height == 0 || !(msg.info.resolution > 0.0f))
  {
    error = "empty map (" + std::to_string(msg.info.width) + " x " + std::to_string(msg.info.height) + ", resolution " +
            std::to_string(msg.info.resolution) + ")";
    return false;
  }
  if (msg.data.size() != cells)
  {
    error = "map data has " + std::to_string(msg.data.size()) + " cells, width * height = " + std::to_string(cells);
    return false;
  }
  map.width = static_cast<int>(msg.info.width);
  map.height = static_cast<int>(msg.info.height);
  map.resolution = msg.info.resolution;
  map.origin = toPose2D(msg.info.origin);
  map.data.assign(msg.data.begin(), msg.data.end());
  return true;
}

nav_msgs::OccupancyGrid occupancyMapToMsg(const maps::OccupancyMap& map)
{
  nav_msgs::OccupancyGrid msg;
  msg.info.width = static_cast<uint32_t>(map.width);
  msg.info.height = static_cast<uint32_t>(map.height);
  msg.info.resolution = static_cast<float>(map.resolution);
  msg.info.origin = toPoseMsg(map.origin);
  msg.data.assign(map.data.begin(), map.data.end());
  return msg;
}

bool rangeScanFromMsg(const sensor_msgs::LaserScan& msg, bool upside_down, localization::RangeScan& scan,
                      std::string& error)
{
  if (!std::isfinite(msg.angle_increment) || msg.angle_increment == 0.0f || !std::isfinite(msg.angle_min) ||
      !std::isfinite(msg.angle_max))
  {
    error = "scan with non-finite or zero angles (angle_min " + std::to_string(msg.angle_min) + ", angle_max " +
            std::to_string(msg.angle_max) + ", angle_increment " + std::to_string(msg.angle_increment) + ")";
    return false;
  }
  // Drivers disagree on whether angle_max is the last beam's angle (the URG-04LX's 683 beams span 682.67
  // increments), so any count within one increment of the span is accepted; anything else is a wrong-length scan.
  const double span = (static_cast<double>(msg.angle_max) - msg.angle_min) / msg.angle_increment;
  if (msg.ranges.empty() || std::abs(static_cast<double>(msg.ranges.size()) - 1.0 - span) >= 1.0)
  {
    error = "scan has " + std::to_string(msg.ranges.size()) + " ranges, its angles give " +
            std::to_string(std::lround(span) + 1);
    return false;
  }
  scan.stamp = msg.header.stamp.toSec();
  scan.range_min = msg.range_min;
  scan.range_max = msg.range_max;
  scan.ranges.resize(msg.ranges.size());
  scan.angles.resize(msg.ranges.size());
  for (size_t i = 0; i < msg.ranges.size(); ++i)
  {
    scan.ranges[i] = msg.ranges[i];
    const double a = msg.angle_min + static_cast<double>(i) * msg.angle_increment;
    scan.angles[i] = upside_down ? -a : a;
  }
  return true;
}
}  // namespace nodes
}  // namespace alandr
