// SPDX-License-Identifier: BSD-3-Clause
// localizer_node: the AMCL-like localiser (alandr::localization::Localizer) as a ROS node, a drop-in for ROS 1 amcl
// with its names: an amcl launch file with type="amcl" swapped for pkg="alandr" type="localizer_node" works.
//
// Subscribes:
//   scan (sensor_msgs/LaserScan)      through a tf2 MessageFilter that waits for odom_frame_id <- laser at the stamp
//   map (nav_msgs/OccupancyGrid)      when ~use_map_topic; otherwise the static_map service (nav_msgs/GetMap) is called
//   initialpose (geometry_msgs/PoseWithCovarianceStamped)  in global_frame_id: restarts the filter there
// Publishes:
//   amcl_pose (geometry_msgs/PoseWithCovarianceStamped, latched)  after every filter update
//   particlecloud (geometry_msgs/PoseArray, latched)              after every filter update
//   tf global_frame_id -> odom_frame_id                           with every scan, stamped scan time +
//                                                                 transform_tolerance (when ~tf_broadcast)
// Services:
//   global_localization (std_srvs/Empty)       particles uniform over the map's free cells
//   request_nomotion_update (std_srvs/Empty)   the next scan updates the filter without motion
// Parameters (~, amcl's names; defaults of the filter/laser/odometry ones are those of LocalizerParams):
//   base_frame_id "base_link", odom_frame_id "odom", global_frame_id "map"
//   initial_pose_x/y/a 0 (m, m, rad), initial_cov_xx/yy 0.25 (m^2), initial_cov_aa (pi/12)^2 (rad^2)
//   transform_tolerance 0.1 (s), use_map_topic false, first_map_only false, tf_broadcast true,
//   save_pose_rate 0.5 (Hz: writes the estimate back to ~initial_pose_* / ~initial_cov_*; <= 0 off),
//   random_seed 42 (not in amcl: the filter's std::mt19937 seed),
//   min_particles, max_particles, kld_err, kld_z, update_min_d (m), update_min_a (rad), resample_interval,
//   recovery_alpha_slow, recovery_alpha_fast, laser_model_type (likelihood_field | likelihood_field_prob),
//   laser_max_beams, laser_z_hit, laser_z_rand, laser_sigma_hit (m), laser_likelihood_max_dist (m),
//   laser_min_range (m, <= 0: the scan's), laser_max_range (m, <= 0: the scan's), odom_alpha1..4,
//   laser_likelihood_interpolate (true; not in amcl: bilinear lookup of the likelihood field),
//   laser_sigma_hit_max (m, -1 = off; not in amcl: annealing bound, see localization/localizer.h),
//   resample_min_ess (0 = off; not in amcl: resample only below this fraction of effective particles).
//   odom_model_type "diff" (only "diff" and "diff-corrected" are accepted; both use the book's model).
// tf used: odom_frame_id -> base_frame_id at each scan's stamp, base_frame_id -> the scan's frame.
// A scan not newer than the last one used is dropped (throttled warning), unless the clock itself went back
// (ros::Time::now() earlier than at the last scan: a looping bag), which clears the tf buffer (common/scan_clock.h).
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
