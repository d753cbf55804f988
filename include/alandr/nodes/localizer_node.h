// SPDX-License-Identifier: BSD-3-Clause
// localizer_node: the AMCL-like localiser (alandr::localization::Localizer) as a ROS node, a drop-in for ROS 1 amcl
// with its names: an amcl launch file with type="amcl" swapped for pkg="alandr" type="localizer_node" works.
// Its topics, services, tf and parameters: docs/ros_api.md#localizer_node; behaviour: docs/localization.md.
#ifndef ALANDR_NODES_LOCALIZER_NODE_H
#define ALANDR_NODES_LOCALIZER_NODE_H

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <message_filters/subscriber.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/message_filter.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "alandr/common/scan_clock.h"
#include "alandr/common/throttle.h"
#include "alandr/localization/localizer.h"

namespace alandr
{
namespace nodes
{
class LocalizerNode
{
public:
  LocalizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~LocalizerNode();
  LocalizerNode(const LocalizerNode&) = delete;
  LocalizerNode& operator=(const LocalizerNode&) = delete;

private:
  struct LaserMount
  {
    Pose2D pose;  // laser in base_link
    bool upside_down = false;
  };

  void readParameters();
  void requestMap();
  void mapReceived(const nav_msgs::OccupancyGridConstPtr& msg);
  void handleMap(const nav_msgs::OccupancyGrid& msg);
  void scanReceived(const sensor_msgs::LaserScanConstPtr& msg);
  void initialPoseReceived(const geometry_msgs::PoseWithCovarianceStampedConstPtr& msg);
  bool globalLocalization(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool nomotionUpdate(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool laserMount(const std::string& frame, LaserMount& mount);
  void publishEstimate(const ros::Time& stamp);
  void publishTransform(const ros::Time& stamp);
  void savePose(const ros::WallTimerEvent& event);

  ros::NodeHandle nh_, private_nh_;
  std::string base_frame_id_ = "base_link";
  std::string odom_frame_id_ = "odom";
  std::string global_frame_id_ = "map";
  Pose2D initial_pose_;
  Eigen::Matrix3d initial_cov_ = Eigen::Matrix3d::Zero();
  double transform_tolerance_ = 0.1;
  bool use_map_topic_ = false;
  bool first_map_only_ = false;
  bool tf_broadcast_ = true;
  double save_pose_rate_ = 0.5;
  int random_seed_ = 42;
  localization::LocalizerParams params_;

  std::mutex mutex_;
  std::unique_ptr<localization::Localizer> localizer_;
  bool have_map_ = false;
  bool have_estimate_ = false;
  ScanClock<ros::Time> scan_clock_;  // stale scans are dropped; only the clock going back clears the tf buffer
  Throttle stale_warn_{5.0};
  std::map<std::string, LaserMount> mounts_;

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  std::unique_ptr<message_filters::Subscriber<sensor_msgs::LaserScan>> scan_sub_;
  std::unique_ptr<tf2_ros::MessageFilter<sensor_msgs::LaserScan>> scan_filter_;
  ros::Subscriber map_sub_, initial_pose_sub_;
  ros::Publisher pose_pub_, cloud_pub_;
  ros::ServiceServer global_srv_, nomotion_srv_;
  ros::WallTimer save_timer_;
};
}  // namespace nodes
}  // namespace alandr

#endif  // ALANDR_NODES_LOCALIZER_NODE_H
