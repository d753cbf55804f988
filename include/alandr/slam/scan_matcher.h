// SPDX-License-Identifier: BSD-3-Clause
// Gauss-Newton scan-to-map matching on a bilinearly interpolated occupancy map (Kohlbrecher, von Stryk, Meyer,
// Klingauf, "A Flexible and Scalable SLAM System with Full 3D Motion Estimation", SSRR 2011, eqs. 4-13).
// Steps for one level: (1) map every scan point s_i (base frame) into the map with the current pose xi = (x, y, th);
// (2) bilinear interpolation of the map value M and its gradient dM/dp at each point (eqs. 5-7); (3) accumulate the
// approximate Hessian H = sum w_i J_i^T J_i and b = sum w_i J_i^T (1 - M_i), J_i = dM/dp * dS_i/dxi (eqs. 10-13),
// with an optional Huber weight w_i and an optional weak prior that pulls towards the seed; (4) xi += H^-1 b, until
// the step is tiny or the iteration budget is spent. Coarse-to-fine matching (MultiResMap) runs this level by level.
#ifndef ALANDR_SLAM_SCAN_MATCHER_H
#define ALANDR_SLAM_SCAN_MATCHER_H

#include <Eigen/Core>
#include <vector>

#include "alandr/common/pose2d.h"
#include "alandr/grid/occupancy_grid.h"

namespace alandr
{
namespace slam
{
/// Map value and gradient at a continuous cell coordinate; gradient in value per cell.
struct MapSample
{
  double value = 0.5;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
};

/// Bilinear interpolation of the grid's matching values between cell centres (centre of cell i at i + 0.5).
/// Outside the grid: the value of an unknown cell (OccupancyGrid::unknownMatchValue), zero gradient.
MapSample interpolate(const grid::OccupancyGrid& grid, const Eigen::Vector2d& p_map);

struct ScanMatcherParams
{
  double huber_delta = 1.0;         ///< residual (1 - M) above which a point is down-weighted; >= 1 disables it
  double prior_weight_trans = 0.0;  ///< weight (per m^2) of a prior pulling x, y towards the seed; 0 disables it
  double prior_weight_rot = 0.0;    ///< weight (per rad^2) of the same prior on the heading
  double min_step_trans_m = 5e-4;   ///< convergence: step below this ...
  double min_step_rot_rad = 5e-4;   ///< ... and below this
  double max_step_trans_m = 0.5;    ///< a single Gauss-Newton step is clamped to this, in cells of the level x 4
};

struct MatchResult
{
  Pose2D pose;                                               ///< base_link in the map frame
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();         ///< approximate Hessian (x, y in m, theta in rad)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  ///< from the Hessian, see covarianceFromHessian()
  double score = 0.0;       ///< mean interpolated map value at the scan points (0 .. 1; 1 = all on walls)
  int iterations = 0;       ///< Gauss-Newton steps taken
  int points = 0;           ///< points inside the map
  bool converged = false;   ///< step fell below the thresholds
  bool degenerate = false;  ///< Hessian not invertible (too few or aligned points)
};

/// Pose covariance sigma^2 H^-1 with sigma^2 the mean squared residual; eigenvalues of H floored so a degenerate
/// direction gets a large (not infinite) variance.
Eigen::Matrix3d covarianceFromHessian(const Eigen::Matrix3d& hessian, double residual_variance);

class ScanMatcher
{
public:
  explicit ScanMatcher(const ScanMatcherParams& params = ScanMatcherParams()) : params_(params) {}
  /// Matches base-frame points (m) against one grid, starting at 'seed' (base_link in map), at most 'iterations'
  /// Gauss-Newton steps. The prior (if enabled) pulls towards 'prior'. With with_covariance false the result's
  /// covariance is left at identity (coarse levels and heading seeds of MultiResMap need only pose and score).
  MatchResult match(const grid::OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_base,
                    const Pose2D& seed, int iterations, const Pose2D& prior, bool with_covariance = true) const;
  MatchResult match(const grid::OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_base,
                    const Pose2D& seed, int iterations) const
  {
    return match(grid, points_base, seed, iterations, seed);
  }
  const ScanMatcherParams& params() const
  {
    return params_;
  }

private:
  ScanMatcherParams params_;
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_SCAN_MATCHER_H
