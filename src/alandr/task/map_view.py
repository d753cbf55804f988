# SPDX-License-Identifier: BSD-3-Clause
"""What the task reads off its occupancy grid: how much of the block region the map knows, and viewpoints.

Grids follow nav_msgs/OccupancyGrid (row 0 at the bottom, -1 unknown); points are in the world frame and reach the
grid's (map) frame through T_map_world = (x, y, yaw) of world in map. A point lies in cell
(floor((x - x0) / resolution), floor((y - y0) / resolution)), as Costmap.world_to_cell has it.

>>> import numpy as np
>>> grid = np.zeros((20, 20), np.int8)                          # 1 m x 1 m at 0.05 m, all known
>>> map_coverage(grid, 0.05, (0.0, 0.0), (0.0, 0.0, 0.0), ((0.25, 0.75), (0.25, 0.75)), 0.0)
1.0
>>> map_coverage(grid, 0.05, (0.0, 0.0), (0.0, 0.0, 0.0), ((0.5, 1.5), (0.0, 1.0)), 0.0)   # half off the grid
0.5
"""
import math

import numpy as np


def to_map(T_map_world, x, y, yaw=0.0):
    """World pose(s) (x, y, yaw; scalars or arrays) in the map frame."""
    tx, ty, tyaw = T_map_world
    c, s = math.cos(tyaw), math.sin(tyaw)
    return tx + c * np.asarray(x) - s * np.asarray(y), ty + s * np.asarray(x) + c * np.asarray(y), tyaw + yaw


def map_coverage(grid, resolution, origin, T_map_world, region, margin_m, step_m=0.05):
    """Known fraction of the points step_m apart over region ((x0, x1), (y0, y1), world) grown by margin_m; points
    off the grid count as unknown."""
    (x0, x1), (y0, y1) = region
    xs = np.arange(x0 - margin_m, x1 + margin_m, step_m)
    ys = np.arange(y0 - margin_m, y1 + margin_m, step_m)
    wx, wy = np.meshgrid(xs, ys, indexing='ij')
    mx, my, _ = to_map(T_map_world, wx.ravel(), wy.ravel())
    cols = np.floor((mx - origin[0]) / resolution).astype(int)
    rows = np.floor((my - origin[1]) / resolution).astype(int)
    rows_n, cols_n = np.shape(grid)
    inside = (rows >= 0) & (rows < rows_n) & (cols >= 0) & (cols < cols_n)
    known = np.count_nonzero(np.asarray(grid)[rows[inside], cols[inside]] >= 0)
    return known / max(wx.size, 1)


def viewpoints(costmap, T_map_world, target_xy, robot_xy, distances_m, directions=24):
    """Points distances_m from target_xy (world), `directions` around each, off the costmap's lethal cells (and its
    grid): (x, y, yaw) facing the target, those on known cells first, then by the distance from robot_xy."""
    found = []
    for radius in distances_m:
        for k in range(directions):
            x = target_xy[0] + radius * math.cos(2 * math.pi * k / directions)
            y = target_xy[1] + radius * math.sin(2 * math.pi * k / directions)
            mx, my, _ = to_map(T_map_world, x, y)
            c, r = costmap.world_to_cell(float(mx), float(my))
            if not (0 <= r < costmap.height and 0 <= c < costmap.width) or costmap.lethal[r, c]:
                continue
            found.append((bool(costmap.unknown[r, c]), math.hypot(x - robot_xy[0], y - robot_xy[1]), x, y,
                          math.atan2(target_xy[1] - y, target_xy[0] - x)))
    found.sort()
    return [v[2:] for v in found]
