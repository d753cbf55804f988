// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/localizer_node.h"

#include <cmath>

#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/GetMap.h>
#include <tf2/LinearMath/Matrix3x3.h>
#include <tf2/LinearMath/Quaternion.h>

#include "alandr/nodes/conversions.h"

namespace alandr
{
namespace nodes
{
namespace
{
std::string stripSlash(const std::string& frame)
{
  return !frame.empty() && frame[0] == '/' ? frame.substr(1) : frame;
}
}  // namespace

LocalizerNode::LocalizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(nh), private_nh_(private_nh), tf_listener_(tf_buffer_)
{
  readParameters();
  pose_pub_ = nh_.advertise<geometry_msgs::PoseWithCovarianceStamped>("amcl_pose", 2, true);
  cloud_pub_ = nh_.advertise<geometry_msgs::PoseArray>("particlecloud", 2, true);
  global_srv_ = nh_.advertiseService("global_localization", &LocalizerNode::globalLocalization, this);
  nomotion_srv_ = nh_.advertiseService("request_nomotion_update", &LocalizerNode::nomotionUpdate, this);
  initial_pose_sub_ = nh_.subscribe("initialpose", 2, &LocalizerNode::initialPoseReceived, this);

  scan_sub_ = std::make_unique<message_filters::Subscriber<sensor_msgs::LaserScan>>(nh_, "scan", 100);
  scan_filter_ = std::make_unique<tf2_ros::MessageFilter<sensor_msgs::LaserScan>>(*scan_sub_, tf_buffer_,
                                                                                  odom_frame_id_, 100, nh_);
  scan_filter_->registerCallback([this](const sensor_msgs::LaserScanConstPtr& msg) { scanReceived(msg); });

  if (use_map_topic_)
  {
    map_sub_ = nh_.subscribe("map", 1, &LocalizerNode::mapReceived, this);
    ROS_INFO("localizer: waiting for a map on %s", map_sub_.getTopic().c_str());
  }
  else
  {
    requestMap();
  }
  if (save_pose_rate_ > 0.0)
  {
    save_timer_ = nh_.createWallTimer(ros::WallDuration(1.0 / save_pose_rate_), &LocalizerNode::savePose, this);
  }
}

LocalizerNode::~LocalizerNode() = default;

void LocalizerNode::readParameters()
{
  private_nh_.param("base_frame_id", base_frame_id_, base_frame_id_);
  private_nh_.param("odom_frame_id", odom_frame_id_, odom_frame_id_);
  private_nh_.param("global_frame_id", global_frame_id_, global_frame_id_);
  base_frame_id_ = stripSlash(base_frame_id_);
  odom_frame_id_ = stripSlash(odom_frame_id_);
  global_frame_id_ = stripSlash(global_frame_id_);
  private_nh_.param("initial_pose_x", initial_pose_.x, 0.0);
  private_nh_.param("initial_pose_y", initial_pose_.y, 0.0);
  private_nh_.param("initial_pose_a", initial_pose_.theta, 0.0);
  double cov_xx, cov_yy, cov_aa;
  private_nh_.param("initial_cov_xx", cov_xx, 0.5 * 0.5);
  private_nh_.param("initial_cov_yy", cov_yy, 0.5 * 0.5);
  private_nh_.param("initial_cov_aa", cov_aa, (PI / 12.0) * (PI / 12.0));
  initial_cov_ = Eigen::Vector3d(cov_xx, cov_yy, cov_aa).asDiagonal();
  private_nh_.param("transform_tolerance", transform_tolerance_, transform_tolerance_);
  private_nh_.param("use_map_topic", use_map_topic_, use_map_topic_);
  private_nh_.param("first_map_only", first_map_only_, first_map_only_);
  private_nh_.param("tf_broadcast", tf_broadcast_, tf_broadcast_);
  private_nh_.param("save_pose_rate", save_pose_rate_, save_pose_rate_);
  private_nh_.param("random_seed", random_seed_, random_seed_);

  localization::LocalizerParams& p = params_;
  private_nh_.param("min_particles", p.min_particles, p.min_particles);
  private_nh_.param("max_particles", p.max_particles, p.max_particles);
  private_nh_.param("kld_err", p.kld_err, p.kld_err);
  private_nh_.param("kld_z", p.kld_z, p.kld_z);
  private_nh_.param("update_min_d", p.update_min_d, p.update_min_d);
  private_nh_.param("update_min_a", p.update_min_a, p.update_min_a);
  private_nh_.param("resample_interval", p.resample_interval, p.resample_interval);
  private_nh_.param("resample_min_ess", p.resample_min_ess, p.resample_min_ess);
  private_nh_.param("recovery_alpha_slow", p.recovery_alpha_slow, p.recovery_alpha_slow);
  private_nh_.param("recovery_alpha_fast", p.recovery_alpha_fast, p.recovery_alpha_fast);
  private_nh_.param("recovery_min_fraction", p.recovery_min_fraction, p.recovery_min_fraction);
  private_nh_.param("laser_model_type", p.laser_model_type, p.laser_model_type);
  private_nh_.param("laser_max_beams", p.laser_max_beams, p.laser_max_beams);
  private_nh_.param("laser_z_hit", p.laser_z_hit, p.laser_z_hit);
  private_nh_.param("laser_z_rand", p.laser_z_rand, p.laser_z_rand);
  private_nh_.param("laser_sigma_hit", p.laser_sigma_hit, p.laser_sigma_hit);
  private_nh_.param("laser_likelihood_max_dist", p.laser_likelihood_max_dist, p.laser_likelihood_max_dist);
  private_nh_.param("laser_min_range", p.laser_min_range, p.laser_min_range);
  private_nh_.param("laser_max_range", p.laser_max_range, p.laser_max_range);
  private_nh_.param("laser_likelihood_interpolate", p.laser_likelihood_interpolate, p.laser_likelihood_interpolate);
  private_nh_.param("laser_sigma_hit_max", p.laser_sigma_hit_max, p.laser_sigma_hit_max);
  private_nh_.param("laser_outlier_drop", p.laser_outlier_drop, p.laser_outlier_drop);
  private_nh_.param("laser_outlier_max_scans", p.laser_outlier_max_scans, p.laser_outlier_max_scans);
  private_nh_.param("odom_alpha1", p.odom_alpha1, p.odom_alpha1);
  private_nh_.param("odom_alpha2", p.odom_alpha2, p.odom_alpha2);
  private_nh_.param("odom_alpha3", p.odom_alpha3, p.odom_alpha3);
  private_nh_.param("odom_alpha4", p.odom_alpha4, p.odom_alpha4);
  private_nh_.param("odom_outlier_fraction", p.odom_outlier_fraction, p.odom_outlier_fraction);
  private_nh_.param("odom_outlier_radius_gain", p.odom_outlier_radius_gain, p.odom_outlier_radius_gain);
  std::string odom_model = "diff";
  private_nh_.param("odom_model_type", odom_model, odom_model);
  if (odom_model != "diff" && odom_model != "diff-corrected")
  {
    ROS_ERROR("localizer: ~odom_model_type '%s' is not supported (diff, diff-corrected); using diff",
              odom_model.c_str());
  }
  try
  {
    localization::validate(p);
  }
  catch (const std::invalid_argument& e)
  {
    ROS_ERROR("localizer: parameter %s; using the defaults of every filter parameter", e.what());
    params_ = localization::LocalizerParams();
  }
  if (!std::isfinite(initial_pose_.x) || !std::isfinite(initial_pose_.y) || !std::isfinite(initial_pose_.theta) ||
      !initial_cov_.allFinite())
  {
    ROS_ERROR("localizer: ~initial_pose_* / ~initial_cov_* are not finite; using 0 and amcl's covariance");
    initial_pose_ = Pose2D();
    initial_cov_ = Eigen::Vector3d(0.25, 0.25, (PI / 12.0) * (PI / 12.0)).asDiagonal();
  }
}

void LocalizerNode::requestMap()
{
  nav_msgs::GetMap srv;
  ROS_INFO("localizer: requesting the map from static_map");
  while (ros::ok())
  {
    if (ros::service::waitForService("static_map", ros::Duration(1.0)) && ros::service::call("static_map", srv))
    {
      handleMap(srv.response.map);
      return;
    }
    ROS_WARN_THROTTLE(10.0, "localizer: static_map service not available yet, retrying");
  }
}

void LocalizerNode::mapReceived(const nav_msgs::OccupancyGridConstPtr& msg)
{
  handleMap(*msg);
}

void LocalizerNode::handleMap(const nav_msgs::OccupancyGrid& msg)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (first_map_only_ && have_map_)
  {
    return;
  }
  maps::OccupancyMap map;
  std::string error;
  if (!occupancyMapFromMsg(msg, map, error))
  {
    ROS_ERROR("localizer: ignoring map: %s", error.c_str());
    return;
  }
  if (!msg.header.frame_id.empty() && stripSlash(msg.header.frame_id) != global_frame_id_)
  {
    ROS_WARN("localizer: map frame '%s' differs from ~global_frame_id '%s'", msg.header.frame_id.c_str(),
             global_frame_id_.c_str());
  }
  try
  {
    // On a new map, restart from the current estimate if there is one (amcl restarts from ~initial_pose_*, which
    // save_pose_rate keeps up to date).
    const Pose2D start = have_estimate_ ? localizer_->pose() : initial_pose_;
    auto localizer = std::make_unique<localization::Localizer>(map, params_, std::mt19937(random_seed_));
    localizer->setInitialPose(start, initial_cov_);
    localizer_ = std::move(localizer);
    mounts_.clear();
    have_map_ = true;
    ROS_INFO("localizer: map %d x %d cells at %.3f m; starting at (%.3f, %.3f, %.3f)", map.width, map.height,
             map.resolution, start.x, start.y, start.theta);
  }
  catch (const std::exception& e)
  {
    ROS_ERROR("localizer: cannot use the map: %s", e.what());
  }
}

bool LocalizerNode::laserMount(const std::string& frame, LaserMount& mount)
{
  auto it = mounts_.find(frame);
  if (it != mounts_.end())
  {
    mount = it->second;
    return true;
  }
  geometry_msgs::TransformStamped t;
  try
  {
    t = tf_buffer_.lookupTransform(base_frame_id_, frame, ros::Time(0));
  }
  catch (const tf2::TransformException& e)
  {
    ROS_WARN_THROTTLE(5.0, "localizer: no transform %s -> %s: %s", base_frame_id_.c_str(), frame.c_str(), e.what());
    return false;
  }
  const tf2::Quaternion q(t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                          t.transform.rotation.w);
  const tf2::Matrix3x3 r(q);
  // The laser's x axis in base_link gives its yaw; a z axis pointing down mirrors the beam angles.
  mount.pose = Pose2D(t.transform.translation.x, t.transform.translation.y, std::atan2(r[1][0], r[0][0]));
  mount.upside_down = r[2][2] < 0.0;
  mounts_[frame] = mount;
  return true;
}

void LocalizerNode::scanReceived(const sensor_msgs::LaserScanConstPtr& msg)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!localizer_)
  {
    ROS_WARN_THROTTLE(5.0, "localizer: no map yet, scan ignored");
    return;
  }
  const ros::Time now = ros::Time::now();
  switch (scan_clock_.classify(msg->header.stamp, now))
  {
    case ScanOrder::STALE:
      if (stale_warn_.ready(ros::WallTime::now().toSec()))
      {
        ROS_WARN(
            "localizer: scan on %s stamped %.3f s is not newer than the last one used (%.3f s) and the clock "
            "did not go back: stale, dropped (%d similar warnings suppressed)",
            scan_sub_->getTopic().c_str(), msg->header.stamp.toSec(), scan_clock_.lastStamp().toSec(),
            stale_warn_.suppressedBefore());
      }
      return;
    case ScanOrder::BEFORE_RESTART:
      ROS_INFO("localizer: scan on %s stamped %.3f s was taken before the initial pose arrived (%.3f s): dropped",
               scan_sub_->getTopic().c_str(), msg->header.stamp.toSec(), scan_clock_.restartStamp().toSec());
      return;
    case ScanOrder::CLOCK_WENT_BACK:
      ROS_WARN("localizer: the clock went back to %.3f s (a looping bag?): clearing the tf buffer", now.toSec());
      tf_buffer_.clear();
      break;
    case ScanOrder::NEWER:
      break;
  }
  scan_clock_.take(msg->header.stamp, now);
  LaserMount mount;
  if (!laserMount(stripSlash(msg->header.frame_id), mount))
  {
    return;
  }
  Pose2D odom_pose;
  try
  {
    odom_pose = toPose2D(
        tf_buffer_.lookupTransform(odom_frame_id_, base_frame_id_, msg->header.stamp, ros::Duration(0.0)).transform);
  }
  catch (const tf2::TransformException& e)
  {
    ROS_WARN_THROTTLE(5.0, "localizer: no odometry %s -> %s at the scan's time: %s", odom_frame_id_.c_str(),
                      base_frame_id_.c_str(), e.what());
    return;
  }
  localization::RangeScan scan;
  std::string error;
  if (!rangeScanFromMsg(*msg, mount.upside_down, scan, error))
  {
    ROS_WARN_THROTTLE(5.0, "localizer: scan on %s dropped: %s", scan_sub_->getTopic().c_str(), error.c_str());
    return;
  }
  localizer_->setLaserPose(mount.pose);
  const localization::ScanOutcome out = localizer_->processScan(scan, odom_pose);
  if (out.status == localization::ScanOutcome::Status::REJECTED)
  {
    ROS_WARN_THROTTLE(5.0, "localizer: scan rejected: %s", out.message.c_str());
    return;
  }
  if (out.time_jump)
  {
    ROS_WARN("localizer: %s", out.message.c_str());
  }
  if (out.status == localization::ScanOutcome::Status::NO_VALID_BEAMS)
  {
    ROS_WARN_THROTTLE(5.0, "localizer: %s", out.message.c_str());
  }
  if (out.status == localization::ScanOutcome::Status::UPDATED)
  {
    have_estimate_ = true;
    publishEstimate(msg->header.stamp);
  }
  if (have_estimate_)
  {
    publishTransform(msg->header.stamp);
  }
}

