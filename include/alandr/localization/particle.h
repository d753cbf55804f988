// SPDX-License-Identifier: BSD-3-Clause
// One weighted pose hypothesis of the particle filter (Prob. Robotics ch. 4.3).
#ifndef ALANDR_LOCALIZATION_PARTICLE_H
#define ALANDR_LOCALIZATION_PARTICLE_H

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace localization
{
struct Particle
{
  Pose2D pose;          ///< pose of base_link in the map frame (m, m, rad)
  double weight = 0.0;  ///< importance weight; the filter keeps the set's weights summing to 1
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_PARTICLE_H
