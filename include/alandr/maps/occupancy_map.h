// SPDX-License-Identifier: BSD-3-Clause
// A static occupancy map as nav_msgs/OccupancyGrid carries it and map_server serves it: row-major cells, row 0 at the
// bottom (smallest y), values -1 (unknown), 0 (free) ... 100 (occupied). ROS-free: the node converts it to and from
// the message; the map file I/O (map_file.h) and the localiser's sensor model read it.
#ifndef ALANDR_MAPS_OCCUPANCY_MAP_H
#define ALANDR_MAPS_OCCUPANCY_MAP_H

#include <cmath>
#include <cstdint>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace maps
{
/// Cell value of an unknown cell (nav_msgs/OccupancyGrid convention).
constexpr int8_t CELL_UNKNOWN = -1;
/// Cell value of a free cell.
constexpr int8_t CELL_FREE = 0;
/// Cell value of an occupied cell.
constexpr int8_t CELL_OCCUPIED = 100;

struct OccupancyMap
{
  int width = 0;             ///< cells along the map's x axis
  int height = 0;            ///< cells along the map's y axis
  double resolution = 0.0;   ///< m per cell
  Pose2D origin;             ///< pose of cell (0, 0)'s outer corner in the map frame (map_server's "origin")
  std::vector<int8_t> data;  ///< width * height values, index = y * width + x

  /// True when (cx, cy) is a cell of the map.
  bool contains(int cx, int cy) const
  {
    return cx >= 0 && cy >= 0 && cx < width && cy < height;
  }

  /// Value of cell (cx, cy). Precondition: contains(cx, cy).
  int8_t at(int cx, int cy) const
  {
    return data[static_cast<size_t>(cy) * static_cast<size_t>(width) + static_cast<size_t>(cx)];
  }

  /// Centre of cell (cx, cy) in the map frame (m). Example: origin (1, 2, 0), resolution 0.5: cell (0, 0) ->
  /// (1.25, 2.25).
  Eigen::Vector2d cellCenter(int cx, int cy) const
  {
    return transformPoint(origin, Eigen::Vector2d((cx + 0.5) * resolution, (cy + 0.5) * resolution));
  }

  /// The cell holding map-frame point p (may lie outside the map: check contains()). A point on a border between
  /// two cells belongs to the upper one, as floor() gives.
  void worldToCell(const Eigen::Vector2d& p, int& cx, int& cy) const
  {
    const Eigen::Vector2d q = transformPoint(inverse(origin), p);
    cx = static_cast<int>(std::floor(q.x() / resolution));
    cy = static_cast<int>(std::floor(q.y() / resolution));
  }
};
}  // namespace maps
}  // namespace alandr

#endif  // ALANDR_MAPS_OCCUPANCY_MAP_H
