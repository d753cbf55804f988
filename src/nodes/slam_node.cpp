// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/slam_node.h"

#include <boost/bind/bind.hpp>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/MapMetaData.h>
#include <tf2/exceptions.h>

#include "alandr/nodes/conversions.h"
#include "alandr/slam/slam_params_io.h"

namespace alandr
{
namespace nodes
{
namespace
{
std::string xmlToString(XmlRpc::XmlRpcValue& v)
{
  std::ostringstream ss;
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble:
      ss.precision(17);
      ss << static_cast<double>(v);
      return ss.str();
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(v);
    case XmlRpc::XmlRpcValue::TypeArray:
      ss << "[";
      for (int i = 0; i < v.size(); ++i)
      {
        ss << (i ? ", " : "") << xmlToString(v[i]);
      }
      ss << "]";
      return ss.str();
    case XmlRpc::XmlRpcValue::TypeStruct:
      // {x, y, yaw} (initial_pose) -> "[x, y, yaw]"
      if (v.hasMember("x") && v.hasMember("y") && v.hasMember("yaw"))
      {
        return "[" + xmlToString(v["x"]) + ", " + xmlToString(v["y"]) + ", " + xmlToString(v["yaw"]) + "]";
      }
      return "<struct>";
    default:
      return "<unsupported>";
  }
}
}  // namespace

SlamNode::SlamNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : tf_listener_(tf_buffer_)
{
  readParams(pnh);
  slam_ = std::make_unique<slam::GraphSlam>(slam_params_, true);  // loop closure in a thread of its own

  map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
  map_metadata_pub_ = nh.advertise<nav_msgs::MapMetaData>("map_metadata", 1, true);
  pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("slam_out_pose", 10);
  pose_cov_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("poseupdate", 10);
  initial_pose_sub_ = nh.subscribe("initialpose", 2, &SlamNode::initialPoseCallback, this);
  syscommand_sub_ = nh.subscribe("syscommand", 2, &SlamNode::sysCommandCallback, this);
  if (node_params_.advertise_map_service)
  {
    map_srv_ = nh.advertiseService("dynamic_map", &SlamNode::mapService, this);
  }
  reset_srv_ = nh.advertiseService("reset_map", &SlamNode::resetService, this);
  pause_srv_ = nh.advertiseService("pause_mapping", &SlamNode::pauseService, this);
  restart_srv_ = nh.advertiseService("restart_mapping_with_new_pose", &SlamNode::restartService, this);

  if (node_params_.pub_world_map_transform)
  {
    geometry_msgs::TransformStamped t;
    t.header.stamp = ros::Time::now();
    t.header.frame_id = node_params_.world_frame;
    t.child_frame_id = node_params_.map_frame;
    t.transform = toTransformMsg(Pose2D());
    static_broadcaster_.sendTransform(t);
  }

  scan_sub_.subscribe(nh, node_params_.scan_topic, static_cast<uint32_t>(node_params_.scan_subscriber_queue_size));
  scan_filter_ = std::make_unique<tf2_ros::MessageFilter<sensor_msgs::LaserScan>>(
      scan_sub_, tf_buffer_, node_params_.base_frame, static_cast<uint32_t>(node_params_.scan_subscriber_queue_size),
      nh);
  // Wait for the odometry at the scan stamp too (it may lag the scan); dropped to base_frame only when no odom
  // frame shows up (scanDropped), so a robot without odometry still maps.
  scan_filter_->setTargetFrames({node_params_.base_frame, node_params_.odom_frame});
  scan_filter_->registerCallback(boost::bind(&SlamNode::scanCallback, this, boost::placeholders::_1));
  scan_filter_->registerFailureCallback(
      boost::bind(&SlamNode::scanDropped, this, boost::placeholders::_1, boost::placeholders::_2));
  map_timer_ = nh.createTimer(ros::Duration(node_params_.map_pub_period), &SlamNode::publishMap, this);
  ROS_INFO_STREAM("slam_node: scans on '"
                  << nh.resolveName(node_params_.scan_topic) << "', frames " << node_params_.map_frame << " -> "
                  << node_params_.odom_frame << " -> " << node_params_.base_frame << ", start pose ("
                  << slam_params_.initial_pose.x << ", " << slam_params_.initial_pose.y << ", "
                  << slam_params_.initial_pose.theta << ")"
                  << (node_params_.use_tf_pose_start_estimate ? " replaced by tf " + node_params_.map_frame + " -> " +
                                                                    node_params_.base_frame + " at the first scan"
                                                              : std::string())
                  << (slam_params_.submap_scans > 0
                          ? ", submaps of " + std::to_string(slam_params_.submap_scans) + " map updates" +
                                (slam_params_.loop_closure ? " and loop closure" : "")
                          : std::string(", one map"))
                  << (slam_params_.map_update_thread ? ", map updates in a thread of their own" : ""));
}

void SlamNode::readParams(ros::NodeHandle& pnh)
{
  for (const auto& name : slam::slamParamNames())
  {
    XmlRpc::XmlRpcValue v;
    if (pnh.getParam(name, v))
    {
      // setSlamParam throws std::invalid_argument naming key and value; main() reports it.
      slam::setSlamParam(slam_params_, name, xmlToString(v));
    }
  }
  slam_params_.validate();
  SlamNodeParams& p = node_params_;
  pnh.param("base_frame", p.base_frame, p.base_frame);
  pnh.param("map_frame", p.map_frame, p.map_frame);
  pnh.param("odom_frame", p.odom_frame, p.odom_frame);
  pnh.param("world_frame", p.world_frame, p.world_frame);
  pnh.param("scan_topic", p.scan_topic, p.scan_topic);
  pnh.param("pub_map_odom_transform", p.pub_map_odom_transform, p.pub_map_odom_transform);
  pnh.param("pub_world_map_transform", p.pub_world_map_transform, p.pub_world_map_transform);
  pnh.param("use_tf_scan_transformation", p.use_tf_scan_transformation, p.use_tf_scan_transformation);
  pnh.param("use_tf_pose_start_estimate", p.use_tf_pose_start_estimate, p.use_tf_pose_start_estimate);
  pnh.param("scan_subscriber_queue_size", p.scan_subscriber_queue_size, p.scan_subscriber_queue_size);
  pnh.param("output_timing", p.output_timing, p.output_timing);
  pnh.param("advertise_map_service", p.advertise_map_service, p.advertise_map_service);
  pnh.param("map_pub_period", p.map_pub_period, p.map_pub_period);
  pnh.param("laser_z_min_value", p.laser_z_min_value, p.laser_z_min_value);
  pnh.param("laser_z_max_value", p.laser_z_max_value, p.laser_z_max_value);
  pnh.param("tf_timeout", p.tf_timeout, p.tf_timeout);
  for (const auto* f : {&p.base_frame, &p.map_frame, &p.odom_frame, &p.world_frame})
  {
    if (!isValidFrameId(*f))
    {
      throw std::invalid_argument("slam_node: bad frame id '" + *f + "'");
    }
  }
  if (p.scan_subscriber_queue_size < 1)
  {
    throw std::invalid_argument("slam_node: scan_subscriber_queue_size " +
                                std::to_string(p.scan_subscriber_queue_size) + " must be >= 1");
  }
  if (!(p.map_pub_period > 0.0))
  {
    throw std::invalid_argument("slam_node: map_pub_period " + std::to_string(p.map_pub_period) + " must be > 0");
  }
  start_from_tf_ = p.use_tf_pose_start_estimate;
}

void SlamNode::scanDropped(const sensor_msgs::LaserScan::ConstPtr& scan,
                           tf2_ros::filter_failure_reasons::FilterFailureReason reason)
{
  if (!odom_seen_ && waiting_for_odom_ && !tf_buffer_._frameExists(node_params_.odom_frame))
  {
    waiting_for_odom_ = false;
    scan_filter_->setTargetFrame(node_params_.base_frame);
    ROS_WARN_STREAM("slam_node: no " << node_params_.odom_frame << " frame on tf: mapping without odometry, publishing "
                                     << node_params_.map_frame << " -> " << node_params_.base_frame);
  }
  if (tf_warn_.ready(ros::WallTime::now().toSec()))
  {
    ROS_WARN_STREAM("slam_node: no tf " << scan->header.frame_id << " -> " << node_params_.base_frame << " at "
                                        << scan->header.stamp << " (reason " << static_cast<int>(reason)
                                        << "): scan dropped, waiting for tf (" << tf_warn_.suppressedBefore()
                                        << " similar warnings suppressed)");
  }
}

void SlamNode::scanCallback(const sensor_msgs::LaserScan::ConstPtr& scan)
{
  const auto t_start = std::chrono::steady_clock::now();
  const ros::Time stamp = scan->header.stamp;
  const double wall = ros::WallTime::now().toSec();
  const ros::Time now = ros::Time::now();
  if (isStale(stamp, now, wall))
  {
    return;
  }
  Pose2D laser_in_base;
  if (node_params_.use_tf_scan_transformation && !laserInBase(*scan, wall, laser_in_base))
  {
    return;
  }
  slam::FilteredScan f = filteredScan(*scan, laser_in_base, wall);
  if (!f.ok)
  {
    return;
  }
  if (start_from_tf_ && !startFromTf(stamp, wall))
  {
    return;
  }
  scan_clock_.take(stamp, now);
  slam::ScanInput in;
  in.stamp = stamp.toSec();
  in.points_base = std::move(f.points_base);
  in.laser_in_base = laser_in_base;
  const std::string odom_child = lookupOdometry(stamp, wall, in);
  const slam::SlamUpdateResult r = updateSlam(in, wall);
  T_odom_base_ = in.odom_pose;
  have_odom_pose_ = in.has_odom;
  publishPose(stamp, odom_child);
  recordTiming(t_start, r.status);
}

bool SlamNode::isStale(const ros::Time& stamp, const ros::Time& now, double wall)
{
  const ScanOrder order = scan_clock_.classify(stamp, now);
  if (order == ScanOrder::BEFORE_RESTART)
  {
    ROS_INFO_STREAM("slam_node: scan at " << stamp << " was taken before the restart at " << scan_clock_.restartStamp()
                                          << ": dropped");
    return true;
  }
  if (order != ScanOrder::STALE)
  {
    return false;
  }
  if (scan_warn_.ready(wall))
  {
    ROS_WARN_STREAM("slam_node: scan at " << stamp << " is not newer than the last processed scan ("
                                          << scan_clock_.lastStamp()
                                          << ") and the clock did not go back: stale, dropped");
  }
  return true;
}

bool SlamNode::laserInBase(const sensor_msgs::LaserScan& scan, double wall, Pose2D& out)
{
  try
  {
    const auto t = tf_buffer_.lookupTransform(node_params_.base_frame, scan.header.frame_id, scan.header.stamp,
                                              ros::Duration(node_params_.tf_timeout));
    const double z = t.transform.translation.z;
    if (z < node_params_.laser_z_min_value || z > node_params_.laser_z_max_value)
    {
      if (scan_warn_.ready(wall))
      {
        ROS_WARN_STREAM("slam_node: laser frame " << scan.header.frame_id << " is at z = " << z
                                                  << " m, outside [laser_z_min_value, laser_z_max_value] = ["
                                                  << node_params_.laser_z_min_value << ", "
                                                  << node_params_.laser_z_max_value << "]: scan ignored");
      }
      return false;
    }
    out = toPose2D(t.transform);
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    if (tf_warn_.ready(wall))
    {
      ROS_WARN_STREAM("slam_node: " << e.what() << ": scan dropped, waiting for tf");
    }
    return false;
  }
}

slam::FilteredScan SlamNode::filteredScan(const sensor_msgs::LaserScan& scan, const Pose2D& laser_in_base, double wall)
{
  slam::FilteredScan f = slam::filterScan(toRawScan(scan), laser_in_base, slam::scanFilterParams(slam_params_));
  if ((!f.ok || !f.warnings.empty()) && scan_warn_.ready(wall))
  {
    ROS_WARN_STREAM("slam_node: scan on " << node_params_.scan_topic << " at " << scan.header.stamp << ": "
                                          << (f.ok ? f.warnings.front() : f.error + ": scan ignored"));
  }
  return f;
}

std::string SlamNode::lookupOdometry(const ros::Time& stamp, double wall, slam::ScanInput& in)
{
  try
  {
    const auto t = tf_buffer_.lookupTransform(node_params_.odom_frame, node_params_.base_frame, stamp,
                                              ros::Duration(node_params_.tf_timeout));
    in.has_odom = true;
    in.odom_pose = toPose2D(t.transform);
    odom_seen_ = true;
    return node_params_.odom_frame;
  }
  catch (const tf2::TransformException& e)
  {
    if (!odom_seen_ && !tf_buffer_._frameExists(node_params_.odom_frame))
    {
      return node_params_.base_frame;  // no odometry at all: publish map -> base_link
    }
    // Odometry exists but not at this stamp: use the latest one rather than no motion prior at all.
    try
    {
      const auto t = tf_buffer_.lookupTransform(node_params_.odom_frame, node_params_.base_frame, ros::Time(0));
      in.has_odom = true;
      in.odom_pose = toPose2D(t.transform);
    }
    catch (const tf2::TransformException&)
    {
    }
    if (odom_warn_.ready(wall))
    {
      ROS_WARN_STREAM("slam_node: no odometry tf " << node_params_.odom_frame << " -> " << node_params_.base_frame
                                                   << " at " << stamp << " (" << e.what()
                                                   << "): " << (in.has_odom ? "using the latest" : "no motion prior"));
    }
    return node_params_.odom_frame;
  }
}

slam::SlamUpdateResult SlamNode::updateSlam(const slam::ScanInput& in, double wall)
{
  slam::GraphSlamUpdate u;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    u = slam_->update(in);
  }
  const slam::SlamUpdateResult& r = u.front_end;
  if (u.new_closures > 0)
  {
    const slam::GraphSlamStats st = slam_->stats();
    ROS_INFO_STREAM("slam_node: " << u.new_closures << " loop closure(s) at scan " << scans_ + 1 << " ("
                                  << st.loop_closures << " in " << st.nodes << " nodes, " << st.submaps << " submaps)");
  }
  if (r.status == slam::UpdateStatus::RESET_TIME_JUMP)
  {
    ROS_WARN_STREAM("slam_node: " << r.message);
    tf_buffer_.clear();
    odom_seen_ = false;
  }
  else if (!r.message.empty())
  {
    if (r.extent.grown || r.extent.near_edge)
    {
      ROS_INFO_STREAM("slam_node: " << r.message);
    }
    else if (scan_warn_.ready(wall))
    {
      ROS_WARN_STREAM("slam_node: " << r.message);
    }
  }
  have_map_ = have_map_ || r.map_updated;
  return r;
}

