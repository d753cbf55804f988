// SPDX-License-Identifier: BSD-3-Clause
// Pose estimate from the particle set's clusters, as amcl's pf_cluster_stats: particles are binned into a histogram
// (0.5 m x 0.5 m x 10 deg), bins that touch (in x, y and the wrapping heading) form a cluster, and each cluster gets
// its total weight, its weighted mean (circular mean for the heading) and its weighted covariance. The best cluster
// (the heaviest) is the pose estimate; a multi-modal set (e.g. during global localisation) keeps its modes apart
// instead of averaging them into a pose between them.
#ifndef ALANDR_LOCALIZATION_CLUSTERING_H
#define ALANDR_LOCALIZATION_CLUSTERING_H

#include <vector>

#include <Eigen/Core>

#include "alandr/localization/kld.h"
#include "alandr/localization/particle.h"

namespace alandr
{
namespace localization
{
struct PoseCluster
{
  double weight = 0.0;                                   ///< sum of the member particles' weights (of the set's total)
  int count = 0;                                         ///< member particles
  Pose2D mean;                                           ///< weighted mean, map frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< x, y, theta (m^2, m rad, rad^2), theta about the mean
};

/// Clusters the particles (weights need not be normalised; cluster weights are fractions of their sum). Returns the
/// clusters heaviest first; empty when there are no particles or all weights are zero.
std::vector<PoseCluster> clusterParticles(const std::vector<Particle>& particles, double bin_size_xy,
                                          double bin_size_theta);

/// Weighted mean and covariance of all particles, as one cluster.
PoseCluster particleStatistics(const std::vector<Particle>& particles);
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_CLUSTERING_H
