// SPDX-License-Identifier: BSD-3-Clause
// slam_node: ROS wrapper of alandr::slam::GraphSlam (the Hector-style front end, with loop closure when submaps are
// on), a drop-in for hector_mapping (same parameter names/topics).
// Its topics, services, tf and parameters: docs/ros_api.md#slam_node; behaviour: docs/slam.md.
#ifndef ALANDR_NODES_SLAM_NODE_H
#define ALANDR_NODES_SLAM_NODE_H

#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <message_filters/subscriber.h>
#include <nav_msgs/GetMap.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/String.h>
#include <std_srvs/SetBool.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/message_filter.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "alandr/ResetMapping.h"
#include "alandr/common/scan_clock.h"
#include "alandr/common/throttle.h"
#include "alandr/slam/graph_slam.h"

namespace alandr
{
namespace nodes
{
struct SlamNodeParams
{
  std::string base_frame = "base_link";
  std::string map_frame = "map";
  std::string odom_frame = "odom";
  std::string world_frame = "world";
  std::string scan_topic = "scan";
  bool pub_map_odom_transform = true;
  bool pub_world_map_transform = true;
  bool use_tf_scan_transformation = true;
  bool use_tf_pose_start_estimate = false;
  int scan_subscriber_queue_size = 5;
  bool output_timing = false;
  bool advertise_map_service = true;
  double map_pub_period = 2.0;
  double laser_z_min_value = -1.0;
  double laser_z_max_value = 1.0;
  double tf_timeout = 0.2;
};

class SlamNode
{
public:
  /// Reads parameters from 'pnh' (private), sets up topics, services and tf. Throws std::invalid_argument on a bad
  /// parameter (the message names it).
  SlamNode(ros::NodeHandle& nh, ros::NodeHandle& pnh);

  SlamNode(const SlamNode&) = delete;
  SlamNode& operator=(const SlamNode&) = delete;

private:
  void readParams(ros::NodeHandle& pnh);
  void scanCallback(const sensor_msgs::LaserScan::ConstPtr& scan);
  // The steps of scanCallback, in its order; each one that drops the scan says why in a throttled warning.
  /// True (drop the scan) when it is not newer than the last one taken, or than the last restart (a view from before
  /// it), and the clock did not go back.
  bool isStale(const ros::Time& stamp, const ros::Time& now, double wall);
  /// The laser frame in base_frame at the scan stamp; false (drop the scan) when tf has none or its z lies outside
  /// [laser_z_min_value, laser_z_max_value].
  bool laserInBase(const sensor_msgs::LaserScan& scan, double wall, Pose2D& out);
  /// The scan's points in base_frame; not ok when the scan is unusable.
  slam::FilteredScan filteredScan(const sensor_msgs::LaserScan& scan, const Pose2D& laser_in_base, double wall);
  /// Fills the odometry prior of 'in' from tf (the latest odom_frame -> base_frame when there is none at 'stamp').
  /// Returns the child frame of the map transform to publish: odom_frame, or base_frame when no odometry exists.
  std::string lookupOdometry(const ros::Time& stamp, double wall, slam::ScanInput& in);
  /// The core update and what its result asks of the node (logging; on a time jump, clearing tf).
  slam::SlamUpdateResult updateSlam(const slam::ScanInput& in, double wall);
  void recordTiming(const std::chrono::steady_clock::time_point& t_start, slam::UpdateStatus status);
  void scanDropped(const sensor_msgs::LaserScan::ConstPtr& scan, tf2_ros::filter_failure_reasons::FilterFailureReason);
  void publishMap(const ros::TimerEvent&);
  void fillMap(nav_msgs::OccupancyGrid& msg);
  void publishPose(const ros::Time& stamp, const std::string& odom_child);
  void restartAt(const Pose2D& pose, const std::string& why);
  bool poseInMap(const geometry_msgs::PoseWithCovarianceStamped& msg, Pose2D& out);
  void initialPoseCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg);
  void sysCommandCallback(const std_msgs::String::ConstPtr& msg);
  bool mapService(nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& res);
  bool resetService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool pauseService(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);
  bool restartService(alandr::ResetMapping::Request& req, alandr::ResetMapping::Response& res);
  /// Restart at the default start pose: ~initial_pose, or (use_tf_pose_start_estimate) tf at the next scan.
  void restartAtDefault(const std::string& why);
  /// use_tf_pose_start_estimate: puts the start pose from tf map_frame -> base_frame into the core. False (scan
  /// to be dropped, throttled warning) while that transform is unavailable.
  bool startFromTf(const ros::Time& stamp, double wall);

  SlamNodeParams node_params_;
  slam::SlamParams slam_params_;
  std::unique_ptr<slam::GraphSlam> slam_;
  std::mutex mutex_;  ///< guards slam_ between the scan callback and services (single-threaded spinner: cheap)

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  message_filters::Subscriber<sensor_msgs::LaserScan> scan_sub_;
  std::unique_ptr<tf2_ros::MessageFilter<sensor_msgs::LaserScan>> scan_filter_;

  ros::Publisher map_pub_, map_metadata_pub_, pose_pub_, pose_cov_pub_;
  ros::Subscriber initial_pose_sub_, syscommand_sub_;
  ros::ServiceServer map_srv_, reset_srv_, pause_srv_, restart_srv_;
  ros::Timer map_timer_;

  Throttle tf_warn_{5.0};
  Throttle scan_warn_{5.0};
  Throttle odom_warn_{10.0};
  Throttle start_warn_{5.0};
  bool start_from_tf_ = false;  ///< the next scan takes its start pose from tf (use_tf_pose_start_estimate)
  bool have_map_ = false;
  bool odom_seen_ = false;
  bool waiting_for_odom_ = true;  ///< the scan filter also waits for odom_frame until it proves absent
  Pose2D T_odom_base_;
  bool have_odom_pose_ = false;
  int scans_ = 0;
  double time_sum_ms_ = 0.0;
  /// Stamp of the last scan handed to the core and the clock then: a scan older than that one while the clock
  /// has not gone back is stale (released late by the tf filter) and dropped; when the clock itself goes back (a
  /// looping bag) the scan goes to the core, which resets.
  ScanClock<ros::Time> scan_clock_;
};
}  // namespace nodes
}  // namespace alandr

#endif  // ALANDR_NODES_SLAM_NODE_H
