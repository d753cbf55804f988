// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/localization_conversions.h"

#include <cmath>

namespace alandr
{
namespace nodes
{
double yawOf(const geometry_msgs::Quaternion& q)
{
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

geometry_msgs::Quaternion quaternionFromYaw(double yaw)
{
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2.0);
  q.w = std::cos(yaw / 2.0);
  return q;
}

Pose2D poseFromMsg(const geometry_msgs::Pose& pose)
{
  return Pose2D(pose.position.x, pose.position.y, yawOf(pose.orientation));
}

geometry_msgs::Pose poseToMsg(const Pose2D& pose)
{
  geometry_msgs::Pose msg;
  msg.position.x = pose.x;
  msg.position.y = pose.y;
  msg.orientation = quaternionFromYaw(pose.theta);
  return msg;
}

Pose2D poseFromTransform(const geometry_msgs::Transform& transform)
{
  return Pose2D(transform.translation.x, transform.translation.y, yawOf(transform.rotation));
}

geometry_msgs::Transform transformFromPose(const Pose2D& pose)
{
  geometry_msgs::Transform t;
  t.translation.x = pose.x;
  t.translation.y = pose.y;
  t.rotation = quaternionFromYaw(pose.theta);
  return t;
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
  map.origin = poseFromMsg(msg.info.origin);
  map.data.assign(msg.data.begin(), msg.data.end());
  return true;
}

nav_msgs::OccupancyGrid occupancyMapToMsg(const maps::OccupancyMap& map)
{
  nav_msgs::OccupancyGrid msg;
  msg.info.width = static_cast<uint32_t>(map.width);
  msg.info.height = static_cast<uint32_t>(map.height);
  msg.info.resolution = static_cast<float>(map.resolution);
  msg.info.origin = poseToMsg(map.origin);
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
