// SPDX-License-Identifier: BSD-3-Clause
// An AMCL-like localiser without ROS: amcl_node's laserReceived() logic around the particle filter.
//
// For each scan with the odometry pose of the base at the scan's time: (1) reject a malformed scan (ranges/angles of
// different lengths, non-finite odometry) and flag time going backwards (the odometry pose, not the stamp, gives the
// motion, so a looping bag's odometry jump is applied as motion with its large noise); (2) gate: filter only after
// update_min_d of travel or update_min_a of rotation since the last filter update (or when forced: first scan, new
// initial pose, nomotion request); (3) predict with the odometry model over the motion since the last update; (4) take
// every k-th beam (amcl's laser_max_beams step), dropping NaN, inf, below laser_min_range and at/above laser_max_range
// readings, as endpoints in base_link; (5) update with the likelihood field (annealed while the particles are spread,
// see laser_sigma_hit_max); (6) estimate the pose from the best cluster; (7) resample every resample_interval updates,
// with recovery particles only while the set is compact (position spread <= 0.5 m), and roughen the resampled set
// while annealing.
// Between updates the pose follows the odometry through the map->odom transform.
#ifndef ALANDR_LOCALIZATION_LOCALIZER_H
#define ALANDR_LOCALIZATION_LOCALIZER_H

#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alandr/common/pose2d.h"
#include "alandr/localization/likelihood_field.h"
#include "alandr/localization/motion_model.h"
#include "alandr/localization/particle_filter.h"
#include "alandr/maps/occupancy_map.h"

namespace alandr
{
namespace localization
{
/// Every parameter under amcl's name, with amcl's default. Units: m, rad, unitless.
struct LocalizerParams
{
  // Filter
  int min_particles = 100;
  int max_particles = 5000;
  double kld_err = 0.01;
  double kld_z = 0.99;
  double update_min_d = 0.2;       ///< m of travel between filter updates
  double update_min_a = PI / 6.0;  ///< rad of rotation between filter updates
  int resample_interval = 2;       ///< filter updates between resamplings
  double resample_min_ess = 0.0;   ///< not in amcl: resample only below this fraction of N effective samples (0: off)
  double recovery_alpha_slow = 0.0;
  double recovery_alpha_fast = 0.0;
  double recovery_min_fraction = 0.7;  ///< not in amcl: dead band of the random fraction (recovery.h)
  // Laser model
  std::string laser_model_type = "likelihood_field";
  int laser_max_beams = 30;
  double laser_z_hit = 0.95;
  double laser_z_rand = 0.05;
  double laser_sigma_hit = 0.2;              ///< m
  double laser_likelihood_max_dist = 2.0;    ///< m
  double laser_min_range = -1.0;             ///< m; <= 0: the scan's range_min
  double laser_max_range = -1.0;             ///< m; <= 0: the scan's range_max
  bool laser_likelihood_interpolate = true;  ///< not in amcl: bilinear field lookup (likelihood_field.h)
  /// m; not in amcl: upper bound of the annealed sigma of likelihood_field_prob (see processScan); <= laser_sigma_hit
  /// turns annealing off.
  double laser_sigma_hit_max = -1.0;
  /// Not in amcl: a scan whose best particle fits worse than the running reference fit by more than this (mean log
  /// likelihood per beam, likelihood_field_prob only) is an outlier scan: a person in front of the laser, a glitch.
  /// It is ridden through on the odometry (no reweighting, no resampling, recovery not fed), for at most
  /// laser_outlier_max_scans in a row, after which the filter believes the scans again. 0: off.
  double laser_outlier_drop = 0.0;
  int laser_outlier_max_scans = 10;
  // Odometry model
  double odom_alpha1 = 0.2;
  double odom_alpha2 = 0.2;
  double odom_alpha3 = 0.2;
  double odom_alpha4 = 0.2;
  double odom_outlier_fraction = 0.0;     ///< not in amcl: motion_model.h, OdometryMotionParams::outlier_fraction
  double odom_outlier_radius_gain = 2.0;  ///< not in amcl: OdometryMotionParams::outlier_radius_gain
};

/// Throws std::invalid_argument naming the first parameter out of range.
void validate(const LocalizerParams& params);

/// One laser scan in the laser frame.
struct RangeScan
{
  double stamp = 0.0;          ///< s
  std::vector<double> ranges;  ///< m; NaN, +-inf and out-of-range values are skipped
  std::vector<double> angles;  ///< rad, one per range
  double range_min = 0.0;      ///< m, the sensor's limits
  double range_max = 0.0;
};

/// What processScan() did.
struct ScanOutcome
{
  enum class Status
  {
    UPDATED,         ///< the filter ran
    NOT_MOVED,       ///< gated: too little motion since the last update; the pose follows the odometry
    NO_VALID_BEAMS,  ///< no usable beam: nothing learned, the motion is kept for the next update
    REJECTED         ///< malformed input, see message
  };
  Status status = Status::REJECTED;
  std::string message;     ///< why a scan was rejected or skipped, or a warning (time jump)
  bool time_jump = false;  ///< the stamp went backwards (the scan is still used)
  bool resampled = false;
  int random_particles = 0;  ///< recovery particles drawn at this resampling
  int beams_used = 0;
  int particles = 0;              ///< particles after this scan
  double likelihood_scale = 1.0;  ///< annealing factor (sigma_hit / sigma_eff)^2 applied at this update
  double best_fit = 0.0;          ///< the best particle's mean log likelihood per beam (unscaled)
  double reference_fit = 0.0;     ///< the reference best_fit was compared with (laser_outlier_drop); 0: none yet
  bool outlier_scan = false;      ///< ridden through as an outlier scan: weights and particles' fit not changed
  double w_slow = 0.0;            ///< recovery monitor's long-term average of the per-beam likelihood
  double w_fast = 0.0;            ///< and its short-term average (random particles while w_fast < w_slow)
  Pose2D pose;                    ///< map -> base_link at the scan
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

class Localizer
{
public:
  /// Throws std::invalid_argument on bad parameters or an empty map. The filter starts at the map frame's origin with
  /// a zero covariance until setInitialPose() or globalLocalization() is called.
  Localizer(const maps::OccupancyMap& map, const LocalizerParams& params, std::mt19937 rng);
  ~Localizer();
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  /// Pose of the laser in base_link (default: identity).
  void setLaserPose(const Pose2D& laser_in_base);

