// SPDX-License-Identifier: BSD-3-Clause
// Message <-> core-type conversions of the localisation nodes (localizer_node, map_server, map_saver):
// nav_msgs/OccupancyGrid <-> maps::OccupancyMap, sensor_msgs/LaserScan -> localization::RangeScan. Poses and
// transforms use the shared conversions of nodes/conversions.h (toPose2D, toPoseMsg, toTransformMsg).
#ifndef ALANDR_NODES_LOCALIZATION_CONVERSIONS_H
#define ALANDR_NODES_LOCALIZATION_CONVERSIONS_H

#include <string>

#include <nav_msgs/OccupancyGrid.h>
#include <sensor_msgs/LaserScan.h>

#include "alandr/common/pose2d.h"
#include "alandr/localization/localizer.h"
#include "alandr/maps/occupancy_map.h"
#include "alandr/nodes/conversions.h"

namespace alandr
{
namespace nodes
{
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
