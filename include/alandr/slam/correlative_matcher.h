// SPDX-License-Identifier: BSD-3-Clause
// Fast correlative scan matching by branch and bound over precomputed multi-resolution max grids, for loop-closure
// search in a finished map (Olson, "Real-Time Correlative Scan Matching", ICRA 2009; Hess, Kohler, Rapp,
// Andor, "Real-Time Loop Closure in 2D LIDAR SLAM", ICRA 2016, sec. V, as in cartographer's
// FastCorrelativeScanMatcher2D). The score of a pose is the mean occupancy probability of the cells hit by the scan
// points; the search finds the best pose on a lattice of one-cell translations and fixed heading steps, exactly (the
// same best score as an exhaustive search of that lattice). Steps: (1) once per map, for each level h = 0 ..
// depth-1, a grid whose cell (x, y) holds the maximum of the map over the 2^h x 2^h cells [x, x+2^h) x [y, y+2^h)
// (level h from level h-1 by the maximum of two windows of half the width, along x then y: O(cells)), so that the
// level-h score of a lattice offset bounds from above the score of every offset in the 2^h x 2^h block it starts; (2)
// per query, the scan is rotated to every heading of the window and its points discretised to cells once; (3) every
// block of the coarsest level is scored and the blocks are sorted best first; (4) depth-first branch and bound: a block
// is split into its four children one level down, which are scored, sorted and searched in turn, and a block whose
// bound does not beat the best leaf found so far (initially min_score) is pruned with all its successors in the sorted
// list.
#ifndef ALANDR_SLAM_CORRELATIVE_MATCHER_H
#define ALANDR_SLAM_CORRELATIVE_MATCHER_H

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "alandr/common/pose2d.h"
#include "alandr/grid/map_limits.h"
#include "alandr/grid/occupancy_grid.h"

namespace alandr
{
namespace slam
{
struct CorrelativeMatcherParams
{
  double linear_window_m = 1.0;        ///< search +- this in x and in y around the seed
  double angular_window_rad = 0.5236;  ///< search +- this in heading around the seed (30 deg); at most pi
  double angular_step_rad = 0.0;   ///< 0: from the scan's farthest point, so that it moves at most one cell per step
  int branch_and_bound_depth = 7;  ///< precomputed levels (level h: max over 2^h x 2^h cells), 1 .. 12
  double min_score = 0.55;  ///< best candidate's mean cell probability must reach this, else found = false; [0, 1]
  double unknown_probability = 0.1;  ///< value of unknown cells and of everything outside the grid; [0, 1]
  /// Throws std::invalid_argument naming the parameter and value.
  void validate() const;
};

struct CorrelativeMatch
{
  bool found = false;
  Pose2D pose;                 ///< base pose in the grid's world frame (best candidate, on the search lattice)
  double score = 0.0;          ///< mean probability over the scan points at pose
  long candidates_scored = 0;  ///< candidates whose score was evaluated (all levels) - shows the pruning
  long lattice_size = 0;       ///< candidates of the full search lattice (headings x offsets), what brute force scores
  double angular_step_rad = 0.0;  ///< heading step of the lattice used (the parameter, or derived from the scan)
  /// match() only: the best pose lies on the border of the search window (an outermost offset in x or y, or an
  /// outermost heading), so the window may not contain the score's peak: a better pose may lie just outside.
  bool at_window_edge = false;
};

/// Branch-and-bound correlative matcher of one finished map (e.g. one submap). The map is copied into compact
/// grids at construction (one byte per cell and level: probabilities quantised to 0 .. 255), so the OccupancyGrid
/// may be dropped afterwards. Only the bounding box of its ever-updated cells is copied (limits() is that box):
/// the cells outside it are unknown, and score as the outside of the grid does. Cell value: the cell's occupancy
/// probability when it was ever updated, else params.unknown_probability (0.1 by default: an unexplored cell is not
/// evidence of a wall, and a scan placed over unknown space should lose to one placed on the walls it saw); points
/// outside the grid get that value as well. Scores are means of the quantised values over the scan's finite points
/// (non-finite points are ignored).
///
/// Search lattice (what "exact" refers to): headings theta_k, positions seed + (i, j) * resolution (local mode) or
/// the cell centres of the grid (global mode); see match() and matchGlobal(). Stateless queries: one matcher may
/// serve several threads at once.
class CorrelativeMatcher
{
public:
  /// Precomputes the max grids of a finished map (its occupancy probabilities; unknown cells count as
  /// params.unknown_probability, 0.1 by default). Throws std::invalid_argument on bad params.
  CorrelativeMatcher(const grid::OccupancyGrid& grid, const CorrelativeMatcherParams& params);

