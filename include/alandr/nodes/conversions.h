// SPDX-License-Identifier: BSD-3-Clause
// The one place where ROS messages meet the ROS-free core types (cartographer_ros msg_conversion.h), for every C++
// node and slam_bench's bag reader. The cores keep two scan types and two grid types on purpose: SLAM's RawScan
// carries the message's fields for slam::filterScan to validate, the localiser's RangeScan one angle per beam (a
// laser mounted upside down mirrors them); grid::OccupancyGrid is SLAM's growing log-odds map, maps::OccupancyMap a
// map_server map (cell values -1/0..100).
#ifndef ALANDR_NODES_CONVERSIONS_H
#define ALANDR_NODES_CONVERSIONS_H

#include <Eigen/Core>
#include <array>
#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/OccupancyGrid.h>
#include <sensor_msgs/LaserScan.h>

#include "alandr/common/pose2d.h"
#include "alandr/grid/occupancy_grid.h"
#include "alandr/localization/localizer.h"
#include "alandr/maps/occupancy_map.h"
#include "alandr/slam/scan_filter.h"

namespace alandr
{
namespace nodes
{
/// LaserScan -> RawScan (no filtering: see slam::filterScan for the validation of every field).
slam::RawScan toRawScan(const sensor_msgs::LaserScan& scan);

/// Yaw (rad) of a quaternion about z; the roll/pitch parts are ignored (planar robot).
double yawOf(double qx, double qy, double qz, double qw);

/// Planar pose from a 3-D transform / pose (z, roll, pitch dropped).
Pose2D toPose2D(const geometry_msgs::Transform& t);
Pose2D toPose2D(const geometry_msgs::Pose& p);

/// A requested pose (restart_mapping_with_new_pose): true and 'out' set when the position is finite and the
/// quaternion finite and non-zero (normalised here, so it need not be a unit one); else false and 'why' (when
/// given) names the bad field and its value. Example: position (1, 2, 0), orientation (0, 0, 0, 2) -> (1, 2, 0);
/// orientation (0, 0, 0, 0) -> false, "orientation (0, 0, 0, 0) is not a rotation".
bool toPose2DChecked(const geometry_msgs::Pose& p, Pose2D& out, std::string* why = nullptr);

/// 3-D messages from a planar pose (z = 0).
geometry_msgs::Transform toTransformMsg(const Pose2D& p);
geometry_msgs::Pose toPoseMsg(const Pose2D& p);

/// 3x3 (x, y, theta) covariance -> row-major 6x6 of geometry_msgs (z, roll, pitch get a large variance).
std::array<double, 36> toCovariance6(const Eigen::Matrix3d& c);

/// Log-odds cells (row-major, x fastest, as GraphSlam::composeMap gives them) -> nav_msgs/OccupancyGrid data and info
/// (header is left to the caller): 0 -> -1 unknown, < 0 -> 0 free, > 0 -> 100 occupied.
void toOccupancyGridMsg(const grid::MapLimits& limits, const std::vector<float>& logodds, nav_msgs::OccupancyGrid& msg);

/// True when a string is a valid, non-empty tf frame id (no leading slash required, no spaces).
bool isValidFrameId(const std::string& frame);

/// The grid's cells and geometry (info.origin's yaw kept). Returns false and sets `error` when the grid is empty or
/// its data size does not match width * height.
bool occupancyMapFromMsg(const nav_msgs::OccupancyGrid& msg, maps::OccupancyMap& map, std::string& error);

/// The map as a message (frame and stamp left to the caller).
nav_msgs::OccupancyGrid occupancyMapToMsg(const maps::OccupancyMap& map);

/// Ranges (float -> double, NaN/inf kept for the core to skip) and their beam angles angle_min + i * increment.
/// Returns false and sets `error` for a non-finite or zero angle_increment, or when the number of ranges minus one is
/// not within one increment of (angle_max - angle_min) / angle_increment (a wrong-length or empty scan). `upside_down`
/// mirrors the angles (a laser mounted with its z axis down).
bool rangeScanFromMsg(const sensor_msgs::LaserScan& msg, bool upside_down, localization::RangeScan& scan,
                      std::string& error);
}  // namespace nodes
}  // namespace alandr

#endif  // ALANDR_NODES_CONVERSIONS_H
