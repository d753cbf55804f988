// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/kld.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace alandr
{
namespace localization
{
void validate(const KldParams& p)
{
  if (p.min_particles < 1)
  {
    throw std::invalid_argument("min_particles must be >= 1, got " + std::to_string(p.min_particles));
  }
  if (p.max_particles < p.min_particles)
  {
    throw std::invalid_argument("max_particles (" + std::to_string(p.max_particles) + ") must be >= min_particles (" +
                                std::to_string(p.min_particles) + ")");
  }
  if (!(p.kld_err > 0.0))
  {
    throw std::invalid_argument("kld_err must be > 0, got " + std::to_string(p.kld_err));
  }
  if (!(p.bin_size_xy > 0.0) || !(p.bin_size_theta > 0.0))
  {
    throw std::invalid_argument("KLD bin sizes must be > 0");
  }
}

int kldParticleLimit(int occupied_bins, const KldParams& p)
{
  if (occupied_bins <= 1)
  {
    return p.min_particles;
  }
  const double k1 = occupied_bins - 1.0;
  const double b = 2.0 / (9.0 * k1);
  const double c = 1.0 - b + std::sqrt(b) * p.kld_z;
  const double n = std::ceil(k1 / (2.0 * p.kld_err) * c * c * c);
  if (!(n < p.max_particles))
  {
    return p.max_particles;
  }
  return std::max(p.min_particles, static_cast<int>(n));
}

int64_t poseBinKey(const Pose2D& pose, double bin_size_xy, double bin_size_theta)
{
  constexpr int64_t OFFSET = int64_t(1) << 20;
  constexpr int64_t MASK = (int64_t(1) << 21) - 1;
  const int64_t ix = static_cast<int64_t>(std::floor(pose.x / bin_size_xy)) + OFFSET;
  const int64_t iy = static_cast<int64_t>(std::floor(pose.y / bin_size_xy)) + OFFSET;
  const int64_t ia = static_cast<int64_t>(std::floor((normalizeAngle(pose.theta) + PI) / bin_size_theta));
  return ((ix & MASK) << 42) | ((iy & MASK) << 21) | (ia & MASK);
}
}  // namespace localization
}  // namespace alandr