  // Heavy (about depth x cells bytes): no copies; moves are fine (e.g. a std::vector of matchers, one per submap).
  CorrelativeMatcher(const CorrelativeMatcher&) = delete;
  CorrelativeMatcher& operator=(const CorrelativeMatcher&) = delete;
  CorrelativeMatcher(CorrelativeMatcher&&) = default;
  CorrelativeMatcher& operator=(CorrelativeMatcher&&) = default;

  /// points_base: scan end points in the base frame (m); seed: base pose in the grid's world frame.
  /// Lattice: headings seed.theta + k * step for |k| <= K = ceil(angular_window_rad / step), step = angular_step_rad
  /// or, when that is 0, acos(1 - r^2 / (2 d^2)) with r the resolution and d the farthest point's range (at least r);
  /// positions (seed.x + i * r, seed.y + j * r) for |i|, |j| <= N = ceil(linear_window_m / r). Returns the lattice
  /// pose of highest score when that score reaches min_score (found = true); otherwise found = false, pose = seed and
  /// score = 0 (the pruning never evaluates the poses below min_score, so their best is not known). No points: not
  /// found.
  CorrelativeMatch match(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& seed) const;
  /// The same with other windows than the params' (validated as they are: linear >= 0, angular in [0, pi]).
  CorrelativeMatch match(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& seed, double linear_window_m,
                         double angular_window_rad) const;

  /// Global mode (no prior, e.g. relocalisation): the whole grid, every heading. Lattice: headings k * 2 pi / M,
  /// k = 0 .. M-1, M = ceil(2 pi / step) (step as in match()); positions the centres of all cells of limits(). The
  /// windows of the params are not used. Not found: pose = (0, 0, 0), score = 0.
  CorrelativeMatch matchGlobal(const std::vector<Eigen::Vector2d>& points_base) const;

  /// Score of one pose, as the search computes it: the mean quantised cell value at the cells of the transformed
  /// finite points (0 without any). For checks and for re-scoring a candidate.
  double scoreAt(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& pose) const;

  const grid::MapLimits& limits() const
  {
    return limits_;
  }
  const CorrelativeMatcherParams& params() const
  {
    return params_;
  }
  /// Bytes held by the precomputed grids (all levels).
  size_t memoryBytes() const;

private:
  /// One precomputed level of width w = 2^h: cell (x, y) of the map's cell indices holds the maximum of the map over
  /// [x, x + w) x [y, y + w) (outside the map: the unknown value). Every level is stored on one layout, that of the
  /// coarsest (width W): x, y in [-(W-1), size), row-major, x fastest, (x, y) at (y + W - 1) * stride_ + x + W - 1;
  /// a block of a finer level that starts below -(w-1) lies wholly off the map and holds the unknown value.
  using MaxGrid = std::vector<uint8_t>;
  struct Candidate;
  struct Lattice;
  struct ScanCells;

  /// Runs steps (2)-(4) of the file comment on a lattice.
  CorrelativeMatch search(const std::vector<Eigen::Vector2d>& points_base, const Lattice& lattice) const;
  /// Depth-first branch and bound over the sorted candidates [begin, end) of 'level'; returns the best leaf whose
  /// score exceeds 'threshold' (a candidate with heading index -1 when none does).
  Candidate branchAndBound(const Lattice& lattice, const ScanCells& cells, const Candidate* begin, const Candidate* end,
                           int level, int threshold, long& scored) const;
  /// Sum of the level's values at the cells of heading k's points, shifted by (dx, dy) cells.
  int scoreCells(const MaxGrid& level, const ScanCells& cells, size_t k, int dx, int dy) const;
  /// The level's value at cell (x, y) of the map's cell indices (the unknown value outside the stored range).
  uint8_t valueAt(const MaxGrid& level, int x, int y) const;
  /// The heading step for these points (params.angular_step_rad, or derived from the farthest point).
  double angularStep(const std::vector<Eigen::Vector2d>& points_base) const;

  grid::MapLimits limits_;
  CorrelativeMatcherParams params_;
  uint8_t unknown_value_ = 0;    ///< quantised params.unknown_probability
  int pad_ = 0;                  ///< W - 1, W the coarsest level's width
  int stride_ = 0;               ///< cells per stored row: limits_.sizeX() + pad_
  int rows_ = 0;                 ///< stored rows: limits_.sizeY() + pad_
  std::vector<MaxGrid> levels_;  ///< levels_[h]: width 2^h
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_CORRELATIVE_MATCHER_H
