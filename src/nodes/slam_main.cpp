// SPDX-License-Identifier: BSD-3-Clause
// slam_node entry point (its ROS API: docs/ros_api.md#slam_node).
#include <ros/ros.h>

#include <stdexcept>

#include "alandr/nodes/slam_node.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "slam_node");
  ros::NodeHandle nh, pnh("~");
  try
  {
    alandr::nodes::SlamNode node(nh, pnh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL_STREAM("slam_node: " << e.what());
    return 1;
  }
  return 0;
}