void SlamNode::recordTiming(const std::chrono::steady_clock::time_point& t_start, slam::UpdateStatus status)
{
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  ++scans_;
  time_sum_ms_ += ms;
  if (node_params_.output_timing)
  {
    ROS_INFO("slam_node: scan %d: %.3f ms (mean %.3f ms), %s", scans_, ms, time_sum_ms_ / scans_,
             slam::toString(status));
  }
}

bool SlamNode::startFromTf(const ros::Time& stamp, double wall)
{
  geometry_msgs::TransformStamped t;
  try
  {
    t = tf_buffer_.lookupTransform(node_params_.map_frame, node_params_.base_frame, stamp,
                                   ros::Duration(node_params_.tf_timeout));
  }
  catch (const tf2::TransformException& e)
  {
    try
    {
      t = tf_buffer_.lookupTransform(node_params_.map_frame, node_params_.base_frame, ros::Time(0));
    }
    catch (const tf2::TransformException&)
    {
      if (start_warn_.ready(wall))
      {
        ROS_WARN_STREAM("slam_node: use_tf_pose_start_estimate: no tf "
                        << node_params_.map_frame << " -> " << node_params_.base_frame << " (" << e.what()
                        << "): scan dropped, waiting for the start pose (" << start_warn_.suppressedBefore()
                        << " similar warnings suppressed)");
      }
      return false;
    }
  }
  const Pose2D pose = toPose2D(t.transform);
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.theta))
  {
    if (start_warn_.ready(wall))
    {
      ROS_WARN_STREAM("slam_node: use_tf_pose_start_estimate: tf "
                      << node_params_.map_frame << " -> " << node_params_.base_frame << " is not finite: scan dropped");
    }
    return false;
  }
  start_from_tf_ = false;
  restartAt(pose, "start pose from tf " + node_params_.map_frame + " -> " + node_params_.base_frame);
  return true;
}

