// SPDX-License-Identifier: BSD-3-Clause
// Monte Carlo localisation's particle filter, Prob. Robotics Table 8.2 with KLD-sampling (Table 8.4) and
// Augmented_MCL recovery (Table 8.3); the three steps of ROS amcl's pf.h: predict(odometry), update(scan), resample().
//
// predict() moves every particle by its own sample of the motion model; update() multiplies each weight by the
// measurement likelihood (given in the log domain, normalised with the log-sum-exp trick so that long products do not
// underflow) and feeds the mean likelihood to the recovery monitor; resample() draws a low-variance sample in random
// order and keeps it while KLD-sampling asks for more (at most max_particles, at least min_particles), replacing
// each draw by a random pose with the recovery monitor's probability. The filter holds no random engine: every
// stochastic step takes the caller's std::mt19937, so a seeded engine gives a reproducible run.
#ifndef ALANDR_LOCALIZATION_PARTICLE_FILTER_H
#define ALANDR_LOCALIZATION_PARTICLE_FILTER_H

#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "alandr/localization/clustering.h"
#include "alandr/localization/kld.h"
#include "alandr/localization/motion_model.h"
#include "alandr/localization/particle.h"
#include "alandr/localization/recovery.h"

namespace alandr
{
namespace localization
{
struct ParticleFilterParams
{
  KldParams kld;
  RecoveryParams recovery;
};

/// What one measurement update saw.
struct SensorUpdateStats
{
  double w_avg = 0.0;                  ///< mean likelihood fed to the recovery monitor
  double max_log_likelihood = 0.0;     ///< of the best particle
  double effective_sample_size = 0.0;  ///< 1 / sum w_i^2 after the update
  bool accepted = true;                ///< false: the `accept` test of update() refused it and nothing changed
};

class ParticleFilter
{
public:
  /// Draws a pose from some distribution (e.g. uniform over the map's free cells).
  using PoseSampler = std::function<Pose2D(std::mt19937&)>;
  /// Log of the measurement likelihood of a particle's pose.
  using LogLikelihood = std::function<double(const Pose2D&)>;
  /// Given the best particle's log likelihood, whether to apply a measurement (see update()).
  using AcceptTest = std::function<bool(double max_log_likelihood)>;

  /// Throws std::invalid_argument on inconsistent KLD parameters.
  explicit ParticleFilter(const ParticleFilterParams& params);

  /// max_particles particles from N(mean, cov) (x, y, theta; cov may be singular), equal weights.
  void initGaussian(const Pose2D& mean, const Eigen::Matrix3d& cov, std::mt19937& rng);

  /// `count` particles drawn by `sampler` (global localisation), equal weights.
  void initFromSampler(const PoseSampler& sampler, int count, std::mt19937& rng);

  /// Replaces the set; weights are normalised (all zero or empty throws std::invalid_argument).
  void setParticles(std::vector<Particle> particles);

  /// Prediction: every particle moved by its own sample of `model` for the odometry motion odom_prev -> odom_now.
  void predict(const MotionModel& model, const Pose2D& odom_prev, const Pose2D& odom_now, std::mt19937& rng);

  /// Correction: w_i <- w_i * exp(log_likelihood(pose_i)), normalised. The recovery monitor gets
  /// w_avg = mean_i exp(recovery_exponent * log_likelihood(pose_i)) (recovery_exponent = 1: amcl's total weight;
  /// 1/beams for a product model, so that the average is a per-beam likelihood and does not underflow).
  /// learn_slow: whether the recovery monitor's w_slow learns from this update (RecoveryMonitor::update).
  /// accept (optional): called with the best particle's log likelihood once all are evaluated; when it returns false
  /// the weights and the recovery monitor are left as they were (stats.accepted false, max_log_likelihood set).
  SensorUpdateStats update(const LogLikelihood& log_likelihood, double recovery_exponent = 1.0, bool learn_slow = true,
                           const AcceptTest& accept = AcceptTest());

  /// Low-variance KLD resampling with recovery particles from `random_pose` (may be empty when recovery is off).
  /// Returns the number of random particles drawn.
  int resample(std::mt19937& rng, const PoseSampler& random_pose);

  /// Clusters of the current weighted set, heaviest first (clustering.h).
  std::vector<PoseCluster> clusters() const;

  const std::vector<Particle>& particles() const
  {
    return particles_;
  }
  const ParticleFilterParams& params() const
  {
    return params_;
  }
  RecoveryMonitor& recovery()
  {
    return recovery_;
  }

private:
  ParticleFilterParams params_;
  RecoveryMonitor recovery_;
  std::vector<Particle> particles_;
  std::vector<double> log_scratch_;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_PARTICLE_FILTER_H
