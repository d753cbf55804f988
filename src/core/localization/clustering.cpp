// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/clustering.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace alandr
{
namespace localization
{
namespace
{
struct BinIndex
{
  int ix, iy, ia;
};

int64_t packBin(int ix, int iy, int ia)
{
  constexpr int64_t OFFSET = int64_t(1) << 20;
  constexpr int64_t MASK = (int64_t(1) << 21) - 1;
  return (((ix + OFFSET) & MASK) << 42) | (((iy + OFFSET) & MASK) << 21) | (ia & MASK);
}

int findRoot(std::vector<int>& parent, int i)
{
  while (parent[i] != i)
  {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

/// Accumulates weighted statistics; the heading mean is circular, the covariance is taken about the means.
PoseCluster statistics(const std::vector<Particle>& particles, const std::vector<int>& members, double total)
{
  PoseCluster c;
  double w = 0.0, sx = 0.0, sy = 0.0, sc = 0.0, ss = 0.0;
  for (int i : members)
  {
    const Particle& p = particles[i];
    w += p.weight;
    sx += p.weight * p.pose.x;
    sy += p.weight * p.pose.y;
    sc += p.weight * std::cos(p.pose.theta);
    ss += p.weight * std::sin(p.pose.theta);
  }
  c.count = static_cast<int>(members.size());
  c.weight = total > 0.0 ? w / total : 0.0;
  if (!(w > 0.0))
  {
    return c;
  }
  c.mean = Pose2D(sx / w, sy / w, std::atan2(ss, sc));
  for (int i : members)
  {
    const Particle& p = particles[i];
    const Eigen::Vector3d d(p.pose.x - c.mean.x, p.pose.y - c.mean.y, angleDiff(p.pose.theta, c.mean.theta));
    c.covariance += p.weight * d * d.transpose();
  }
  c.covariance /= w;
  return c;
}
}  // namespace

std::vector<PoseCluster> clusterParticles(const std::vector<Particle>& particles, double bin_size_xy,
                                          double bin_size_theta)
{
  std::vector<PoseCluster> out;
  double total = 0.0;
  for (const Particle& p : particles)
  {
    total += p.weight;
  }
  if (particles.empty() || !(total > 0.0))
  {
    return out;
  }
  const int angle_bins = std::max(1, static_cast<int>(std::ceil(2.0 * PI / bin_size_theta - 1e-9)));
  std::unordered_map<int64_t, int> bin_of_key;
  std::vector<BinIndex> bins;
  std::vector<int> particle_bin(particles.size());
  for (size_t i = 0; i < particles.size(); ++i)
  {
    const Pose2D& pose = particles[i].pose;
    const int ix = static_cast<int>(std::floor(pose.x / bin_size_xy));
    const int iy = static_cast<int>(std::floor(pose.y / bin_size_xy));
    const int ia =
        std::min(angle_bins - 1, static_cast<int>(std::floor((normalizeAngle(pose.theta) + PI) / bin_size_theta)));
    const int64_t key = packBin(ix, iy, ia);
    auto it = bin_of_key.find(key);
    if (it == bin_of_key.end())
    {
      it = bin_of_key.emplace(key, static_cast<int>(bins.size())).first;
      bins.push_back({ix, iy, ia});
    }
    particle_bin[i] = it->second;
  }
  // Union the bins that touch (26-neighbourhood, heading wraps around).
  std::vector<int> parent(bins.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t b = 0; b < bins.size(); ++b)
  {
    for (int dx = -1; dx <= 1; ++dx)
    {
      for (int dy = -1; dy <= 1; ++dy)
      {
        for (int da = -1; da <= 1; ++da)
        {
          const int ia = ((bins[b].ia + da) % angle_bins + angle_bins) % angle_bins;
          auto it = bin_of_key.find(packBin(bins[b].ix + dx, bins[b].iy + dy, ia));
          if (it != bin_of_key.end())
          {
            const int ra = findRoot(parent, static_cast<int>(b)), rb = findRoot(parent, it->second);
            if (ra != rb)
            {
              parent[rb] = ra;
            }
          }
        }
      }
    }
  }
  std::unordered_map<int, std::vector<int>> members;
  for (size_t i = 0; i < particles.size(); ++i)
  {
    members[findRoot(parent, particle_bin[i])].push_back(static_cast<int>(i));
  }
  for (const auto& entry : members)
  {
    out.push_back(statistics(particles, entry.second, total));
  }
  std::sort(out.begin(), out.end(), [](const PoseCluster& a, const PoseCluster& b) { return a.weight > b.weight; });
  return out;
}

PoseCluster particleStatistics(const std::vector<Particle>& particles)
{
  std::vector<int> all(particles.size());
  std::iota(all.begin(), all.end(), 0);
  double total = 0.0;
  for (const Particle& p : particles)
  {
    total += p.weight;
  }
  return statistics(particles, all, total);
}
}  // namespace localization
}  // namespace alandr