void SlamNode::publishPose(const ros::Time& stamp, const std::string& odom_child)
{
  Pose2D pose;
  Eigen::Matrix3d cov;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pose = slam_->pose();
    cov = slam_->frontEnd().covariance();
  }
  geometry_msgs::PoseStamped ps;
  ps.header.stamp = stamp;
  ps.header.frame_id = node_params_.map_frame;
  ps.pose = toPoseMsg(pose);
  pose_pub_.publish(ps);
  geometry_msgs::PoseWithCovarianceStamped pc;
  pc.header = ps.header;
  pc.pose.pose = ps.pose;
  const auto c6 = toCovariance6(cov);
  std::copy(c6.begin(), c6.end(), pc.pose.covariance.begin());
  pose_cov_pub_.publish(pc);
  if (!node_params_.pub_map_odom_transform)
  {
    return;
  }
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = node_params_.map_frame;
  if (odom_child == node_params_.odom_frame && have_odom_pose_)
  {
    t.child_frame_id = node_params_.odom_frame;
    t.transform = toTransformMsg(compose(pose, inverse(T_odom_base_)));  // T_map_odom = T_map_base * T_base_odom
  }
  else if (odom_child == node_params_.base_frame)
  {
    t.child_frame_id = node_params_.base_frame;
    t.transform = toTransformMsg(pose);
  }
  else
  {
    return;  // odometry exists but is missing for this scan: keep the last map -> odom
  }
  tf_broadcaster_.sendTransform(t);
}

