// SPDX-License-Identifier: BSD-3-Clause
// Message <-> core-type conversions of the localisation nodes (localizer_node, map_server, map_saver):
// nav_msgs/OccupancyGrid <-> maps::OccupancyMap, sensor_msgs/LaserScan -> localization::RangeScan, poses.
// They belong with the shared conversions (nodes/conversions.h); they live here until that file takes them.
#ifndef ALANDR_NODES_LOCALIZATION_CONVERSIONS_H
#define ALANDR_NODES_LOCALIZATION_CONVERSIONS_H

#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Quaternion.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/OccupancyGrid.h>
#include <sensor_msgs/LaserScan.h>

#include "alandr/common/pose2d.h"
#include "alandr/localization/localizer.h"
#include "alandr/maps/occupancy_map.h"

namespace alandr
{
namespace nodes
{
/// Yaw of a quaternion (rotation about z), rad.
double yawOf(const geometry_msgs::Quaternion& q);

/// A rotation of `yaw` rad about z.
geometry_msgs::Quaternion quaternionFromYaw(double yaw);

Pose2D poseFromMsg(const geometry_msgs::Pose& pose);
geometry_msgs::Pose poseToMsg(const Pose2D& pose);
Pose2D poseFromTransform(const geometry_msgs::Transform& transform);
geometry_msgs::Transform transformFromPose(const Pose2D& pose);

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

#endif  // ALANDR_NODES_LOCALIZATION_CONVERSIONS_H
