// SPDX-License-Identifier: BSD-3-Clause
// map_saver: saves the first map received as map_server YAML + PGM, as ROS 1 map_saver does, then exits.
//
//   rosrun alandr map_saver [-f NAME] [--occ PERCENT] [--free PERCENT] [map:=TOPIC]
// Exits 0 once saved, 1 on a write error or bad arguments. Topics and file format: docs/ros_api.md#map_saver.
#include <cstdlib>
#include <string>

#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>

#include "alandr/maps/map_file.h"
#include "alandr/nodes/conversions.h"

namespace
{
int usage(const std::string& error)
{
  ROS_ERROR("map_saver: %s\nusage: map_saver [-f NAME] [--occ PERCENT] [--free PERCENT] [map:=TOPIC]", error.c_str());
  return 1;
}
}  // namespace

int main(int argc, char** argv)
{
  ros::init(argc, argv, "map_saver");
  std::string name = "map";
  alandr::maps::SaveThresholds thresholds;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if ((arg == "-f" || arg == "--occ" || arg == "--free") && i + 1 < argc)
    {
      const std::string value = argv[++i];
      if (arg == "-f")
      {
        name = value;
        continue;
      }
      char* end = nullptr;
      const long v = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || v < 0 || v > 100)
      {
        return usage(arg + " needs a percentage 0..100, got '" + value + "'");
      }
      (arg == "--occ" ? thresholds.occupied : thresholds.free) = static_cast<int>(v);
    }
    else if (arg == "-h" || arg == "--help")
    {
      return usage("help");
    }
    else
    {
      return usage("unknown or incomplete argument '" + arg + "'");
    }
  }
  if (thresholds.free >= thresholds.occupied)
  {
    return usage("--free must be below --occ");
  }
  ros::NodeHandle nh;
  int status = -1;
  ros::Subscriber sub = nh.subscribe<nav_msgs::OccupancyGrid>(
      "map", 1,
      [&](const nav_msgs::OccupancyGridConstPtr& msg)
      {
        if (status >= 0)
        {
          return;
        }
        alandr::maps::OccupancyMap map;
        std::string error;
        if (!alandr::nodes::occupancyMapFromMsg(*msg, map, error))
        {
          ROS_ERROR("map_saver: received an unusable map: %s", error.c_str());
          status = 1;
          return;
        }
        try
        {
          const std::string yaml = alandr::maps::saveMap(map, name, thresholds);
          ROS_INFO("map_saver: saved a %d x %d map at %.3f m/cell to %s and %s.pgm", map.width, map.height,
                   map.resolution, yaml.c_str(), name.c_str());
          status = 0;
        }
        catch (const alandr::maps::MapFileError& e)
        {
          ROS_ERROR("map_saver: %s", e.what());
          status = 1;
        }
      });
  ROS_INFO("map_saver: waiting for the map on %s", sub.getTopic().c_str());
  while (ros::ok() && status < 0)
  {
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
  return status < 0 ? 1 : status;
}
