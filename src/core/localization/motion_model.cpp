// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/motion_model.h"

#include <algorithm>
#include <cmath>

namespace alandr
{
namespace localization
{
OdometryIncrement decomposeOdometry(const Pose2D& odom_prev, const Pose2D& odom_now, const OdometryMotionParams& p)
{
  OdometryIncrement inc;
  const double dx = odom_now.x - odom_prev.x;
  const double dy = odom_now.y - odom_prev.y;
  inc.trans = std::hypot(dx, dy);
  // Below 1 cm the direction of travel is noise: treat the move as a turn in place (amcl does the same), all of the
  // heading change in rot2.
  inc.in_place = inc.trans < IN_PLACE_TRANSLATION_M;
  inc.rot1 = inc.in_place ? 0.0 : angleDiff(std::atan2(dy, dx), odom_prev.theta);
  inc.rot2 = angleDiff(angleDiff(odom_now.theta, odom_prev.theta), inc.rot1);
  // A backwards move has rot1 near +-pi; its rotation noise is measured from the reversed direction.
  const double rot1_noise = std::min(std::abs(angleDiff(inc.rot1, 0.0)), std::abs(angleDiff(inc.rot1, PI)));
  const double rot2_noise = std::min(std::abs(angleDiff(inc.rot2, 0.0)), std::abs(angleDiff(inc.rot2, PI)));
  // Table 5.6, lines 5-7: variances alpha1 rot^2 + alpha2 trans^2 and alpha3 trans^2 + alpha4 (rot1^2 + rot2^2).
  inc.sigma_rot1 = std::sqrt(p.alpha1 * rot1_noise * rot1_noise + p.alpha2 * inc.trans * inc.trans);
  inc.sigma_trans = std::sqrt(p.alpha3 * inc.trans * inc.trans + p.alpha4 * rot1_noise * rot1_noise +
                              p.alpha4 * rot2_noise * rot2_noise);
  inc.sigma_rot2 = std::sqrt(p.alpha1 * rot2_noise * rot2_noise + p.alpha2 * inc.trans * inc.trans);
  return inc;
}

void MotionModel::sampleAll(std::vector<Particle>& particles, const Pose2D& odom_prev, const Pose2D& odom_now,
                            std::mt19937& rng) const
{
  for (Particle& particle : particles)
  {
    particle.pose = sample(particle.pose, odom_prev, odom_now, rng);
  }
}

OdometryMotionModel::OdometryMotionModel(const OdometryMotionParams& params) : params_(params) {}

Pose2D OdometryMotionModel::sampleIncrement(const Pose2D& pose, const OdometryIncrement& inc, std::mt19937& rng)
{
  std::normal_distribution<double> unit(0.0, 1.0);
  // Table 5.6, lines 5-10: perturb the three parts, then apply them to the particle's own heading.
  const double rot1_hat = inc.rot1 - inc.sigma_rot1 * unit(rng);
  const double trans_hat = inc.trans - inc.sigma_trans * unit(rng);
  const double rot2_hat = inc.rot2 - inc.sigma_rot2 * unit(rng);
  const double heading = pose.theta + rot1_hat;
  if (inc.in_place)
  {
    // A turn in place has no direction of travel: rot1 = 0 is a convention, and taking it literally puts all of the
    // slip a turn causes (the alpha4 term) on the line of the particle's heading, so that a base that slides sideways
    // while it turns is not covered by any particle. The slip gets a uniformly random direction instead; its size and
    // the heading change are the book's.
    const double direction = std::uniform_real_distribution<double>(-PI, PI)(rng);
    return Pose2D(pose.x + trans_hat * std::cos(direction), pose.y + trans_hat * std::sin(direction),
                  normalizeAngle(heading + rot2_hat));
  }
  return Pose2D(pose.x + trans_hat * std::cos(heading), pose.y + trans_hat * std::sin(heading),
                normalizeAngle(heading + rot2_hat));
}

Pose2D OdometryMotionModel::sampleOutlier(const Pose2D& pose, const OdometryIncrement& inc, double radius,
                                          std::mt19937& rng)
{
  std::normal_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double heading = pose.theta + inc.rot1 - inc.sigma_rot1 * unit(rng);
  const double r = radius * std::sqrt(uniform(rng));
  const double direction = -PI + 2.0 * PI * uniform(rng);
  return Pose2D(pose.x + r * std::cos(direction), pose.y + r * std::sin(direction),
                normalizeAngle(heading + inc.rot2 - inc.sigma_rot2 * unit(rng)));
}

Pose2D OdometryMotionModel::sample(const Pose2D& pose, const Pose2D& odom_prev, const Pose2D& odom_now,
                                   std::mt19937& rng) const
{
  return sampleMixture(pose, decomposeOdometry(odom_prev, odom_now, params_), rng);
}

Pose2D OdometryMotionModel::sampleMixture(const Pose2D& pose, const OdometryIncrement& inc, std::mt19937& rng) const
{
  // No draw at all for a fraction of 0, so that amcl's model consumes the same random numbers as before.
  if (params_.outlier_fraction > 0.0 && std::bernoulli_distribution(params_.outlier_fraction)(rng))
  {
    return sampleOutlier(pose, inc, std::max(OUTLIER_MIN_RADIUS_M, params_.outlier_radius_gain * inc.trans), rng);
  }
  return sampleIncrement(pose, inc, rng);
}

void OdometryMotionModel::sampleAll(std::vector<Particle>& particles, const Pose2D& odom_prev, const Pose2D& odom_now,
                                    std::mt19937& rng) const
{
  const OdometryIncrement inc = decomposeOdometry(odom_prev, odom_now, params_);
  for (Particle& particle : particles)
  {
    particle.pose = sampleMixture(particle.pose, inc, rng);
  }
}
}  // namespace localization
}  // namespace alandr
