// SPDX-License-Identifier: BSD-3-Clause
// Multi-resolution occupancy map (hector_mapping's MapRepMultiMap): level 0 has the finest cells, level l has cells
// 2^l times larger, all levels cover the same world rectangle and are updated from the same scans. Matching runs
// coarse to fine, each level seeded with the previous level's estimate (Kohlbrecher et al. 2011, sec. IV-C).
// The map grows on demand (in steps that keep all levels aligned) when scan end points come near its edge.
#ifndef ALANDR_SLAM_MULTI_RES_MAP_H
#define ALANDR_SLAM_MULTI_RES_MAP_H

#include <memory>
#include <vector>

#include "alandr/grid/occupancy_grid.h"
#include "alandr/slam/scan_matcher.h"

namespace alandr
{
namespace slam
{
/// What happened to the map's extent during an update.
struct MapExtentEvent
{
  bool grown = false;      ///< the map was enlarged (limits = the new finest-level limits)
  bool near_edge = false;  ///< end points fell within the margin of the edge (or outside) and the map may not grow
  int points_outside = 0;  ///< end points that could not be integrated
  grid::MapLimits limits;  ///< finest-level limits after the update
};

/// Optional heading search on the coarsest level (off when range_rad is 0).
struct RotationSearch
{
  double range_rad = 0.0;  ///< seeds at prediction +- k * step_rad up to this
  double step_rad = 0.0;
  double score_margin = 0.02;  ///< a seed must beat the prediction's result by this mean map value
};

class MultiResMap
{
public:
  /// 'finest' gives resolution, origin and size of level 0; sizes are rounded up to a multiple of 2^(levels-1).
  /// Levels l >= smooth_from_level use the smoothed matching field (params.smooth_match_field is ignored);
  /// a negative value keeps params.smooth_match_field on every level. Throws std::invalid_argument when levels < 1.
  MultiResMap(const grid::MapLimits& finest, int levels, const grid::OccupancyGridParams& params,
              int smooth_from_level = -1);

  MultiResMap(const MultiResMap&) = delete;
  MultiResMap& operator=(const MultiResMap&) = delete;

  int levels() const
  {
    return static_cast<int>(grids_.size());
  }
  const grid::OccupancyGrid& level(int l) const
  {
    return *grids_[static_cast<size_t>(l)];
  }
  const grid::OccupancyGrid& finest() const
  {
    return *grids_.front();
  }

  /// Coarse-to-fine matching: iterations[l] Gauss-Newton steps on level l (missing entries use the last one).
  /// With a RotationSearch the coarsest level is also started from other headings and the best score is kept.
  /// With seed_check_margin >= 0 the result is checked against the seed on the finest level: where the seed's score
  /// is more than the margin above the result's (the coarse levels can pull a scan that overlaps the map little into
  /// a fit worse than where it started), the finest level is matched again from the seed and the better of the two
  /// kept, or the seed itself (no iterations) when that one too ends more than the margin below it. So the result
  /// never scores more than the margin below the seed. Returns the finest level's result (iterations summed over
  /// levels).
  MatchResult match(const ScanMatcher& matcher, const std::vector<Eigen::Vector2d>& points_base, const Pose2D& seed,
                    const std::vector<int>& iterations, const Pose2D& prior,
                    const RotationSearch& search = RotationSearch(), double seed_check_margin = -1.0) const;

  /// Integrates a scan: end points (base frame, m) seen from 'laser_in_map' by the robot at 'base_in_map'.
  /// With allow_grow the map is first enlarged to hold every end point plus margin_m.
  MapExtentEvent integrate(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& base_in_map,
                           const Pose2D& laser_in_map, bool allow_grow, double margin_m);

  void clear();
  /// Drops every level but the finest and crops that to the box of its known cells and 3 cells more, for a map that
  /// is no longer matched coarse to fine or updated (a finished submap: the loop-closure search and the composed map
  /// read its finest level only). A match reads the same values as before: outside the grid is unknown, as the
  /// cells cropped were, and the bilinear stencil (1 cell) and a smoothed field's kernel (2 cells) stay inside. The
  /// map stays valid: a one-level map, matched and updated on that level (it grows again when a scan needs it).
  void keepFinestOnly();

private:
  std::vector<std::unique_ptr<grid::OccupancyGrid>> grids_;
  // Per-scan scratch space, kept to avoid allocations in the per-scan path (contents meaningless between calls).
  mutable std::vector<Eigen::Vector2d> sparse_buffer_;
  std::vector<Eigen::Vector2d> world_buffer_;
  std::vector<double> skip_buffer_;
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_MULTI_RES_MAP_H
