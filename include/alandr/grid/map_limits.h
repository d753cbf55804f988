// SPDX-License-Identifier: BSD-3-Clause
// Geometry of a regular 2-D grid: resolution, world position of the grid's lower-left corner, size in cells
// (after cartographer's mapping/2d/map_limits.h). Cell (i, j) covers [origin + i*res, origin + (i+1)*res) in x
// (likewise y), so its centre is origin + (i + 0.5) * res.
#ifndef ALANDR_GRID_MAP_LIMITS_H
#define ALANDR_GRID_MAP_LIMITS_H

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace alandr
{
namespace grid
{
class MapLimits
{
public:
  MapLimits() = default;
  /// Throws std::invalid_argument unless resolution > 0 and both sizes > 0.
  MapLimits(double resolution_m, const Eigen::Vector2d& origin_m, int size_x, int size_y)
      : resolution_(resolution_m), origin_(origin_m), size_x_(size_x), size_y_(size_y)
  {
    if (!(resolution_m > 0.0) || size_x <= 0 || size_y <= 0)
    {
      throw std::invalid_argument("MapLimits: resolution " + std::to_string(resolution_m) + " m and size " +
                                  std::to_string(size_x) + " x " + std::to_string(size_y) + " must be positive");
    }
  }

  double resolution() const
  {
    return resolution_;
  }
  const Eigen::Vector2d& origin() const
  {
    return origin_;
  }
  int sizeX() const
  {
    return size_x_;
  }
  int sizeY() const
  {
    return size_y_;
  }

  // The conversions below are inlined: they run for every beam and every cell visited.

  /// World point (m) -> continuous cell coordinates (cells; cell i spans [i, i+1)).
  Eigen::Vector2d worldToMap(const Eigen::Vector2d& p_world) const
  {
    return (p_world - origin_) / resolution_;
  }
  /// Continuous cell coordinates -> world point (m).
  Eigen::Vector2d mapToWorld(const Eigen::Vector2d& p_map) const
  {
    return origin_ + p_map * resolution_;
  }
  /// Index of the cell containing a world point (may be out of range: check contains()).
  Eigen::Vector2i cellIndex(const Eigen::Vector2d& p_world) const
  {
    const Eigen::Vector2d m = worldToMap(p_world);
    return Eigen::Vector2i(static_cast<int>(std::floor(m.x())), static_cast<int>(std::floor(m.y())));
  }
  /// Returns the centre of the cell at 'cell' (m, world).
  Eigen::Vector2d cellCenter(const Eigen::Vector2i& cell) const
  {
    return origin_ + (cell.cast<double>() + Eigen::Vector2d(0.5, 0.5)) * resolution_;
  }
  bool contains(const Eigen::Vector2i& cell) const
  {
    return cell.x() >= 0 && cell.y() >= 0 && cell.x() < size_x_ && cell.y() < size_y_;
  }

private:
  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int size_x_ = 1;
  int size_y_ = 1;
};
}  // namespace grid
}  // namespace alandr

#endif  // ALANDR_GRID_MAP_LIMITS_H
