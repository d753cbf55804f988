// SPDX-License-Identifier: BSD-3-Clause
// A reference occupancy map from scans taken at known poses (e.g. a CARMEN log's corrected poses), by ray casting with
// the counting model (Prob. Robotics sec. 9.2's "frequency" estimate): every beam's end cell counts a hit, every cell
// its Bresenham line crosses before the end counts a miss; no-return readings are skipped. A cell is occupied when
// hits / (hits + misses) >= occupied_fraction, free when it was crossed but not occupied, otherwise unknown.
// The grid is aligned with the map frame (origin yaw 0) and covers every endpoint and pose plus a margin.
#ifndef ALANDR_LOCALIZATION_REFERENCE_MAP_H
#define ALANDR_LOCALIZATION_REFERENCE_MAP_H

#include <vector>

#include "alandr/common/pose2d.h"
#include "alandr/maps/occupancy_map.h"

namespace alandr
{
namespace localization
{
struct ReferenceMapParams
{
  double resolution = 0.05;         ///< m per cell
  double margin = 1.0;              ///< m of unknown border around the data
  double max_range = 50.0;          ///< m; readings at or above it (and NaN, <= 0) are no-returns, skipped
  double occupied_fraction = 0.25;  ///< hits / (hits + misses) from which a cell is occupied
};

/// One scan at its known pose: the laser's pose in the map and its ranges/angles in the laser frame.
struct PosedScan
{
  Pose2D laser_pose;  ///< T_map_laser
  const std::vector<double>* ranges = nullptr;
  const std::vector<double>* angles = nullptr;
};

/// Builds the map. Throws std::invalid_argument on no scans, null/mismatched range vectors or resolution <= 0.
maps::OccupancyMap buildReferenceMap(const std::vector<PosedScan>& scans, const ReferenceMapParams& params);
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_REFERENCE_MAP_H
