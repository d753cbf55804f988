// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/localization_conversions.h"

#include <cmath>

namespace alandr
{
namespace nodes
{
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