  /// Restarts the filter from N(pose, cov) (map frame); the next scan updates without motion.
  void setInitialPose(const Pose2D& pose, const Eigen::Matrix3d& cov);

  /// Restarts the filter with max_particles poses uniform over the map's free cells (amcl's global_localization).
  void globalLocalization();

  /// The next scan updates the filter even without motion (amcl's request_nomotion_update).
  void requestNoMotionUpdate();

  /// Feeds one scan with the odom-frame pose of the base at the scan's stamp. Never throws on bad data.
  ScanOutcome processScan(const RangeScan& scan, const Pose2D& odom_pose);

  /// T_map_odom from the last update (identity before any).
  Pose2D mapToOdom() const
  {
    return map_to_odom_;
  }
  Pose2D pose() const
  {
    return pose_;
  }
  const Eigen::Matrix3d& covariance() const
  {
    return covariance_;
  }
  const std::vector<Particle>& particles() const
  {
    return filter_.particles();
  }
  const LocalizerParams& params() const
  {
    return params_;
  }

  /// Uniform sample over the map's free cells (a random pose inside a random free cell, uniform heading).
  Pose2D randomFreePose(std::mt19937& rng) const;

private:
  /// processScan's steps. acceptInput: false when the scan or odometry is unusable (out.message says why).
  bool acceptInput(const RangeScan& scan, const Pose2D& odom_pose, ScanOutcome& out);
  /// The subsampled beams' end points in base_link into endpoints_; false when the range limits are unusable.
  bool selectBeams(const RangeScan& scan, double& max_range, ScanOutcome& out);
  /// The annealing scale of the log likelihood (1 once converged); updates converged_.
  double annealingScale();
  void resampleIfDue(const SensorUpdateStats& stats, double scale, ScanOutcome& out);
  /// Whether a scan whose best particle fits `best_fit` per beam is applied (laser_outlier_drop).
  bool acceptFit(double best_fit);
  void ensureField(double max_range);
  void estimate();
  void roughen(double sigma);

  LocalizerParams params_;
  maps::OccupancyMap map_;
  std::mt19937 rng_;
  OdometryMotionModel motion_;
  ParticleFilter filter_;
  std::unique_ptr<LikelihoodField> field_;
  LaserModelType model_type_;
  std::vector<int> free_cells_;
  Pose2D laser_in_base_;

  bool have_odom_ = false;
  Pose2D last_update_odom_;
  double last_stamp_ = 0.0;
  bool have_stamp_ = false;
  bool force_update_ = true;
  int updates_since_resample_ = 0;
  Pose2D pose_;
  Eigen::Matrix3d covariance_ = Eigen::Matrix3d::Zero();
  Pose2D map_to_odom_;
  bool converged_ = false;      ///< the set was compact (localised) at the last update
  double reference_fit_ = 0.0;  ///< running average of the best per-beam fit of accepted, converged updates
  bool have_reference_fit_ = false;
  int outlier_run_ = 0;  ///< outlier scans ridden through in a row
  std::vector<Eigen::Vector2d> endpoints_;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_LOCALIZER_H
