// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/nodes/bag_scans.h"

#include <algorithm>
#include <stdexcept>

#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include "alandr/nodes/conversions.h"

namespace alandr
{
namespace nodes
{
namespace
{
std::string stripSlash(const std::string& t)
{
  return (!t.empty() && t[0] == '/') ? t.substr(1) : t;
}
}  // namespace

BagScans readBagScans(const std::string& path, const BagScanOptions& options)
{
  if (!ros::Time::isValid())
  {
    ros::Time::init();
  }
  BagScans out;
  rosbag::Bag bag;
  try
  {
    bag.open(path, rosbag::bagmode::Read);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("cannot read bag '" + path + "': " + e.what());
  }
  rosbag::View all(bag);
  const double duration = (all.getEndTime() - all.getBeginTime()).toSec();
  tf2::BufferCore tf(ros::Duration(std::max(10.0, duration + 10.0)));
  std::vector<sensor_msgs::LaserScan::ConstPtr> scans;
  std::vector<std::pair<double, Pose2D>> truth;
  const std::string scan_topic = stripSlash(options.scan_topic), gt_topic = stripSlash(options.ground_truth_topic);
  for (const rosbag::MessageInstance& m : all)
  {
    const std::string topic = stripSlash(m.getTopic());
    if (topic == "tf" || topic == "tf_static")
    {
      auto msg = m.instantiate<tf2_msgs::TFMessage>();
      if (!msg)
      {
        continue;
      }
      for (const auto& t : msg->transforms)
      {
        try
        {
          tf.setTransform(t, "bag", topic == "tf_static");
        }
        catch (const std::exception& e)
        {
          if (out.warnings.size() < 5)
          {
            out.warnings.push_back(std::string("bad tf in bag: ") + e.what());
          }
        }
      }
    }
    else if (topic == scan_topic)
    {
      if (auto s = m.instantiate<sensor_msgs::LaserScan>())
      {
        scans.push_back(s);
      }
    }
    else if (topic == gt_topic)
    {
      if (auto o = m.instantiate<nav_msgs::Odometry>())
      {
        truth.emplace_back(o->header.stamp.toSec(), toPose2D(o->pose.pose));
      }
    }
  }
  bag.close();
  if (scans.empty())
  {
    throw std::runtime_error("bag '" + path + "' has no sensor_msgs/LaserScan on /" + scan_topic);
  }
  std::sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  int tf_missing = 0;
  for (const auto& s : scans)
  {
    slam::LoggedScan b;
    b.stamp = s->header.stamp.toSec();
    b.raw = toRawScan(*s);
    try
    {
      b.laser_in_base = toPose2D(tf.lookupTransform(options.base_frame, s->header.frame_id, s->header.stamp).transform);
    }
    catch (const tf2::TransformException&)
    {
      try
      {
        b.laser_in_base = toPose2D(tf.lookupTransform(options.base_frame, s->header.frame_id, ros::Time(0)).transform);
      }
      catch (const tf2::TransformException& e)
      {
        ++tf_missing;
        if (tf_missing == 1)
        {
          out.warnings.push_back("no tf " + s->header.frame_id + " -> " + options.base_frame + ": " + e.what());
        }
        continue;
      }
    }
    try
    {
      b.odom = toPose2D(tf.lookupTransform(options.odom_frame, options.base_frame, s->header.stamp).transform);
      b.has_odom = true;
    }
    catch (const tf2::TransformException&)
    {
    }
    if (!truth.empty() && b.stamp >= truth.front().first && b.stamp <= truth.back().first)
    {
      auto it =
          std::lower_bound(truth.begin(), truth.end(), b.stamp, [](const auto& a, double t) { return a.first < t; });
      if (it == truth.begin())
      {
        b.reference = it->second;
      }
      else
      {
        const auto& a = *(it - 1);
        const auto& c = *it;
        const double f = c.first > a.first ? (b.stamp - a.first) / (c.first - a.first) : 0.0;
        b.reference = Pose2D(a.second.x + f * (c.second.x - a.second.x), a.second.y + f * (c.second.y - a.second.y),
                             normalizeAngle(a.second.theta + f * angleDiff(c.second.theta, a.second.theta)));
      }
      b.has_reference = true;
    }
    out.scans.push_back(std::move(b));
  }
  if (tf_missing > 0)
  {
    out.warnings.push_back(std::to_string(tf_missing) + " scans skipped for want of the laser tf");
  }
  return out;
}
}  // namespace nodes
}  // namespace alandr
