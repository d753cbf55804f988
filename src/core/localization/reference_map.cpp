// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/reference_map.h"

#include "alandr/grid/bresenham.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace alandr
{
namespace localization
{
namespace
{
bool validRange(double r, double max_range)
{
  return std::isfinite(r) && r > 0.0 && r < max_range;
}
}  // namespace

maps::OccupancyMap buildReferenceMap(const std::vector<PosedScan>& scans, const ReferenceMapParams& params)
{
  if (scans.empty())
  {
    throw std::invalid_argument("buildReferenceMap: no scans");
  }
  if (!(params.resolution > 0.0))
  {
    throw std::invalid_argument("buildReferenceMap: resolution must be > 0");
  }
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin;
  double xmax = -xmin, ymax = -xmin;
  auto grow = [&](const Eigen::Vector2d& p)
  {
    xmin = std::min(xmin, p.x());
    ymin = std::min(ymin, p.y());
    xmax = std::max(xmax, p.x());
    ymax = std::max(ymax, p.y());
  };
  for (const PosedScan& s : scans)
  {
    if (!s.ranges || !s.angles || s.ranges->size() != s.angles->size())
    {
      throw std::invalid_argument("buildReferenceMap: scan without ranges or with ranges/angles of different sizes");
    }
    grow(Eigen::Vector2d(s.laser_pose.x, s.laser_pose.y));
    for (size_t i = 0; i < s.ranges->size(); ++i)
    {
      const double r = (*s.ranges)[i], a = (*s.angles)[i];
      if (validRange(r, params.max_range))
      {
        grow(transformPoint(s.laser_pose, Eigen::Vector2d(r * std::cos(a), r * std::sin(a))));
      }
    }
  }
  maps::OccupancyMap map;
  map.resolution = params.resolution;
  map.origin = Pose2D(std::floor((xmin - params.margin) / params.resolution) * params.resolution,
                      std::floor((ymin - params.margin) / params.resolution) * params.resolution, 0.0);
  map.width = static_cast<int>(std::ceil((xmax + params.margin - map.origin.x) / params.resolution)) + 1;
  map.height = static_cast<int>(std::ceil((ymax + params.margin - map.origin.y) / params.resolution)) + 1;
  const size_t cells = static_cast<size_t>(map.width) * map.height;
  std::vector<uint32_t> hits(cells, 0), misses(cells, 0);
  auto cellOf = [&](const Eigen::Vector2d& p, int& cx, int& cy)
  {
    cx = static_cast<int>(std::floor((p.x() - map.origin.x) / params.resolution));
    cy = static_cast<int>(std::floor((p.y() - map.origin.y) / params.resolution));
  };
  for (const PosedScan& s : scans)
  {
    int x0, y0;
    cellOf(Eigen::Vector2d(s.laser_pose.x, s.laser_pose.y), x0, y0);
    for (size_t i = 0; i < s.ranges->size(); ++i)
    {
      const double r = (*s.ranges)[i], a = (*s.angles)[i];
      if (!validRange(r, params.max_range))
      {
        continue;
      }
      int x1, y1;
      cellOf(transformPoint(s.laser_pose, Eigen::Vector2d(r * std::cos(a), r * std::sin(a))), x1, y1);
      // Bresenham from the laser's cell to the end cell; every cell before the end is a miss.
      grid::forEachLineCell(x0, y0, x1, y1, [&](int x, int y) { ++misses[static_cast<size_t>(y) * map.width + x]; });
      ++hits[static_cast<size_t>(y1) * map.width + x1];
    }
  }
  map.data.assign(cells, maps::CELL_UNKNOWN);
  for (size_t i = 0; i < cells; ++i)
  {
    const double total = static_cast<double>(hits[i]) + misses[i];
    if (hits[i] > 0 && hits[i] >= params.occupied_fraction * total)
    {
      map.data[i] = maps::CELL_OCCUPIED;
    }
    else if (misses[i] > 0)
    {
      map.data[i] = maps::CELL_FREE;
    }
  }
  return map;
}
}  // namespace localization
}  // namespace alandr
