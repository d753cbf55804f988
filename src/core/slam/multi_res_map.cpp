// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/multi_res_map.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alandr/slam/scan_filter.h"

namespace alandr
{
namespace slam
{
MultiResMap::MultiResMap(const grid::MapLimits& finest, int levels, const grid::OccupancyGridParams& params,
                         int smooth_from_level)
{
  if (levels < 1 || levels > 8)
  {
    throw std::invalid_argument("MultiResMap: map_multi_res_levels " + std::to_string(levels) + " must be 1..8");
  }
  const int unit = 1 << (levels - 1);
  const int sx = (finest.sizeX() + unit - 1) / unit * unit;
  const int sy = (finest.sizeY() + unit - 1) / unit * unit;
  for (int l = 0; l < levels; ++l)
  {
    const int f = 1 << l;
    grid::OccupancyGridParams p = params;
    if (smooth_from_level >= 0)
    {
      p.smooth_match_field = l >= smooth_from_level;
    }
    grids_.push_back(std::make_unique<grid::OccupancyGrid>(
        grid::MapLimits(finest.resolution() * f, finest.origin(), sx / f, sy / f), p));
  }
}

MatchResult MultiResMap::match(const ScanMatcher& matcher, const std::vector<Eigen::Vector2d>& points_base,
                               const Pose2D& seed, const std::vector<int>& iterations, const Pose2D& prior,
                               const RotationSearch& search, double seed_check_margin) const
{
  MatchResult r;
  r.pose = seed;
  int total = 0;
  // Gauss-Newton steps on level l: iterations[l], the last entry for levels beyond it, 3 without any.
  auto steps = [&iterations](int l)
  {
    return iterations.empty()
               ? 3
               : iterations[static_cast<size_t>(std::min<int>(l, static_cast<int>(iterations.size()) - 1))];
  };
  std::vector<Eigen::Vector2d>& sparse = sparse_buffer_;
  for (int l = levels() - 1; l >= 0; --l)
  {
    // Coarse levels need fewer points: keep a point only when it lies a coarse cell away from the last one kept.
    const std::vector<Eigen::Vector2d>* pts = &points_base;
    if (l > 0)
    {
      thinPoints(points_base, grids_[static_cast<size_t>(l)]->limits().resolution() * 0.5, sparse);
      pts = &sparse;
    }
    const int n = steps(l);
    const grid::OccupancyGrid& g = *grids_[static_cast<size_t>(l)];
    if (l == levels() - 1 && search.range_rad > 0.0 && search.step_rad > 0.0)
    {
      // Heading seeds around the prediction on the coarsest level; a seed must beat the prediction's own result
      // by score_margin to be taken (odometry stays the default).
      const Pose2D start = r.pose;
      MatchResult best = matcher.match(g, *pts, start, n, prior, l == 0);
      total += best.iterations;
      const int k = static_cast<int>(std::floor(search.range_rad / search.step_rad + 1e-9));
      double best_score = best.score + search.score_margin;
      for (int i = -k; i <= k; ++i)
      {
        if (i == 0)
        {
          continue;
        }
        const Pose2D s0(start.x, start.y, normalizeAngle(start.theta + i * search.step_rad));
        MatchResult c = matcher.match(g, *pts, s0, n, prior, l == 0);
        total += c.iterations;
        if (!c.degenerate && c.score > best_score)
        {
          best = c;
          best_score = c.score;
        }
      }
      r = best;
    }
    else
    {
      r = matcher.match(g, *pts, r.pose, n, prior, l == 0);
      total += r.iterations;
    }
  }
  if (seed_check_margin >= 0.0 && levels() > 1)
  {
    // Scored as the result is: on the finest level, every point.
    const grid::OccupancyGrid& finest = *grids_.front();
    const double seed_score = matcher.match(finest, points_base, seed, 0, prior, false).score;
    if (seed_score > r.score + seed_check_margin)
    {
      const MatchResult again = matcher.match(finest, points_base, seed, steps(0), prior, true);
      total += again.iterations;
      if (!again.degenerate && again.score > r.score)
      {
        r = again;
      }
      if (r.score < seed_score - seed_check_margin)
      {
        r = matcher.match(finest, points_base, seed, 0, prior, true);  // the seed itself scores best
      }
    }
  }
  r.iterations = total;
  return r;
}

MapExtentEvent MultiResMap::integrate(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& base_in_map,
                                      const Pose2D& laser_in_map, bool allow_grow, double margin_m)
{
  MapExtentEvent ev;
  std::vector<Eigen::Vector2d>& world = world_buffer_;
  world.clear();
  Eigen::Vector2d lo(laser_in_map.x, laser_in_map.y), hi = lo;
  for (const auto& p : points_base)
  {
    world.push_back(transformPoint(base_in_map, p));
    lo = lo.cwiseMin(world.back());
    hi = hi.cwiseMax(world.back());
  }
  const grid::MapLimits& f = grids_.front()->limits();
  const double res = f.resolution();
  const Eigen::Vector2d max_corner = f.origin() + Eigen::Vector2d(f.sizeX(), f.sizeY()) * res;
  const bool near = (lo.x() - margin_m < f.origin().x()) || (lo.y() - margin_m < f.origin().y()) ||
                    (hi.x() + margin_m > max_corner.x()) || (hi.y() + margin_m > max_corner.y());
  if (near && allow_grow)
  {
    // Grow by whole coarse cells, at least a quarter of the current size on each side that needs it.
    const int unit = 1 << (levels() - 1);
    auto need = [&](double deficit_m, int size)
    {
      if (deficit_m <= 0.0)
      {
        return 0;
      }
      const int cells = std::max(static_cast<int>(std::ceil(deficit_m / res)), size / 4);
      return (cells + unit - 1) / unit * unit;
    };
    const int left = need(f.origin().x() - (lo.x() - margin_m), f.sizeX());
    const int bottom = need(f.origin().y() - (lo.y() - margin_m), f.sizeY());
    const int right = need(hi.x() + margin_m - max_corner.x(), f.sizeX());
    const int top = need(hi.y() + margin_m - max_corner.y(), f.sizeY());
    for (int l = 0; l < levels(); ++l)
    {
      const int d = 1 << l;
      grids_[static_cast<size_t>(l)]->grow(left / d, bottom / d, right / d, top / d);
    }
    ev.grown = true;
  }
  else if (near)
  {
    ev.near_edge = true;
  }
  const grid::MapLimits& f2 = grids_.front()->limits();
  for (const auto& p : world)
  {
    if (!f2.contains(f2.cellIndex(p)))
    {
      ++ev.points_outside;
    }
  }
  const Eigen::Vector2d from(laser_in_map.x, laser_in_map.y);
  // Near the sensor neighbouring beams cross the same cells. Beam i with j trailing zero bits belongs to the subset
  // of every 2^j-th beam only, whose spacing 2^j * dtheta covers every cell up to res / (2^j dtheta): it is traced
  // from 0.7 * res / (2^(j+1) dtheta) on (0.7: margin against Bresenham gaps). Same cells updated, fewer visited.
  const size_t n = world.size();
  double dtheta = 0.0;
  if (n > 1)
  {
    const Eigen::Vector2d a = world.front() - from, b = world.back() - from;
    dtheta = std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b))) / static_cast<double>(n - 1);
  }
  // The fraction of each ray skipped on the finest level (2 << j = 2^(j+1)). A level's cells are 2^l times larger, so
  // its fraction is 2^l times this one (a power-of-two scale: the same number as computing it from that level's
  // resolution).
  std::vector<double>& skip_fraction = skip_buffer_;
  skip_fraction.assign(n, 0.0);
  if (dtheta > 1e-6)
  {
    for (size_t i = 0; i < n; ++i)
    {
      const double range = (world[i] - from).norm();
      int j = 0;
      while (j < 8 && ((i >> j) & 1u) == 0u)
      {
        ++j;
      }
      if (range > 0.0 && j < 8)
      {
        skip_fraction[i] = 0.7 * res / (dtheta * static_cast<double>(2 << j)) / std::max(range, 1e-9);
      }
    }
  }
  for (size_t l = 0; l < grids_.size(); ++l)
  {
    grid::OccupancyGrid& g = *grids_[l];
    g.beginScan();
    const Eigen::Vector2d from_map = g.limits().worldToMap(from);
    const double scale = static_cast<double>(1u << l);
    for (size_t i = 0; i < n; ++i)
    {
      const Eigen::Vector2d to_map = g.limits().worldToMap(world[i]);
      const double t0 = std::min(1.0, skip_fraction[i] * scale);
      g.integrateRay(from_map + t0 * (to_map - from_map), to_map, true);
    }
  }
  ev.limits = grids_.front()->limits();
  return ev;
}

void MultiResMap::keepFinestOnly()
{
  grids_.resize(1);
  const Eigen::AlignedBox2i known = grids_.front()->knownCells();
  const Eigen::Vector2i margin(3, 3);
  grids_.front()->crop(known.isEmpty() ? known : Eigen::AlignedBox2i(known.min() - margin, known.max() + margin));
}

void MultiResMap::clear()
{
  for (auto& g : grids_)
  {
    g->clear();
  }
}
}  // namespace slam
}  // namespace alandr
