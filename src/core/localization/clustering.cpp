// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/clustering.h"

#include "alandr/localization/bin_table.h"

#include <algorithm>
#include <cmath>
#include <numeric>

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
  BinTable bin_of_key(particles.size());
  std::vector<BinIndex> bins;
  std::vector<int> particle_bin(particles.size());
  for (size_t i = 0; i < particles.size(); ++i)
  {
    const Pose2D& pose = particles[i].pose;
    const int ix = static_cast<int>(std::floor(pose.x / bin_size_xy));
    const int iy = static_cast<int>(std::floor(pose.y / bin_size_xy));
    const int ia =
        std::min(angle_bins - 1, static_cast<int>(std::floor((normalizeAngle(pose.theta) + PI) / bin_size_theta)));
    const auto bin = bin_of_key.insert(packBin(ix, iy, ia), static_cast<int>(bins.size()));
    if (bin.second)
    {
      bins.push_back({ix, iy, ia});
    }
    particle_bin[i] = bin.first;
  }
  // Union the bins that touch (26-neighbourhood, heading wraps around). Union is symmetric, so each bin looks at
  // the 13 neighbours "after" it only (dx > 0, or dx == 0 and dy > 0, or dx == dy == 0 and da > 0); with fewer than
  // three heading bins da = -1 and +1 are the same bin, which the wrap handles.
  std::vector<int> parent(bins.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t b = 0; b < bins.size(); ++b)
  {
    for (int dx = 0; dx <= 1; ++dx)
    {
      for (int dy = dx == 0 ? 0 : -1; dy <= 1; ++dy)
      {
        for (int da = dx == 0 && dy == 0 ? 1 : -1; da <= 1; ++da)
        {
          const int ia = ((bins[b].ia + da) % angle_bins + angle_bins) % angle_bins;
          const int other = bin_of_key.find(packBin(bins[b].ix + dx, bins[b].iy + dy, ia));
          if (other >= 0)
          {
            const int ra = findRoot(parent, static_cast<int>(b)), rb = findRoot(parent, other);
            if (ra != rb)
            {
              parent[std::max(ra, rb)] = std::min(ra, rb);
            }
          }
        }
      }
    }
  }
  // Clusters numbered by their first particle; statistics accumulated in particle order, as statistics() does.
  std::vector<int> cluster_of_bin(bins.size(), -1), cluster_of_root(bins.size(), -1);
  for (size_t b = 0; b < bins.size(); ++b)
  {
    const int root = findRoot(parent, static_cast<int>(b));
    cluster_of_bin[b] = root;
  }
  struct Sums
  {
    double w = 0.0, sx = 0.0, sy = 0.0, sc = 0.0, ss = 0.0;
  };
  std::vector<Sums> sums;
  std::vector<int> particle_cluster(particles.size());
  for (size_t i = 0; i < particles.size(); ++i)
  {
    int& id = cluster_of_root[cluster_of_bin[particle_bin[i]]];
    if (id < 0)
    {
      id = static_cast<int>(out.size());
      out.emplace_back();
      sums.emplace_back();
    }
    particle_cluster[i] = id;
    const Particle& p = particles[i];
    Sums& s = sums[id];
    s.w += p.weight;
    s.sx += p.weight * p.pose.x;
    s.sy += p.weight * p.pose.y;
    s.sc += p.weight * std::cos(p.pose.theta);
    s.ss += p.weight * std::sin(p.pose.theta);
    ++out[id].count;
  }
  for (size_t k = 0; k < out.size(); ++k)
  {
    out[k].weight = sums[k].w / total;
    if (sums[k].w > 0.0)
    {
      out[k].mean = Pose2D(sums[k].sx / sums[k].w, sums[k].sy / sums[k].w, std::atan2(sums[k].ss, sums[k].sc));
    }
  }
  for (size_t i = 0; i < particles.size(); ++i)
  {
    const int id = particle_cluster[i];
    if (!(sums[id].w > 0.0))
    {
      continue;
    }
    const Particle& p = particles[i];
    const Pose2D& mean = out[id].mean;
    const Eigen::Vector3d d(p.pose.x - mean.x, p.pose.y - mean.y, angleDiff(p.pose.theta, mean.theta));
    out[id].covariance += p.weight * d * d.transpose();
  }
  for (size_t k = 0; k < out.size(); ++k)
  {
    if (sums[k].w > 0.0)
    {
      out[k].covariance /= sums[k].w;
    }
  }
  // Heaviest first; equal weights keep the order of their first particles. Sorting indices, not the clusters: a
  // spread set has thousands.
  std::vector<int> order(out.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&out](int a, int b) { return out[a].weight > out[b].weight; });
  std::vector<PoseCluster> sorted;
  sorted.reserve(out.size());
  for (int k : order)
  {
    sorted.push_back(out[k]);
  }
  return sorted;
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
