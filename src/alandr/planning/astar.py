# SPDX-License-Identifier: BSD-3-Clause
"""Global planner: A* on an inflated costmap, then line-of-sight simplification and resampling.

Steps:

1. Validate start and goal (outside the map, in an obstacle, in unknown space, in another connected component =
   unreachable). With ``goal_tolerance_m`` > 0 the nearest reachable free cell within that distance of the goal is
   used instead of failing. A start inside the inflated zone (but not in an obstacle cell) may escape it through
   cells no closer to an obstacle than the start.
2. A* over 8-connected cells (Hart, Nilsson and Raphael 1968), without cutting corners (a diagonal step needs both
   cells beside it free, so the segment between cell centres never touches a lethal cell). A step u -> v costs
   ``L * (1 + cost_weight * (c_u + c_v) / 2)`` with L = 1 or sqrt(2) cells and c the costmap cost in [0, 1]; the
   octile distance is an admissible, consistent heuristic because every step costs at least L.
   The inner loop works on flat indices of a grid padded with a lethal border (no bounds checks), stdlib
   ``heapq`` and ``array`` buffers; measured by ``rosrun alandr bench_planner``.
3. Simplify: from each anchor, jump to the farthest later point in line of sight, where a segment is in line of
   sight when every sample (every quarter cell) lies in a non-lethal cell whose cost is no higher than the highest
   cost on the stretch of the A* path it replaces, so shortcuts never bring the path closer to obstacles.
4. Resample so consecutive waypoints are at most ``waypoint_spacing_m`` apart.
"""
import dataclasses
import heapq
import math
from array import array
from typing import Optional, Tuple

import numpy as np

from alandr.planning import polyline
from alandr.planning.costmap import diagonal_half_costs

SQRT2 = math.sqrt(2.0)


class PlanningError(Exception):
    """A plan request that cannot be satisfied; ``reason`` is one of REASONS, the message says why in words."""

    REASONS = ('invalid_request', 'start_outside_map', 'start_in_obstacle', 'goal_outside_map', 'goal_in_obstacle',
               'goal_in_unknown', 'unreachable', 'docking_blocked', 'no_map')

    def __init__(self, reason, message):
        if reason not in self.REASONS:
            raise ValueError(f'unknown planning failure reason {reason!r}')
        super().__init__(f'{reason}: {message}')
        self.reason = reason


@dataclasses.dataclass
class PlannerParams:
    """A* and post-processing parameters (defaults are the one source of config/planner.yaml's values)."""

    cost_weight: float = 3.0  # weight of the inflation cost against path length (0 = shortest path)
    waypoint_spacing_m: float = 0.25  # maximum distance between consecutive waypoints of the result
    goal_tolerance_m: float = 0.0  # > 0: use the nearest reachable free cell within this distance of a bad goal
    simplify: bool = True  # line-of-sight shortcuts (clearance-keeping) before resampling
    search_margin_m: float = 1.0  # A* searches the known cells, start and goal grown by this (and by the goal
    # tolerance), and the whole map only when that finds no path; < 0: always the whole map

    def validate(self):
        if not self.cost_weight >= 0.0:
            raise ValueError(f'cost_weight must be >= 0, got {self.cost_weight!r}')
        if not self.waypoint_spacing_m > 0.0:
            raise ValueError(f'waypoint_spacing_m must be > 0, got {self.waypoint_spacing_m!r}')
        if not self.goal_tolerance_m >= 0.0:
            raise ValueError(f'goal_tolerance_m must be >= 0, got {self.goal_tolerance_m!r}')
        if math.isnan(self.search_margin_m):
            raise ValueError(f'search_margin_m must be a number (< 0: the whole map), got {self.search_margin_m!r}')


