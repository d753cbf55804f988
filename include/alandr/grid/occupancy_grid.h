// SPDX-License-Identifier: BSD-3-Clause
// Log-odds occupancy grid (Thrun, Burgard, Fox, "Probabilistic Robotics", sec. 9.2) with hector_mapping's update
// rule (Kohlbrecher et al., SSRR 2011): a beam lowers every cell it crosses by logit(update_factor_free) and raises
// its end cell by logit(update_factor_occupied); within one scan a cell is updated at most once and an end cell
// overrides a free crossing. Log-odds are clamped to +-logodds_clamp so that a changed scene can be re-learned.
// Steps of integrateRay(): (1) Bresenham walk from the sensor cell (for a hit, up to free_margin_m short of the end
// point), (2) free update of each cell not yet touched in this scan, (3) occupied update of the end cell (undoing its
// free update of the same scan). A probability cache (lookup table on the log-odds) is kept for scan matching.
#ifndef ALANDR_GRID_OCCUPANCY_GRID_H
#define ALANDR_GRID_OCCUPANCY_GRID_H

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "alandr/grid/map_limits.h"

namespace alandr
{
namespace grid
{
struct OccupancyGridParams
{
  double update_factor_free = 0.4;      ///< probability of a crossed cell being occupied (hector's default)
  double update_factor_occupied = 0.9;  ///< probability of an end cell being occupied (hector's default)
  double logodds_clamp = 10.0;          ///< |log-odds| limit
  /// Matching field: false = the occupancy probability itself (hector); true = the occupied part of it,
  /// S = max(0, 2p - 1) blurred with a Gaussian of one cell (5 x 5 kernel, normalised to 1 along a straight wall),
  /// saturated as 1 - exp(-S) so that thick or doubled walls keep a gradient: a likelihood-field-like surface whose
  /// basin of convergence is two to three cells at every level.
  bool smooth_match_field = false;
  /// A hit's ray is marked free only up to this far short of its end point (the inverse sensor model's half
  /// obstacle thickness, Probabilistic Robotics table 9.2; 0: up to the end cell, as hector). With range noise the
  /// short readings of a wall then leave its face occupied instead of carving it away, which the long ones cannot
  /// undo: without it the wall is drawn behind its true place and a forward-looking scanner's map too large.
  double free_margin_m = 0.0;
};

/// One cell's update state, 8 bytes so that a ray walk (the memory-bound hot spot of the map update) touches as few
/// cache lines as possible. The value the matcher interpolates lives in a separate dense float array
/// (matchValues()); the smoothed field's running sum (smooth_match_field only) in a third one.
struct Cell
{
  float logodds = 0.0f;  ///< 0 = unknown
  uint32_t mark = 0;     ///< (scan number << 1) | end-cell bit of the last scan that touched the cell
};

/// Allocator for large cell arrays: 2 MB aligned and, on Linux, backed by transparent huge pages, because a ray
/// walking across rows touches a new 4 kB page at nearly every cell (TLB misses dominated the map update).
template <typename T>
struct HugePageAllocator
{
  using value_type = T;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&)
  {
  }
  T* allocate(size_t n);
  void deallocate(T* p, size_t) noexcept;
  bool operator==(const HugePageAllocator&) const
  {
    return true;
  }
  bool operator!=(const HugePageAllocator&) const
  {
    return false;
  }
};

class OccupancyGrid
{
public:
  /// Throws std::invalid_argument when a factor is outside (0, 1), free >= 0.5, occupied <= 0.5 or clamp <= 0.
  OccupancyGrid(const MapLimits& limits, const OccupancyGridParams& params);

  OccupancyGrid(const OccupancyGrid&) = delete;
  OccupancyGrid& operator=(const OccupancyGrid&) = delete;

  const MapLimits& limits() const
  {
    return limits_;
  }
  const OccupancyGridParams& params() const
  {
    return params_;
  }

  /// Starts a new scan: later updates touch each cell at most once until the next call.
  void beginScan();
  /// Integrates one beam given in continuous cell coordinates (see MapLimits::worldToMap); 'hit' false marks only
  /// the crossed cells free (a max-range beam). Parts outside the grid are ignored.
  void integrateRay(const Eigen::Vector2d& from_map, const Eigen::Vector2d& to_map, bool hit);
  /// Applies the free / occupied update to a single cell (in range), with the once-per-scan rule.
  void updateFree(int index);
  void updateOccupied(int index);