void SlamNode::fillMap(nav_msgs::OccupancyGrid& msg)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    grid::MapLimits limits;
    std::vector<float> logodds;
    slam_->composeMap(limits, logodds);
    toOccupancyGridMsg(limits, logodds, msg);
  }
  msg.header.stamp = ros::Time::now();
  msg.header.frame_id = node_params_.map_frame;
  msg.info.map_load_time = msg.header.stamp;
}

void SlamNode::publishMap(const ros::TimerEvent&)
{
  if (!have_map_ || (map_pub_.getNumSubscribers() == 0 && map_metadata_pub_.getNumSubscribers() == 0))
  {
    return;
  }
  nav_msgs::OccupancyGrid msg;
  fillMap(msg);
  map_pub_.publish(msg);
  map_metadata_pub_.publish(msg.info);
}

void SlamNode::restartAt(const Pose2D& pose, const std::string& why)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    slam_->reset(pose);
  }
  scan_clock_.restart(ros::Time::now());
  have_map_ = false;
  ROS_INFO_STREAM("slam_node: " << why << ": map cleared, restarting at (" << pose.x << ", " << pose.y << ", "
                                << pose.theta << ") in " << node_params_.map_frame);
}

bool SlamNode::poseInMap(const geometry_msgs::PoseWithCovarianceStamped& msg, Pose2D& out)
{
  out = toPose2D(msg.pose.pose);
  const std::string& frame = msg.header.frame_id;
  if (frame.empty() || frame == node_params_.map_frame ||
      (frame == node_params_.world_frame && node_params_.pub_world_map_transform))
  {
    return true;  // world and map coincide when this node publishes world -> map
  }
  try
  {
    const auto t = tf_buffer_.lookupTransform(node_params_.map_frame, frame, ros::Time(0), ros::Duration(0.5));
    out = compose(toPose2D(t.transform), out);
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    ROS_WARN_STREAM("slam_node: pose in frame '" << frame << "' cannot be put into " << node_params_.map_frame << ": "
                                                 << e.what());
    return false;
  }
}

