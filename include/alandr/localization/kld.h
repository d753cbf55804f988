// SPDX-License-Identifier: BSD-3-Clause
// KLD-sampling (Fox, "Adapting the sample size in particle filters through KLD-sampling", IJRR 2003; Prob. Robotics
// Table 8.4): draw particles until their number reaches the bound n(k) that keeps, with probability 1 - delta, the
// Kullback-Leibler distance between the sampled and the true posterior below epsilon, where k is the number of
// histogram bins (0.5 m x 0.5 m x 10 deg, as amcl's kd-tree) the samples drawn so far occupy:
//   n(k) = (k - 1) / (2 epsilon) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3,
// clamped to [min_particles, max_particles]. As in amcl, kld_z is used directly as z (amcl's default 0.99).
#ifndef ALANDR_LOCALIZATION_KLD_H
#define ALANDR_LOCALIZATION_KLD_H

#include <cstdint>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace localization
{
struct KldParams
{
  int min_particles = 100;                    ///< amcl min_particles
  int max_particles = 5000;                   ///< amcl max_particles
  double kld_err = 0.01;                      ///< epsilon (amcl kld_err)
  double kld_z = 0.99;                        ///< z (amcl kld_z)
  double bin_size_xy = 0.5;                   ///< m
  double bin_size_theta = 10.0 * PI / 180.0;  ///< rad
};

/// Throws std::invalid_argument naming the field when min/max particles or kld_err are not sensible.
void validate(const KldParams& params);

/// The clamped bound n(k) for k occupied bins. Example: kld_err 0.01, kld_z 0.99, k = 2 gives 96 before clamping;
/// k <= 1 gives min_particles.
int kldParticleLimit(int occupied_bins, const KldParams& params);

/// The histogram bin of a pose, packed into one integer key (21 bits per axis).
int64_t poseBinKey(const Pose2D& pose, double bin_size_xy, double bin_size_theta);
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_KLD_H