void LocalizerNode::publishEstimate(const ros::Time& stamp)
{
  geometry_msgs::PoseWithCovarianceStamped pose;
  pose.header.stamp = stamp;
  pose.header.frame_id = global_frame_id_;
  pose.pose.pose = toPoseMsg(localizer_->pose());
  const Eigen::Matrix3d& c = localizer_->covariance();
  const int index[3] = {0, 1, 5};  // x, y, yaw in the 6 x 6 row-major covariance
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      pose.pose.covariance[6 * index[i] + index[j]] = c(i, j);
    }
  }
  pose_pub_.publish(pose);

  geometry_msgs::PoseArray cloud;
  cloud.header = pose.header;
  cloud.poses.reserve(localizer_->particles().size());
  for (const localization::Particle& particle : localizer_->particles())
  {
    cloud.poses.push_back(toPoseMsg(particle.pose));
  }
  cloud_pub_.publish(cloud);
}

void LocalizerNode::publishTransform(const ros::Time& stamp)
{
  if (!tf_broadcast_)
  {
    return;
  }
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp + ros::Duration(transform_tolerance_);
  t.header.frame_id = global_frame_id_;
  t.child_frame_id = odom_frame_id_;
  t.transform = toTransformMsg(localizer_->mapToOdom());
  tf_broadcaster_.sendTransform(t);
}

