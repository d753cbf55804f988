# SPDX-License-Identifier: BSD-3-Clause
"""Inflated costmap from an occupancy grid (map_server / nav_msgs/OccupancyGrid conventions).

Steps (after costmap_2d's static + inflation layers):

1. Classify cells: -1 is unknown, values >= ``occupied_threshold`` (0..100) are occupied, the rest free. Cells of
   the optional keep-out polygons (whose centre lies inside one, or which its outline crosses) count as occupied,
   so the robot keeps its radius clear of them too (an area the lidar cannot see, e.g. where a small block lies).
2. Euclidean distance transform (OpenCV ``distanceTransform``, exact L2) from every cell to the nearest occupied
   cell centre, in metres. Only inside the box of the known and keep-out cells grown by the inflation reach: the
   cells outside it are unknown and farther than that reach from every obstacle, and keep ``inf``.
3. Lethal = occupied, or closer to an obstacle than the robot's circumscribed radius (the robot may be in any
   orientation), or unknown unless ``allow_unknown``. Unknown cells are not inflated (as in costmap_2d).
4. Beyond the radius the cost decays as ``exp(-cost_scaling_factor * (d - radius))`` (costmap_2d's inflation
   layer) and is zero beyond ``inflation_radius_m``. Costs are in [0, 1]; lethal cells have cost 1.

Cells are indexed ``[row, col]`` = ``[y, x]``; cell (col, row) covers
``[origin_x + col * res, origin_x + (col + 1) * res)`` in x, like map_server's maps (origin = the lower-left corner
of cell (0, 0), no rotation).
"""
import copy
import dataclasses
import functools
import math
import threading
from typing import Optional

import cv2
import numpy as np

from alandr.mapping.map_files import known_box, mask_box
from alandr.robot import load_robot


@functools.lru_cache(maxsize=None)
def _default_robot_radius():
    """config/robot.yaml's circumscribed radius, read once (a costmap is built for every map message)."""
    return load_robot().circumscribed_radius


@dataclasses.dataclass
class CostmapParams:
    """Costmap parameters (the defaults are the one source of config/planner.yaml's values)."""

    robot_radius_m: Optional[float] = None  # lethal inflation; None = circumscribed radius from config/robot.yaml
    inflation_radius_m: float = 0.8  # m from the nearest obstacle where the cost reaches zero
    cost_scaling_factor: float = 6.0  # 1/m, exponential decay of the cost beyond robot_radius_m
    occupied_threshold: int = 65  # occupancy value (0..100) at or above which a cell is an obstacle
    allow_unknown: bool = False  # plan through unknown (-1) cells

    def validate(self):
        if self.robot_radius_m is not None and not (self.robot_radius_m >= 0.0):
            raise ValueError(f'robot_radius_m must be >= 0, got {self.robot_radius_m!r}')
        if not self.inflation_radius_m >= 0.0:
            raise ValueError(f'inflation_radius_m must be >= 0, got {self.inflation_radius_m!r}')
        if not self.cost_scaling_factor >= 0.0:
            raise ValueError(f'cost_scaling_factor must be >= 0, got {self.cost_scaling_factor!r}')
        if not 1 <= int(self.occupied_threshold) <= 100:
            raise ValueError(f'occupied_threshold must be in 1..100, got {self.occupied_threshold!r}')


def diagonal_half_costs(cache, blocked):
    """Per diagonal direction of cache['diagonal_steps'], the list of half step costs out of each padded cell,
    inf where one of the two side cells is blocked (A* never cuts a corner)."""
    W = cache['width']
    side = np.frombuffer(bytes(blocked), np.uint8).astype(bool)
    half = np.asarray(cache['half_diagonal'])
    out = []
    for a, b in ((1, W), (-1, W), (1, -W), (-1, -W)):
        bad = np.roll(side, -a) | np.roll(side, -b)  # bad[u] = side[u + a] or side[u + b]; the border is blocked
        out.append(np.where(bad, np.inf, half).tolist())
    return out