void SlamNode::restartAtDefault(const std::string& why)
{
  if (node_params_.use_tf_pose_start_estimate)
  {
    restartAt(slam_params_.initial_pose, why);
    start_from_tf_ = true;  // the pose above is replaced by tf at the next scan
    ROS_INFO_STREAM("slam_node: the start pose comes from tf " << node_params_.map_frame << " -> "
                                                               << node_params_.base_frame << " at the next scan");
    return;
  }
  restartAt(slam_params_.initial_pose, why);
}

void SlamNode::initialPoseCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg)
{
  Pose2D p;
  if (poseInMap(*msg, p))
  {
    start_from_tf_ = false;  // an explicit pose wins over use_tf_pose_start_estimate
    restartAt(p, "initialpose received");
  }
}

void SlamNode::sysCommandCallback(const std_msgs::String::ConstPtr& msg)
{
  if (msg->data == "reset")
  {
    restartAtDefault("syscommand reset");
  }
}

bool SlamNode::mapService(nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& res)
{
  fillMap(res.map);
  return true;
}

bool SlamNode::resetService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  restartAtDefault("reset_map called");
  res.success = true;
  res.message = "map cleared";
  return true;
}

bool SlamNode::pauseService(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    slam_->setPaused(req.data);
  }
  res.success = true;
  res.message = req.data ? "mapping paused (pose still tracked)" : "mapping resumed";
  ROS_INFO_STREAM("slam_node: " << res.message);
  return true;
}

bool SlamNode::restartService(alandr::ResetMapping::Request& req, alandr::ResetMapping::Response&)
{
  Pose2D pose;
  std::string why;
  if (!toPose2DChecked(req.initial_pose, pose, &why))
  {
    ROS_WARN_STREAM("slam_node: restart_mapping_with_new_pose: initial_pose " << why << ": refused, map kept");
    return false;
  }
  start_from_tf_ = false;  // an explicit pose wins over use_tf_pose_start_estimate
  restartAt(pose, "restart_mapping_with_new_pose called");
  return true;
}
}  // namespace nodes
}  // namespace alandr
