// SPDX-License-Identifier: BSD-3-Clause
// map_server: serves a map_server YAML + PGM map file, as ROS 1 map_server does.
//
//   rosrun alandr map_server MAP.yaml        (or ~yaml_filename when no argument is given)
// Publishes: map (nav_msgs/OccupancyGrid, latched), map_metadata (nav_msgs/MapMetaData, latched)
// Services:  static_map (nav_msgs/GetMap)
// Parameters: ~frame_id (string, "map"): the map's frame.
// A missing, truncated or inconsistent file is reported with the file and the field, and the node exits 1.
#include <string>

#include <nav_msgs/GetMap.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>

#include "alandr/maps/map_file.h"
#include "alandr/nodes/localization_conversions.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "map_server");
  ros::NodeHandle nh, private_nh("~");
  std::string path, frame_id = "map";
  private_nh.param("frame_id", frame_id, frame_id);
  private_nh.param("yaml_filename", path, path);
  if (argc > 1)
  {
    path = argv[1];
  }
  if (path.empty())
  {
    ROS_ERROR("usage: map_server MAP.yaml (or set ~yaml_filename)");
    return 1;
  }
  nav_msgs::GetMap::Response response;
  try
  {
    response.map = alandr::nodes::occupancyMapToMsg(alandr::maps::loadMap(path));
  }
  catch (const alandr::maps::MapFileError& e)
  {
    ROS_ERROR("map_server: %s", e.what());
    return 1;
  }
  response.map.header.frame_id = frame_id;
  response.map.header.stamp = ros::Time::now();
  response.map.info.map_load_time = response.map.header.stamp;
  ROS_INFO("map_server: read a %u x %u map at %.3f m/cell from %s", response.map.info.width, response.map.info.height,
           response.map.info.resolution, path.c_str());

  ros::Publisher map_pub = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
  ros::Publisher meta_pub = nh.advertise<nav_msgs::MapMetaData>("map_metadata", 1, true);
  map_pub.publish(response.map);
  meta_pub.publish(response.map.info);
  ros::ServiceServer service = nh.advertiseService<nav_msgs::GetMap::Request, nav_msgs::GetMap::Response>(
      "static_map",
      [&response](nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& res)
      {
        res = response;
        return true;
      });
  ros::spin();
  return 0;
}