void LocalizerNode::initialPoseReceived(const geometry_msgs::PoseWithCovarianceStampedConstPtr& msg)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string frame = stripSlash(msg->header.frame_id);
  if (!frame.empty() && frame != global_frame_id_)
  {
    ROS_WARN("localizer: initialpose in frame '%s' ignored: it must be in ~global_frame_id '%s'", frame.c_str(),
             global_frame_id_.c_str());
    return;
  }
  const Pose2D pose = toPose2D(msg->pose.pose);
  const auto& c = msg->pose.covariance;
  Eigen::Matrix3d cov;
  cov << c[0], c[1], c[5], c[6], c[7], c[11], c[30], c[31], c[35];
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.theta) || !cov.allFinite())
  {
    ROS_WARN("localizer: initialpose with NaN/inf values ignored");
    return;
  }
  ROS_INFO("localizer: initial pose (%.3f, %.3f, %.3f)", pose.x, pose.y, pose.theta);
  initial_pose_ = pose;
  initial_cov_ = cov;
  scan_clock_.restart(ros::Time::now());  // a scan still in flight shows the robot before this pose
  if (localizer_)
  {
    localizer_->setInitialPose(pose, cov);
    have_estimate_ = false;
  }
}

bool LocalizerNode::globalLocalization(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!localizer_)
  {
    ROS_WARN("localizer: global_localization before a map arrived");
    return true;
  }
  ROS_INFO("localizer: global localisation, %d particles uniform over the free space", params_.max_particles);
  localizer_->globalLocalization();
  return true;
}

bool LocalizerNode::nomotionUpdate(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (localizer_)
  {
    localizer_->requestNoMotionUpdate();
  }
  return true;
}

void LocalizerNode::savePose(const ros::WallTimerEvent&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!localizer_ || !have_estimate_)
  {
    return;
  }
  const Pose2D p = localizer_->pose();
  const Eigen::Matrix3d& c = localizer_->covariance();
  private_nh_.setParam("initial_pose_x", p.x);
  private_nh_.setParam("initial_pose_y", p.y);
  private_nh_.setParam("initial_pose_a", p.theta);
  private_nh_.setParam("initial_cov_xx", c(0, 0));
  private_nh_.setParam("initial_cov_yy", c(1, 1));
  private_nh_.setParam("initial_cov_aa", c(2, 2));
}
}  // namespace nodes
}  // namespace alandr