@dataclasses.dataclass
class PlanResult:
    path: np.ndarray  # (N, 2) waypoints in the costmap's frame, start first, spacing <= waypoint_spacing_m
    cells: np.ndarray  # (M, 2) A* cells (col, row), start to goal
    cost: float  # A* cost in cells (length weighted by the cost term)
    expansions: int  # A* nodes expanded
    goal: Tuple[float, float]  # the goal actually planned to (differs from the request when goal_adjusted)
    goal_adjusted: bool = False
    start_escape: bool = False  # the start was inside the inflated zone and the path leaves it

    @property
    def length(self):
        return polyline.path_length(self.path)


def astar_cells(costmap, start_cell, goal_cell, cost_weight=3.0, unblocked=None):
    """A* from start_cell to goal_cell, both (col, row) inside the grid.

    `unblocked` is an optional iterable of (col, row) lethal cells the search may enter (the start's escape zone).
    Returns (cells as an (M, 2) int array from start to goal, cost in cells, expansions) or (None, inf, expansions)
    when the goal cannot be reached.

    >>> from alandr.planning.costmap import Costmap, CostmapParams
    >>> grid = np.zeros((5, 7), np.int8); grid[0:4, 3] = 100
    >>> cm = Costmap(grid, 1.0, params=CostmapParams(robot_radius_m=0.0, inflation_radius_m=0.0))
    >>> cells, cost, _ = astar_cells(cm, (1, 1), (5, 1), cost_weight=0.0)
    >>> int(cells[:, 1].max()), round(float(cost), 4)  # round the wall's free end at row 4, no corner cut: 6 + 2 sqrt 2
    (4, 8.8284)
    """
    cache = costmap.search_cache(cost_weight)
    W = cache['width']
    start = (start_cell[1] + 1) * W + start_cell[0] + 1
    goal = (goal_cell[1] + 1) * W + goal_cell[0] + 1
    ax = np.abs(cache['xs'] - (goal_cell[0] + 1))
    ay = np.abs(cache['ys'] - (goal_cell[1] + 1))
    h = array('d', (ax + ay + (SQRT2 - 2.0) * np.minimum(ax, ay)).tobytes())
    g = array('d', cache['inf'])
    parent = array('i', cache['minus_one'])
    blocked = cache['blocked']
    if unblocked is not None:
        blocked = bytearray(blocked)
        for col, row in unblocked:
            blocked[(row + 1) * W + col + 1] = 0
        blocked[start] = 0
    closed = bytearray(blocked)
    closed[start] = 0
    cl = cache['half_straight']
    cd = cache['half_diagonal']
    straight = (1, -1, W, -W)
    # Half the diagonal step cost out of u, per direction; infinite where a side cell is blocked (no corner cutting).
    if unblocked is None:
        diagonal = tuple(zip(cache['diagonal_steps'], cache['half_diagonal_out']))
    else:
        diagonal = tuple(zip(cache['diagonal_steps'], diagonal_half_costs(cache, blocked)))
    push, pop = heapq.heappush, heapq.heappop
    g[start] = 0.0
    heap = [(h[start], start)]
    expansions = 0
    found = False
    while heap:
        _, u = pop(heap)
        if closed[u]:
            continue
        if u == goal:
            found = True
            break
        closed[u] = 1
        expansions += 1
        gu = g[u]
        cu = cl[u]
        for d in straight:
            v = u + d
            if closed[v]:
                continue
            ng = gu + cu + cl[v]
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                push(heap, (ng + h[v], v))
        for d, cdl in diagonal:
            v = u + d
            if closed[v]:
                continue
            ng = gu + cdl[u] + cd[v]
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                push(heap, (ng + h[v], v))
    if not found:
        return None, math.inf, expansions
    chain = [goal]
    while chain[-1] != start:
        chain.append(parent[chain[-1]])
    chain.reverse()
    flat = np.array(chain)
    cells = np.column_stack([flat % W - 1, flat // W - 1])
    return cells, g[goal], expansions


def _segment_cells(costmap, a, b):
    """Cells (cols, rows) under samples every quarter cell along the segment a-b (world coordinates)."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    n = max(2, int(math.ceil(length / (0.25 * costmap.resolution))) + 1)
    t = np.linspace(0.0, 1.0, n)
    x = a[0] + (b[0] - a[0]) * t
    y = a[1] + (b[1] - a[1]) * t
    cols = np.floor((x - costmap.origin[0]) / costmap.resolution).astype(np.int64)
    rows = np.floor((y - costmap.origin[1]) / costmap.resolution).astype(np.int64)
    return cols, rows


def segment_clear(costmap, a, b, max_cost=1.0, blocked=None):
    """True when the segment a-b (world, m) stays in the grid, off `blocked` cells (default: lethal) and on cells
    whose cost is at most max_cost."""
    cols, rows = _segment_cells(costmap, a, b)
    if cols.min() < 0 or rows.min() < 0 or cols.max() >= costmap.width or rows.max() >= costmap.height:
        return False
    blocked = costmap.lethal if blocked is None else blocked
    if blocked[rows, cols].any():
        return False
    return bool(costmap.cost[rows, cols].max() <= max_cost + 1e-9)


def simplify(costmap, points, blocked=None):
    """Line-of-sight shortcuts of a dense path (world points) that keep its clearance (see the module steps)."""
    points = np.asarray(points, dtype=np.float64)
    n = len(points)
    if n <= 2:
        return points.copy()
    blocked = costmap.lethal if blocked is None else blocked
    cols = np.clip(np.floor((points[:, 0] - costmap.origin[0]) / costmap.resolution).astype(int), 0,
                   costmap.width - 1)
    rows = np.clip(np.floor((points[:, 1] - costmap.origin[1]) / costmap.resolution).astype(int), 0,
                   costmap.height - 1)
    point_cost = np.where(blocked[rows, cols], 0.0, costmap.cost[rows, cols])

    def clear(i, j):
        return segment_clear(costmap, points[i], points[j], point_cost[i:j + 1].max(), blocked)

    out = [0]
    i = 0
    while i < n - 1:
        # Exponential then binary search for the farthest j in sight; every accepted segment is checked.
        good, step = i + 1, 1
        while good + step < n and clear(i, good + step):
            good += step
            step *= 2
        bad = min(good + step, n)
        while bad - good > 1:
            mid = (good + bad) // 2
            if clear(i, mid):
                good = mid
            else:
                bad = mid
        out.append(good)
        i = good
    return points[out]


def _escape_zone(costmap, col, row):
    """Lethal, non-occupied cells near the start the robot may cross to leave the inflated zone: no closer to an
    obstacle than the start, within the robot radius plus a cell of it. Returns a boolean mask."""
    res = costmap.resolution
    reach = costmap.robot_radius + 2.0 * res
    r = int(math.ceil(reach / res))
    mask = np.zeros(costmap.lethal.shape, bool)
    r0, r1 = max(0, row - r), min(costmap.height, row + r + 1)
    c0, c1 = max(0, col - r), min(costmap.width, col + r + 1)
    rr, cc = np.mgrid[r0:r1, c0:c1]
    near = np.hypot(rr - row, cc - col) * res <= reach
    d0 = costmap.distance[row, col]
    ok = near & ~costmap.occupied[r0:r1, c0:c1] & (costmap.distance[r0:r1, c0:c1] >= d0 - 0.5 * res)
    if not costmap.params.allow_unknown:
        ok &= ~costmap.unknown[r0:r1, c0:c1]
    mask[r0:r1, c0:c1] = ok & costmap.lethal[r0:r1, c0:c1]
    mask[row, col] = True
    return mask


def _describe_goal(costmap, col, row, gx, gy):
    """(reason, message) for a lethal goal cell."""
    if costmap.occupied[row, col]:
        return 'goal_in_obstacle', f'goal ({gx:.2f}, {gy:.2f}) is in an occupied cell'
    if costmap.unknown[row, col] and not costmap.params.allow_unknown:
        return 'goal_in_unknown', f'goal ({gx:.2f}, {gy:.2f}) is in unknown space'
    return 'goal_in_obstacle', (f'goal ({gx:.2f}, {gy:.2f}) is {costmap.distance[row, col]:.2f} m from an obstacle, '
                                f'closer than the robot radius {costmap.robot_radius:.2f} m')


def _nearest_reachable(costmap, gx, gy, tolerance, labels_ok):
    """Nearest non-lethal cell within `tolerance` (m) of (gx, gy) whose component is in labels_ok, or None."""
    res = costmap.resolution
    col, row = costmap.world_to_cell(gx, gy)
    r = int(math.ceil(tolerance / res)) + 1
    r0, r1 = max(0, row - r), min(costmap.height, row + r + 1)
    c0, c1 = max(0, col - r), min(costmap.width, col + r + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    rr, cc = np.mgrid[r0:r1, c0:c1]
    cx = costmap.origin[0] + (cc + 0.5) * res
    cy = costmap.origin[1] + (rr + 0.5) * res
    dist = np.hypot(cx - gx, cy - gy)
    labels = costmap.components()[r0:r1, c0:c1]
    ok = (dist <= tolerance) & np.isin(labels, list(labels_ok)) & (labels > 0)
    if not ok.any():
        return None
    k = np.argmin(np.where(ok, dist, np.inf))
    return int(cc.ravel()[k]), int(rr.ravel()[k])


def plan(costmap, start, goal, params: Optional[PlannerParams] = None):
    """Plan from start (x, y) to goal (x, y), both in the costmap's frame (m).

    Returns a PlanResult; raises PlanningError whose ``reason`` names why no plan exists.

    >>> from alandr.planning.costmap import Costmap, CostmapParams
    >>> grid = np.zeros((40, 40), np.int8); grid[0:30, 20] = 100                  # 2 m x 2 m, a wall at x = 1 m
    >>> cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.2))
    >>> result = plan(cm, (0.5, 0.5), (1.5, 0.5))
    >>> result.path[0].tolist(), result.path[-1].tolist(), bool(result.path[:, 1].max() > 1.5)
    ([0.5, 0.5], [1.5, 0.5], True)
    >>> try:
    ...     plan(cm, (0.5, 0.5), (1.02, 0.5))
    ... except PlanningError as err:
    ...     print(err.reason, '|', err)
    goal_in_obstacle | goal_in_obstacle: goal (1.02, 0.50) is in an occupied cell
    """
    params = params if params is not None else PlannerParams()
    params.validate()
    margin = params.search_margin_m
    window = None if margin < 0.0 else costmap.search_window(
        [start, goal], margin + params.goal_tolerance_m + costmap.resolution)
    if window is not None:
        # A SLAM map is mostly unknown around what the robot has seen: building the search over all of it cost
        # 140 ms per plan on a 512 x 512 map, against 16 ms on the room
        try:
            result = _plan(window, start, goal, params)
            result.cells = result.cells + window.window_offset
            return result
        except PlanningError as err:
            if err.reason != 'unreachable':
                raise
    return _plan(costmap, start, goal, params)


def _plan(costmap, start, goal, params):
    sx, sy = float(start[0]), float(start[1])
    gx, gy = float(goal[0]), float(goal[1])
    if not all(math.isfinite(v) for v in (sx, sy, gx, gy)):
        raise PlanningError('invalid_request', f'start ({sx}, {sy}) and goal ({gx}, {gy}) must be finite')
    scol, srow = costmap.world_to_cell(sx, sy)
    if not costmap.in_bounds(scol, srow):
        raise PlanningError('start_outside_map', f'start ({sx:.2f}, {sy:.2f}) is outside the map')
    if costmap.occupied[srow, scol]:
        raise PlanningError('start_in_obstacle', f'start ({sx:.2f}, {sy:.2f}) is in an occupied cell')
    labels = costmap.components()
    blocked = costmap.lethal
    unblocked = None
    start_escape = bool(costmap.lethal[srow, scol])
    if start_escape:
        zone = _escape_zone(costmap, scol, srow)
        touching = np.unique(labels[_dilate(zone)])
        start_labels = {int(v) for v in touching if v > 0}
        if not start_labels:
            raise PlanningError('start_in_obstacle',
                                f'start ({sx:.2f}, {sy:.2f}) is {costmap.distance[srow, scol]:.2f} m from an obstacle '
                                f'and cannot leave the inflated zone without getting closer')
        unblocked = np.argwhere(zone)[:, ::-1]
        blocked = costmap.lethal & ~zone
    else:
        start_labels = {int(labels[srow, scol])}

    gcol, grow = costmap.world_to_cell(gx, gy)
    failure = None
    if not costmap.in_bounds(gcol, grow):
        failure = ('goal_outside_map', f'goal ({gx:.2f}, {gy:.2f}) is outside the map')
    elif blocked[grow, gcol]:
        failure = _describe_goal(costmap, gcol, grow, gx, gy)
    elif not costmap.lethal[grow, gcol] and int(labels[grow, gcol]) not in start_labels:
        failure = ('unreachable', f'goal ({gx:.2f}, {gy:.2f}) is not connected to the start ({sx:.2f}, {sy:.2f}) '
                   f'through free space')
    goal_adjusted = False
    if failure is not None:
        if params.goal_tolerance_m <= 0.0:
            raise PlanningError(*failure)
        cell = _nearest_reachable(costmap, gx, gy, params.goal_tolerance_m, start_labels)
        if cell is None:
            raise PlanningError(failure[0], f'{failure[1]}, and no reachable free cell lies within the goal '
                                            f'tolerance {params.goal_tolerance_m:.2f} m')
        gcol, grow = cell
        gx, gy = costmap.cell_to_world(gcol, grow)
        goal_adjusted = True

    cells, cost, expansions = astar_cells(costmap, (scol, srow), (gcol, grow), params.cost_weight, unblocked)
    if cells is None:
        raise PlanningError('unreachable', f'no path from ({sx:.2f}, {sy:.2f}) to ({gx:.2f}, {gy:.2f})')
    dense = costmap.cells_to_world(cells)
    dense[0] = (sx, sy)
    dense[-1] = (gx, gy)
    path = simplify(costmap, dense, blocked) if params.simplify else dense
    path = polyline.resample(path, params.waypoint_spacing_m)
    return PlanResult(path=path, cells=cells, cost=float(cost), expansions=expansions, goal=(gx, gy),
                      goal_adjusted=goal_adjusted, start_escape=start_escape)


def _dilate(mask):
    """Mask grown by one cell in the 8 directions."""
    out = mask.copy()
    out[1:, :] |= mask[:-1, :]
    out[:-1, :] |= mask[1:, :]
    grown = out.copy()
    grown[:, 1:] |= out[:, :-1]
    grown[:, :-1] |= out[:, 1:]
    return grown


def path_blocked(costmap, path, first_index=0, old_costmap=None):
    """Index of the first waypoint at or after first_index whose segment to the next one crosses a lethal cell of
    `costmap` (or leaves it), ignoring cells that were already lethal in `old_costmap` (the map the path was planned
    on: its escape and docking stretches lie in lethal cells on purpose); None when the rest of the path is clear.
    The two maps may differ in size and origin (a growing SLAM map): cells are compared by world position."""
    path = polyline.as_path(path)
    for i in range(first_index, len(path)):
        b = path[min(i + 1, len(path) - 1)]
        cols, rows = _segment_cells(costmap, path[i], b)
        inside = (cols >= 0) & (rows >= 0) & (cols < costmap.width) & (rows < costmap.height)
        if not inside.all():
            return i
        hit = costmap.lethal[rows, cols]
        if hit.any() and old_costmap is not None:
            x = costmap.origin[0] + (cols[hit] + 0.5) * costmap.resolution
            y = costmap.origin[1] + (rows[hit] + 0.5) * costmap.resolution
            ocols = np.floor((x - old_costmap.origin[0]) / old_costmap.resolution).astype(np.int64)
            orows = np.floor((y - old_costmap.origin[1]) / old_costmap.resolution).astype(np.int64)
            known = (ocols >= 0) & (orows >= 0) & (ocols < old_costmap.width) & (orows < old_costmap.height)
            was_lethal = np.zeros(len(x), bool)  # a cell outside the old costmap was not lethal in it
            was_lethal[known] = old_costmap.lethal[orows[known], ocols[known]]
            hit = ~was_lethal
        if hit.any():
            return i
    return None


def brake_path(path, robot_xy, blocked_index, brake_m, stop_m, min_ahead_m=0.05):
    """While a path that the map now blocks at waypoint `blocked_index` (path_blocked) is replanned, what the robot
    should drive: None when the blockage is more than `brake_m` along the path ahead of the robot (drive on);
    otherwise the path from the robot's projection on to `stop_m` further, or to that waypoint (the last one whose
    stretch is clear) if it comes first, so that the follower brakes to a stop near where the replan starts; an
    empty array when less than `min_ahead_m` of it is left ahead of the robot (stop now).

    >>> path = np.array([(0.0, 0.0), (0.25, 0.0), (0.5, 0.0), (0.75, 0.0), (1.0, 0.0)])
    >>> brake_path(path, (0.1, 0.02), 3, 1.0, 0.2).round(6).tolist()   # blocked 0.65 m ahead: stop 0.2 m on
    [[0.1, 0.0], [0.25, 0.0], [0.3, 0.0]]
    >>> brake_path(path, (0.6, 0.0), 3, 1.0, 0.2).tolist()        # ... or at the waypoint before the blockage
    [[0.6, 0.0], [0.75, 0.0]]
    >>> brake_path(path, (0.1, 0.0), 3, 0.5, 0.2) is None, len(brake_path(path, (0.72, 0.0), 3, 1.0, 0.2))
    (True, 0)
    """
    path = polyline.as_path(path)
    _, nearest, segment, arc, _ = polyline.project(path, robot_xy)
    cumulative = polyline.cumulative_length(path)
    ahead = cumulative[blocked_index] - arc
    if ahead > brake_m:
        return None
    end = arc + min(ahead, stop_m)
    if end - arc < min_ahead_m:
        return np.zeros((0, 2))
    return _stretch(path, cumulative, nearest, segment, end)


def lead_path(path, robot_xy, blocked_index, lead_m, keep_m):
    """Where the replan of a path blocked at waypoint `blocked_index` starts when the robot drives on while it is
    planned (brake_path returned None): the path from the robot's projection to lead_m further along it, but not
    nearer than keep_m to the blockage. Its last point is the new plan's start, and the new plan continues it, so
    the follower switches to a plan that begins ahead of the robot instead of where it stood at the check (and
    would turn back to). Only the projection when no lead is left.

    >>> path = np.array([(0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.5, 0.0), (2.0, 0.0), (2.5, 0.0)])
    >>> lead_path(path, (0.1, 0.02), 5, 0.6, 1.0).round(6).tolist()
    [[0.1, 0.0], [0.5, 0.0], [0.7, 0.0]]
    >>> lead_path(path, (0.1, 0.02), 3, 0.6, 1.0).round(6).tolist()    # blocked 1.4 m ahead: 0.4 m of lead
    [[0.1, 0.0], [0.5, 0.0]]
    >>> lead_path(path, (0.1, 0.02), 2, 0.6, 1.0).round(6).tolist()
    [[0.1, 0.0]]
    """
    path = polyline.as_path(path)
    _, nearest, segment, arc, _ = polyline.project(path, robot_xy)
    cumulative = polyline.cumulative_length(path)
    end = min(arc + lead_m, cumulative[blocked_index] - keep_m)
    if end <= arc + 1e-9:
        return nearest[None, :]
    return _stretch(path, cumulative, nearest, segment, end)


def _stretch(path, cumulative, nearest, segment, end):
    """The path from `nearest` (a point on `segment`) to arc length `end`, which lies beyond it."""
    inside = path[segment + 1:][cumulative[segment + 1:] < end - 1e-9]
    return np.vstack([nearest, inside, polyline.point_at(path, cumulative, end)])
