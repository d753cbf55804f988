// SPDX-License-Identifier: BSD-3-Clause
// Bresenham's line in its all-octant form: the cells from (x0, y0) up to, excluding, (x1, y1), in order. Shared by
// the SLAM grid's clipped ray walk (OccupancyGrid) and the localiser's reference map (miss counts).
#ifndef ALANDR_GRID_BRESENHAM_H
#define ALANDR_GRID_BRESENHAM_H

#include <cstdlib>

namespace alandr
{
namespace grid
{
/// Calls visit(x, y) for every cell of the line from (x0, y0) up to, excluding, (x1, y1).
template <typename Visit>
void forEachLineCell(int x0, int y0, int x1, int y1, Visit&& visit)
{
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (x0 != x1 || y0 != y1)
  {
    visit(x0, y0);
    const int e2 = 2 * err;
    if (e2 >= dy)
    {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx)
    {
      err += dx;
      y0 += sy;
    }
  }
}
}  // namespace grid
}  // namespace alandr

#endif  // ALANDR_GRID_BRESENHAM_H
