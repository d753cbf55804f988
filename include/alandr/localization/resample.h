// SPDX-License-Identifier: BSD-3-Clause
// Low-variance (systematic) resampling, Prob. Robotics Table 4.4: one random offset r in [0, 1/M), then the particles
// whose cumulative normalised weight first exceeds r + m/M for m = 0..M-1. Each particle i is copied floor(M w_i) or
// ceil(M w_i) times, so the copies keep the weights' proportions with the least possible sampling variance.
#ifndef ALANDR_LOCALIZATION_RESAMPLE_H
#define ALANDR_LOCALIZATION_RESAMPLE_H

#include <random>
#include <vector>

namespace alandr
{
namespace localization
{
/// Returns M indices into `weights` (non-negative, not necessarily normalised). Throws std::invalid_argument when
/// the weights are empty, negative, not finite or all zero, or M < 0.
std::vector<int> lowVarianceResample(const std::vector<double>& weights, int m, std::mt19937& rng);
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_RESAMPLE_H
