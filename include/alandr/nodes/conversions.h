// SPDX-License-Identifier: BSD-3-Clause
// The one place where ROS messages meet the ROS-free core types (cartographer_ros msg_conversion.h). Shared:
// the SLAM node owns it, the localiser node may use it read-only.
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

/// Grid -> nav_msgs/OccupancyGrid data and info (header is left to the caller). -1 unknown, 0 free, 100 occupied.
void toOccupancyGridMsg(const grid::OccupancyGrid& grid, nav_msgs::OccupancyGrid& msg);

/// True when a string is a valid, non-empty tf frame id (no leading slash required, no spaces).
bool isValidFrameId(const std::string& frame);
}  // namespace nodes
}  // namespace alandr

#endif  // ALANDR_NODES_CONVERSIONS_H
