// SPDX-License-Identifier: BSD-3-Clause
// localizer_node: AMCL-like localiser (see alandr/nodes/localizer_node.h for topics, services and parameters).
#include <ros/ros.h>

#include "alandr/nodes/localizer_node.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "localizer_node");
  alandr::nodes::LocalizerNode node(ros::NodeHandle(), ros::NodeHandle("~"));
  ros::spin();
  return 0;
}
