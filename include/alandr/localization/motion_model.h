// SPDX-License-Identifier: BSD-3-Clause
// Odometry motion model: sample_motion_model_odometry, Prob. Robotics (Thrun, Burgard, Fox 2005) p. 136, Table 5.6.
//
// The odometry increment from odom_prev to odom_now is split into a rotation delta_rot1 towards the direction of
// travel, a translation delta_trans and a final rotation delta_rot2. Each is perturbed by zero-mean Gaussian noise
// whose variance grows with the motion (alpha1: rotation from rotation, alpha2: rotation from translation, alpha3:
// translation from translation, alpha4: translation from rotation), and the noisy increment is applied to the
// particle's own heading. As in ROS amcl (and nav2's differential_motion_model.cpp), the rotation noise of a backwards
// move is measured from the reversed direction, and delta_rot1 is zero for a move shorter than 1 cm so that a turn in
// place does not inject a spurious large rotation. Unlike amcl, the translation noise of a turn in place (the alpha4
// slip) is drawn in a uniformly random direction, not along the particle's heading: such a move has no direction of
// travel, and a base that slides sideways while it turns on the spot must stay covered by the particles. Also not in
// amcl: a share outlier_fraction of the samples is an odometry outlier (the wheels spun, slipped or were misread): its
// heading changes as the odometry says, but its position is anywhere in a disc of radius outlier_radius_gain times the
// reported translation around the particle (uniform; at least OUTLIER_MIN_RADIUS_M), so that a base that backs up
// while the odometry reports driving on stays covered; the scans then tell which particles were right.
#ifndef ALANDR_LOCALIZATION_MOTION_MODEL_H
#define ALANDR_LOCALIZATION_MOTION_MODEL_H

#include <random>
#include <vector>

#include "alandr/common/pose2d.h"
#include "alandr/localization/particle.h"

namespace alandr
{
namespace localization
{
/// Noise of the odometry model (amcl's odom_alpha1..4), unitless variance gains.
struct OdometryMotionParams
{
  double alpha1 = 0.2;  ///< rotation noise from rotation
  double alpha2 = 0.2;  ///< rotation noise from translation
  double alpha3 = 0.2;  ///< translation noise from translation
  double alpha4 = 0.2;  ///< translation noise from rotation
  /// Not in amcl: the share of particles that take an odometry outlier instead of the increment (see
  /// OdometryMotionModel::sampleAll); 0 is amcl's model.
  double outlier_fraction = 0.0;
  /// m per m of reported translation: the radius of an outlier's displacement disc (at least OUTLIER_MIN_RADIUS_M).
  double outlier_radius_gain = 2.0;
};

/// The decomposition of an odometry increment (Prob. Robotics p. 136, lines 2-4) and the noise standard deviations
/// of its three parts (lines 5-7; the book writes them as variances). Exposed for tests and diagnostics.
struct OdometryIncrement
{
  double rot1 = 0.0;   ///< rad
  double trans = 0.0;  ///< m
  double rot2 = 0.0;   ///< rad
  double sigma_rot1 = 0.0, sigma_trans = 0.0, sigma_rot2 = 0.0;
  /// trans < IN_PLACE_TRANSLATION_M: a turn in place, rot1 = 0; sampleIncrement() gives the sampled translation (the
  /// slip) a uniformly random direction instead of the particle's heading.
  bool in_place = false;
};

/// m: a shorter odometry translation has no meaningful direction; the move is a turn in place (amcl: 0.01 m).
constexpr double IN_PLACE_TRANSLATION_M = 0.01;

/// m: the smallest radius of an outlier's displacement disc, for a reported move of (almost) zero.
constexpr double OUTLIER_MIN_RADIUS_M = 0.05;

/// Decomposes the motion from odom_prev to odom_now (both odom-frame poses of the base). Example: from (0, 0, 0)
/// to (1, 1, pi/2): rot1 = pi/4, trans = sqrt(2), rot2 = pi/4.
OdometryIncrement decomposeOdometry(const Pose2D& odom_prev, const Pose2D& odom_now,
                                    const OdometryMotionParams& params);

/// A motion model moves one pose hypothesis by a random sample of the motion the odometry reports.
class MotionModel
{
public:
  virtual ~MotionModel() = default;
  /// Returns a sample of the pose reached from `pose` (map frame) given the odometry poses before and after.
  virtual Pose2D sample(const Pose2D& pose, const Pose2D& odom_prev, const Pose2D& odom_now,
                        std::mt19937& rng) const = 0;
  /// Moves every particle by its own sample (the filter's prediction step). The default calls sample() per particle.
  virtual void sampleAll(std::vector<Particle>& particles, const Pose2D& odom_prev, const Pose2D& odom_now,
                         std::mt19937& rng) const;
};

class OdometryMotionModel : public MotionModel
{
public:
  explicit OdometryMotionModel(const OdometryMotionParams& params = OdometryMotionParams());
  Pose2D sample(const Pose2D& pose, const Pose2D& odom_prev, const Pose2D& odom_now, std::mt19937& rng) const override;
  /// Decomposes the increment once and samples it for every particle.
  void sampleAll(std::vector<Particle>& particles, const Pose2D& odom_prev, const Pose2D& odom_now,
                 std::mt19937& rng) const override;
  /// Applies one noisy sample of a decomposed increment to `pose` (lines 5-10 of Table 5.6).
  static Pose2D sampleIncrement(const Pose2D& pose, const OdometryIncrement& inc, std::mt19937& rng);
  /// An odometry outlier: the heading changes as sampleIncrement() has it, but the base is anywhere in a disc of
  /// radius `radius` (uniform) around `pose`, whatever the direction and size of the reported translation.
  static Pose2D sampleOutlier(const Pose2D& pose, const OdometryIncrement& inc, double radius, std::mt19937& rng);
  const OdometryMotionParams& params() const
  {
    return params_;
  }

private:
  /// sampleOutlier() with probability outlier_fraction, else sampleIncrement().
  Pose2D sampleMixture(const Pose2D& pose, const OdometryIncrement& inc, std::mt19937& rng) const;

  OdometryMotionParams params_;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_MOTION_MODEL_H
