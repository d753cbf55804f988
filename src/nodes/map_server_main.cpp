// SPDX-License-Identifier: BSD-3-Clause
// map_server: serves a map_server YAML + PGM map file, as ROS 1 map_server does.
//
//   rosrun alandr map_server MAP.yaml        (or ~yaml_filename when no argument is given)
// Topics, services and parameters: docs/ros_api.md#map_server.
// A missing, truncated or inconsistent file is reported with the file and the field, and the node exits 1; so is a
// malformed ~world_to_map.
#include <cmath>
#include <string>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/GetMap.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include "alandr/maps/map_file.h"
#include "alandr/nodes/conversions.h"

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

  std::string world_frame;
  private_nh.param("world_frame", world_frame, world_frame);
  tf2_ros::StaticTransformBroadcaster static_broadcaster;
  if (!world_frame.empty())
  {
    std::vector<double> pose{0.0, 0.0, 0.0};
    if (private_nh.hasParam("world_to_map") &&
        (!private_nh.getParam("world_to_map", pose) || pose.size() != 3 || !std::isfinite(pose[0]) ||
         !std::isfinite(pose[1]) || !std::isfinite(pose[2])))
    {
      ROS_ERROR("map_server: ~world_to_map must be a list of 3 finite numbers [x, y, yaw] (m, m, rad)");
      return 1;
    }
    geometry_msgs::TransformStamped t;
    t.header.stamp = response.map.header.stamp;
    t.header.frame_id = world_frame;
    t.child_frame_id = frame_id;
    t.transform.translation.x = pose[0];
    t.transform.translation.y = pose[1];
    t.transform.rotation.z = std::sin(pose[2] / 2.0);
    t.transform.rotation.w = std::cos(pose[2] / 2.0);
    static_broadcaster.sendTransform(t);
    ROS_INFO("map_server: static tf %s -> %s (%.3f, %.3f, %.3f rad)", world_frame.c_str(), frame_id.c_str(), pose[0],
             pose[1], pose[2]);
  }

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
