// SPDX-License-Identifier: BSD-3-Clause
// Trajectory error metrics for 2-D SLAM / localisation against a reference track (e.g. CARMEN corrected poses).
//
// ATE: position RMSE after the rigid 2-D alignment (rotation + translation, no scale; Horn/Umeyama closed form) of
// the estimate onto the reference, and without alignment. Scale: the estimate's size against the reference's, from
// the least-squares similarity alignment (Umeyama): a map drawn too large or too small.
// RPE (Kuemmerle et al., "On measuring the accuracy of SLAM algorithms", Auton. Robots 2009): for every i, j is the
// first index after i with >= rpe_distance_m of reference travel; the error of the estimated relative motion
// inverse(E_i) E_j against inverse(R_i) R_j gives a translational (m) and an absolute rotational (deg) error; mean and
// std over all pairs. Lost: the fraction of consecutive pairs (k, k+1) whose relative-motion error exceeds
// lost_trans_m or lost_rot_deg is above lost_fraction.
#ifndef ALANDR_EVAL_TRAJECTORY_METRICS_H
#define ALANDR_EVAL_TRAJECTORY_METRICS_H

#include <limits>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace eval
{
struct MetricsParams
{
  double rpe_distance_m = 1.0;  ///< reference travel between RPE pose pairs
  double lost_trans_m = 0.3;    ///< a consecutive pair is "off" above this translational error ...
  double lost_rot_deg = 10.0;   ///< ... or above this rotational error
  double lost_fraction = 0.02;  ///< lost when more than this fraction of consecutive pairs is off
};

struct TrajectoryErrors
{
  int poses = 0;
  double ate_rmse_m = 0.0;            ///< after rigid 2-D alignment
  double ate_unaligned_rmse_m = 0.0;  ///< in the estimate's own frame (meaningful when frames coincide)
  Pose2D alignment;                   ///< T_ref_est applied to the estimate for the aligned ATE
  /// The estimate's size against the reference's (1.002: 0.2 % too large); NaN with fewer than 2 poses or no spread
  double estimate_scale = std::numeric_limits<double>::quiet_NaN();
  int rpe_pairs = 0;
  double rpe_trans_mean_m = 0.0, rpe_trans_std_m = 0.0;
  double rpe_rot_mean_deg = 0.0, rpe_rot_std_deg = 0.0;
  int off_pairs = 0;  ///< consecutive pairs above the lost thresholds
  double off_fraction = 0.0;
  bool lost = false;
};

/// Computes every metric above. Throws std::invalid_argument when the sizes differ.
TrajectoryErrors evaluateTrajectory(const std::vector<Pose2D>& estimate, const std::vector<Pose2D>& reference,
                                    const MetricsParams& params = MetricsParams());
}  // namespace eval
}  // namespace alandr

#endif  // ALANDR_EVAL_TRAJECTORY_METRICS_H
