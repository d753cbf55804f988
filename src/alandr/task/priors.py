# SPDX-License-Identifier: BSD-3-Clause
"""What the task knows before its SLAM map does: the room's outer walls and the table (the world file).

The drop-off lies on the table and the table usually lies behind other furniture, so the SLAM map does not know it
when the approach to it is chosen; the room's bounds are just as certain. Every other obstacle is left to the map.
`burn_priors` returns a copy of an occupancy grid (nav_msgs/OccupancyGrid conventions: row 0 at the bottom, -1
unknown, 0..100 occupancy) with the cells whose centres lie outside `world.bounds` or on the table's floor plan set
to 100 (occupied), the grid being in a frame (`map`) whose pose T_map_world = (x, y, yaw) in that frame is given.

>>> import numpy as np
>>> from alandr.sim.world import load_world
>>> w = load_world('worlds/scene1.yaml')
>>> grid = np.full((140, 180), -1, np.int8)                     # 9 m x 7 m at 0.05 m, origin (-4.5, -3.5)
>>> out = burn_priors(grid, 0.05, (-4.5, -3.5), (0.0, 0.0, 0.0), w)
>>> def cell(x, y): return int(out[int((y + 3.5) / 0.05), int((x + 4.5) / 0.05)])
>>> cell(2.8, -2.0), cell(2.8, -1.6), cell(4.2, 0.0), cell(0.0, 0.0)   # table, beside it, beyond a wall, room
(100, -1, 100, -1)
"""
import math

import numpy as np

from alandr.mapping.map_files import OCCUPIED
from alandr.task.map_view import to_map


def burn_priors(grid, resolution, origin, T_map_world, world, walls=True, table=True, table_grow_m=0.0):
    """A copy of grid with the outside of world.bounds (walls) and the table's floor plan grown by table_grow_m
    (table; a mapped table's cells reach up to half a cell beyond its edge) occupied."""
    grid = np.asarray(grid)
    if grid.ndim != 2:
        raise ValueError(f'priors: grid must be 2-D, got shape {grid.shape}')
    if not resolution > 0:
        raise ValueError(f'priors: resolution must be > 0, got {resolution}')
    out = grid.astype(np.int8, copy=True)
    rows, cols = grid.shape
    xs = origin[0] + (np.arange(cols) + 0.5) * resolution
    ys = origin[1] + (np.arange(rows) + 0.5) * resolution
    mx, my = np.meshgrid(xs, ys)
    # cell centres from map into world: p_world = R(-yaw) (p_map - t)
    tx, ty, yaw = T_map_world
    c, s = math.cos(yaw), math.sin(yaw)
    wx = c * (mx - tx) + s * (my - ty)
    wy = -s * (mx - tx) + c * (my - ty)
    mask = np.zeros(grid.shape, dtype=bool)
    if walls:
        x0, y0, x1, y1 = world.bounds
        mask |= (wx < x0) | (wx > x1) | (wy < y0) | (wy > y1)
    if table:
        t = world.table
        ct, st = math.cos(t.yaw), math.sin(t.yaw)
        lx = ct * (wx - t.x) + st * (wy - t.y)
        ly = -st * (wx - t.x) + ct * (wy - t.y)
        mask |= (np.abs(lx) <= t.size[0] / 2 + table_grow_m) & (np.abs(ly) <= t.size[1] / 2 + table_grow_m)
    out[mask] = OCCUPIED
    return out


def crop_to_bounds(grid, resolution, origin, T_map_world, world, margin_cells=2):
    """(the part of grid over world.bounds and margin_cells around it, its origin). burn_priors makes everything
    beyond the bounds a wall, so nothing there is free: the crop leaves the costmaps and searches built on it the
    same, and a SLAM map is mostly cells outside the room (512 x 512 cells of 0.05 m for scene1's 8 m x 6 m).

    >>> from alandr.sim.world import load_world
    >>> w = load_world('worlds/scene1.yaml')
    >>> w.bounds
    (-4.0, -3.0, 4.0, 3.0)
    >>> part, o = crop_to_bounds(np.zeros((512, 512), np.int8), 0.05, (-12.8, -12.8), (0.0, 0.0, 0.0), w)
    >>> part.shape, [round(v, 2) for v in o]
    ((124, 164), [-4.1, -3.1])
    """
    grid = np.asarray(grid)
    rows, cols = grid.shape
    x0, y0, x1, y1 = world.bounds
    xs, ys, _ = to_map(T_map_world, [x0, x0, x1, x1], [y0, y1, y0, y1])     # the bounds' corners
    col0 = max(0, math.floor((min(xs) - origin[0]) / resolution) - margin_cells)
    col1 = min(cols, math.ceil((max(xs) - origin[0]) / resolution) + margin_cells)
    row0 = max(0, math.floor((min(ys) - origin[1]) / resolution) - margin_cells)
    row1 = min(rows, math.ceil((max(ys) - origin[1]) / resolution) + margin_cells)
    if col0 >= col1 or row0 >= row1:
        return grid, tuple(origin)
    return grid[row0:row1, col0:col1], (origin[0] + col0 * resolution, origin[1] + row0 * resolution)