  float logOdds(int x, int y) const
  {
    return cells_[static_cast<size_t>(index(x, y))].logodds;
  }
  /// Occupancy probability of a cell, 0.5 when unknown; 0.5 outside the grid.
  float probability(int x, int y) const
  {
    return limits_.contains(Eigen::Vector2i(x, y)) ? probabilityOf(cells_[static_cast<size_t>(index(x, y))].logodds)
                                                   : 0.5f;
  }
  /// Matching field value of a cell never updated: 0.5 (the probability), or 0 with smooth_match_field.
  float unknownMatchValue() const
  {
    return params_.smooth_match_field ? 0.0f : 0.5f;
  }
  /// Matching field value of a cell (see OccupancyGridParams::smooth_match_field); outside the grid, an unknown cell's.
  float matchValue(int x, int y) const
  {
    return limits_.contains(Eigen::Vector2i(x, y)) ? match_[static_cast<size_t>(index(x, y))] : unknownMatchValue();
  }
  /// Raw cell array (row-major, x fastest).
  const Cell* cells() const
  {
    return cells_.data();
  }
  /// Matching values (row-major, x fastest), for the scan matcher's inner loop.
  const float* matchValues() const
  {
    return match_.data();
  }
  /// True when the cell was ever updated.
  bool isKnown(int x, int y) const
  {
    return cells_[static_cast<size_t>(index(x, y))].logodds != 0.0f;
  }
  /// The smallest box of cell indices (inclusive) holding every known cell; empty when none is.
  Eigen::AlignedBox2i knownCells() const;
  int index(int x, int y) const
  {
    return y * limits_.sizeX() + x;
  }

  /// Grows the grid by the given number of cells on each side (>= 0), keeping cell contents in place in the world.
  void grow(int add_left, int add_bottom, int add_right, int add_top);
  /// Shrinks the grid to the box of cell indices 'keep' (inclusive, clipped to the grid; an empty box keeps one
  /// cell), keeping cell contents in place in the world; the memory of the rest is given back.
  void crop(const Eigen::AlignedBox2i& keep);
  /// Forgets everything (all cells unknown).
  void clear();

  double logOddsFree() const
  {
    return l_free_;
  }
  double logOddsOccupied() const
  {
    return l_occ_;
  }

private:
  float probabilityOf(float logodds) const
  {
    const std::vector<float>& lut = *lut_;
    const int half = static_cast<int>(lut.size() / 2);
    const int k = static_cast<int>(logodds * lut_scale_ + (logodds >= 0.0f ? 0.5f : -0.5f)) + half;
    return lut[static_cast<size_t>(std::min(static_cast<int>(lut.size()) - 1, std::max(0, k)))];
  }
  void setLogOdds(int index, Cell& c, float l);
  /// grow() and crop(): the grid becomes nx x ny cells whose cell (0, 0) is the old cell (x0, y0); old cells outside
  /// the new frame are dropped, new ones outside the old grid are unknown.
  void reframe(int x0, int y0, int nx, int ny);
  /// Free update of the cells from (x0, y0) up to, excluding, (x1, y1) (integrateRay's steps 1-2).
  template <bool SMOOTH>
  void walkFree(int x0, int y0, int x1, int y1);
  void splat(int index, float delta);

  MapLimits limits_;
  OccupancyGridParams params_;
  float l_free_;
  float l_occ_;
  std::vector<Cell, HugePageAllocator<Cell>> cells_;
  std::vector<float, HugePageAllocator<float>> match_;
  std::vector<float, HugePageAllocator<float>> field_sum_;  ///< smoothed field before saturation (smooth only)
  uint32_t scan_mark_ = 2;  ///< scan number << 1 (even; the low bit of a cell mark flags an end cell)
  std::shared_ptr<const std::vector<float>> lut_;  ///< probability by quantised log-odds (shared by equal clamps)
  float lut_scale_;
  float kernel_[5][5];  ///< smoothing kernel, see smooth_match_field
};
}  // namespace grid
}  // namespace alandr

#endif  // ALANDR_GRID_OCCUPANCY_GRID_H