class Costmap:
    """An inflated costmap over an occupancy grid.

    >>> grid = np.zeros((20, 20), np.int8); grid[:, 10] = 100           # a wall at x = 0.50 .. 0.55 m
    >>> cm = Costmap(grid, resolution=0.05, origin=(0.0, 0.0), params=CostmapParams(robot_radius_m=0.2))
    >>> bool(cm.lethal[5, 10]), bool(cm.lethal[5, 6]), bool(cm.lethal[5, 5])  # wall, 0.20 m, 0.25 m away
    (True, True, False)
    >>> cm.world_to_cell(0.26, 0.74)
    (5, 14)
    """

    def __init__(self, grid, resolution, origin=(0.0, 0.0), params=None, keep_out=()):
        """keep_out: polygons, each a sequence of >= 3 (x, y) vertices in the costmap's frame (m)."""
        self.params = params if params is not None else CostmapParams()
        self.params.validate()
        grid = np.asarray(grid)
        if grid.ndim != 2 or grid.size == 0:
            raise ValueError(f'occupancy grid must be a non-empty 2-D array, got shape {grid.shape}')
        if not (resolution > 0.0 and math.isfinite(resolution)):
            raise ValueError(f'resolution must be a positive number of metres, got {resolution!r}')
        self.grid = grid.astype(np.int16)
        bad = (self.grid < -1) | (self.grid > 100)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise ValueError(f'occupancy values must be -1 or 0..100, got {self.grid[row, col]} at cell '
                             f'(col {col}, row {row})')
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.height, self.width = self.grid.shape
        p = self.params
        self.robot_radius = (p.robot_radius_m if p.robot_radius_m is not None
                             else _default_robot_radius())
        self.unknown = self.grid < 0
        self.keep_out_polygons = [np.asarray(poly, dtype=np.float64).reshape(-1, 2) for poly in keep_out]
        self.keep_out = np.zeros(self.grid.shape, bool)
        for poly in self.keep_out_polygons:
            self.keep_out |= self.polygon_cells(poly)
        self.occupied = (self.grid >= int(p.occupied_threshold)) | self.keep_out
        self.distance = np.full(self.grid.shape, np.inf)
        self.lethal = self.unknown.copy() if not p.allow_unknown else np.zeros(self.grid.shape, bool)
        self.cost = np.zeros(self.grid.shape)
        self._inflate()
        self.cost[self.lethal] = 1.0
        self._components = None
        self._known_box = None  # ((col0, row0), (col1, row1)) of the known cells, () when none; see search_window
        self.window_offset = (0, 0)  # (col, row) of cell (0, 0) in the costmap a search_window view was cut from
        self._search_cache = {}
        self._views = {}  # search_window views by (col0, row0, col1, row1)
        self._cache_lock = threading.Lock()

    def _inflate(self):
        """Steps 2-4 inside the box of the known and keep-out cells grown by the inflation reach and a cell, which
        holds every occupied cell (a SLAM map is mostly unknown: round scene1 the box is a tenth of slam_node's
        512 x 512 cells)."""
        box = mask_box(~self.unknown | self.keep_out)
        if box is None:
            return
        p = self.params
        grow = int(math.ceil(max(p.inflation_radius_m, self.robot_radius) / self.resolution)) + 1
        box = (slice(max(box[0] - grow, 0), box[1] + grow + 1), slice(max(box[2] - grow, 0), box[3] + grow + 1))
        occupied = self.occupied[box]
        if occupied.any():
            self.distance[box] = cv2.distanceTransform((~occupied).astype(np.uint8), cv2.DIST_L2,
                                                       cv2.DIST_MASK_PRECISE).astype(np.float64) * self.resolution
        distance = self.distance[box]
        self.lethal[box] |= occupied | (distance <= self.robot_radius)
        cost = np.exp(-p.cost_scaling_factor * np.maximum(distance - self.robot_radius, 0.0))
        cost[distance > p.inflation_radius_m] = 0.0
        self.cost[box] = cost

    # Coordinates -------------------------------------------------------------------------------------------------
    def world_to_cell(self, x, y):
        """Cell (col, row) containing the world point (x, y) in the map frame; may be outside the grid."""
        return (int(math.floor((x - self.origin[0]) / self.resolution)),
                int(math.floor((y - self.origin[1]) / self.resolution)))

    def cell_to_world(self, col, row):
        """Centre (x, y) in metres of cell (col, row)."""
        return (self.origin[0] + (col + 0.5) * self.resolution, self.origin[1] + (row + 0.5) * self.resolution)

    def cells_to_world(self, cells):
        """Centres of an (N, 2) array of (col, row) cells as an (N, 2) float array."""
        cells = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        return np.column_stack([self.origin[0] + (cells[:, 0] + 0.5) * self.resolution,
                                self.origin[1] + (cells[:, 1] + 0.5) * self.resolution])

    def in_bounds(self, col, row):
        return 0 <= col < self.width and 0 <= row < self.height

    def is_lethal_world(self, x, y):
        """True when (x, y) is in a lethal cell or outside the grid."""
        col, row = self.world_to_cell(x, y)
        return not self.in_bounds(col, row) or bool(self.lethal[row, col])

    def clearance_world(self, x, y):
        """Distance (m) from (x, y)'s cell centre to the nearest occupied cell centre (0 outside the grid; inf in
        unknown space beyond the inflation reach)."""
        col, row = self.world_to_cell(x, y)
        if not self.in_bounds(col, row):
            return 0.0
        return float(self.distance[row, col])

    def polygon_cells(self, polygon):
        """Mask of the cells whose centre lies inside `polygon` ((N, 2) vertices, m; even-odd rule) or which its
        outline crosses (sampled every quarter cell), so that a polygon thinner than a cell still marks cells."""
        poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
        if len(poly) < 3 or not np.isfinite(poly).all():
            raise ValueError(f'a keep-out polygon needs >= 3 finite vertices, got {poly.tolist()}')
        mask = np.zeros((self.height, self.width), bool)
        c0, r0 = self.world_to_cell(*poly.min(axis=0))
        c1, r1 = self.world_to_cell(*poly.max(axis=0))
        c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, self.width - 1), min(r1, self.height - 1)
        if c0 > c1 or r0 > r1:
            return mask  # wholly outside the map
        rows, cols = np.mgrid[r0:r1 + 1, c0:c1 + 1]
        x, y = self.origin[0] + (cols + 0.5) * self.resolution, self.origin[1] + (rows + 0.5) * self.resolution
        inside = np.zeros(x.shape, bool)
        for (ax, ay), (bx, by) in zip(poly, np.roll(poly, -1, axis=0)):
            crosses = (ay > y) != (by > y)
            with np.errstate(divide='ignore', invalid='ignore'):
                inside ^= crosses & (x < ax + (y - ay) * (bx - ax) / (by - ay))
        mask[r0:r1 + 1, c0:c1 + 1] = inside
        for a, b in zip(poly, np.roll(poly, -1, axis=0)):
            n = int(np.ceil(np.hypot(*(b - a)) / (0.25 * self.resolution))) + 1
            pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
            ec = np.floor((pts[:, 0] - self.origin[0]) / self.resolution).astype(int)
            er = np.floor((pts[:, 1] - self.origin[1]) / self.resolution).astype(int)
            ok = (ec >= 0) & (er >= 0) & (ec < self.width) & (er < self.height)
            mask[er[ok], ec[ok]] = True
        return mask

    def search_window(self, points, margin_m):
        """A view (Costmap sharing this one's cells) of the box around every known (not unknown) cell and the
        (x, y) points, grown by margin_m; None when that box is the whole grid, a point lies outside it (or is not
        finite) or margin_m < 0. A* searches it instead of a SLAM map mostly unknown around the room.

        >>> grid = np.full((100, 100), -1, np.int8); grid[40:50, 40:60] = 0
        >>> view = Costmap(grid, 0.1).search_window([(4.5, 4.5)], 0.5)
        >>> view.origin, (view.width, view.height), bool(view.cost[0, 0] == 1.0)
        ((3.5, 3.5), (30, 20), True)
        """
        if margin_m < 0.0 or not np.isfinite(np.asarray(points, dtype=float)).all():
            return None
        cells = np.array([self.world_to_cell(x, y) for x, y in points]).reshape(-1, 2)
        if not all(self.in_bounds(col, row) for col, row in cells):
            return None
        if self._known_box is None:
            box = known_box(self.grid)
            self._known_box = ((box[2], box[0]), (box[3], box[1])) if box is not None else ()
        if self._known_box:
            cells = np.vstack([cells, self._known_box])
        m = int(math.ceil(margin_m / self.resolution))
        c0, r0 = np.maximum(cells.min(axis=0) - m, 0)
        c1, r1 = np.minimum(cells.max(axis=0) + m, (self.width - 1, self.height - 1))
        key = (int(c0), int(r0), int(c1), int(r1))
        if key == (0, 0, self.width - 1, self.height - 1):
            return None
        with self._cache_lock:      # plans whose start and goal lie in the known box share one view and its cache
            if key not in self._views:
                self._views[key] = self._view(*key)
            return self._views[key]

    def _view(self, c0, r0, c1, r1):
        view = copy.copy(self)
        window = (slice(r0, r1 + 1), slice(c0, c1 + 1))
        for name in ('grid', 'unknown', 'keep_out', 'occupied', 'distance', 'lethal', 'cost'):
            setattr(view, name, getattr(self, name)[window])
        view.origin = (self.origin[0] + c0 * self.resolution, self.origin[1] + r0 * self.resolution)
        view.height, view.width = view.grid.shape
        view._components, view._known_box, view._search_cache, view._views = None, None, {}, {}
        view._cache_lock = threading.Lock()
        view.window_offset = (c0, r0)
        return view

    def without_keep_out(self):
        """The same map and parameters without keep-out polygons (self when it has none)."""
        if not self.keep_out_polygons:
            return self
        return Costmap(self.grid, self.resolution, self.origin, self.params)

    # Search helpers ----------------------------------------------------------------------------------------------
    def components(self):
        """8-connected labels of the non-lethal cells (0 = lethal), computed once; used for reachability."""
        with self._cache_lock:
            if self._components is None:
                free = (~self.lethal).astype(np.uint8)
                _, labels = cv2.connectedComponents(free, connectivity=8)
                self._components = labels
            return self._components

    def search_cache(self, cost_weight):
        """Flat per-cell lists for the A* inner loop (see astar.py), built once per cost weight.

        Thread-safe: planner_node plans and checks replans on one costmap from several threads, and a cache is
        only ever seen whole (it is published into the dict once complete, under a lock).
        """
        key = float(cost_weight)
        cache = self._search_cache.get(key)
        if cache is not None:
            return cache
        with self._cache_lock:
            if key not in self._search_cache:
                self._search_cache[key] = self._build_search_cache(key)
            return self._search_cache[key]

    def _build_search_cache(self, cost_weight):
        padded = np.ones((self.height + 2, self.width + 2), bool)  # a lethal border: no bounds checks
        padded[1:-1, 1:-1] = self.lethal
        cost = np.zeros(padded.shape)
        cost[1:-1, 1:-1] = self.cost
        half_straight = 0.5 * (1.0 + cost_weight * cost)
        rows, cols = np.divmod(np.arange(padded.size), self.width + 2)
        cache = {
            'width': self.width + 2,
            'blocked': bytes(padded.astype(np.uint8).ravel()),
            'half_straight': half_straight.ravel().tolist(),
            'half_diagonal': (math.sqrt(2.0) * half_straight).ravel().tolist(),
            'diagonal_steps': (self.width + 3, self.width + 1, -self.width - 1, -self.width - 3),
            'xs': cols.astype(np.float64),  # padded cell coordinates, for the heuristic
            'ys': rows.astype(np.float64),
            'inf': np.full(padded.size, np.inf).tobytes(),
            'minus_one': np.full(padded.size, -1, np.int32).tobytes(),
        }
        cache['half_diagonal_out'] = diagonal_half_costs(cache, cache['blocked'])
        return cache

    def to_occupancy_values(self):
        """Costmap as int8 0..100 values for an OccupancyGrid (rviz's costmap colour scheme): 100 lethal,
        99 inflated-lethal, 1..98 decaying cost, 0 free, -1 unknown (when unknown cells are not lethal)."""
        values = np.round(self.cost * 98.0).astype(np.int8)
        values[self.lethal] = 99
        values[self.occupied] = 100
        if self.params.allow_unknown:
            values[self.unknown] = -1
        return values
