# SPDX-License-Identifier: BSD-3-Clause
"""Final approach ("docking") checked against the robot's real footprint instead of its circumscribed circle.

The costmap keeps the robot's centre a circumscribed radius (0.31 m) away from obstacles, but the UR3 reaches only
about 0.5 m, so the last stretch to the table or to a block by a wall must come closer. As the report's sideways
approach did, the last stretch is a straight line driven at a fixed heading, and every pose along it (every
``step_m``) plus the turn in place to the final yaw (every ``yaw_step_rad``) is checked against the footprint
rectangle and the arm's transit envelope (config/robot.yaml ``footprint``, ``arm_transit_envelope``), grown by
``margin_m``, on the occupied (and, unless allowed, unknown) cells.

Steps of ``plan_docking``: for each candidate approach heading (the given one; or the final yaw, then headings every
``heading_step_rad`` ordered by closeness to the start-to-goal bearing), back off from the goal along the heading
until the robot's centre is outside the inflated zone and reachable (the pre-dock pose), checking the footprint at
each pose; the first heading that works gives A* (astar.plan) to the pre-dock pose followed by the straight stretch.
"""
import dataclasses
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from alandr.planning import astar, polyline
from alandr.robot import load_robot


@dataclasses.dataclass
class DockingParams:
    """Final-approach parameters (defaults are the one source of config/planner.yaml's ``docking`` values)."""

    margin_m: float = 0.03  # clearance kept between obstacles and the footprint/arm rectangles
    step_m: float = 0.02  # pose spacing along the straight stretch for the footprint check
    yaw_step_rad: float = 0.05  # yaw spacing of the final turn-in-place check
    max_approach_m: float = 1.5  # longest straight final stretch
    heading_step_rad: float = math.pi / 12  # candidate approach headings when none is given

    def validate(self):
        for name in ('step_m', 'yaw_step_rad', 'max_approach_m', 'heading_step_rad'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'docking {name} must be > 0, got {getattr(self, name)!r}')
        if not self.margin_m >= 0.0:
            raise ValueError(f'docking margin_m must be >= 0, got {self.margin_m!r}')


@dataclasses.dataclass
class DockingResult:
    path: np.ndarray  # (N, 2) waypoints: A* to the pre-dock pose, then the straight stretch to the goal
    approach_heading: float  # rad, the robot's heading along the straight stretch
    predock: Tuple[float, float]  # where the straight stretch starts
    final_yaw: Optional[float]  # the requested final yaw, checked for the turn in place at the goal
    approach_index: int  # index in `path` of the pre-dock waypoint
    plan: astar.PlanResult  # the A* part


def robot_rectangles(robot=None):
    """Footprint and arm transit envelope as [(x_min, y_min, x_max, y_max)] in base_link (m)."""
    robot = robot if robot is not None else load_robot()
    return [tuple(robot.footprint), tuple(robot.arm_transit_envelope)]


def _obstacles(costmap):
    obstacles = costmap.occupied
    if not costmap.params.allow_unknown:
        obstacles = obstacles | costmap.unknown
    return obstacles


def footprint_collides(costmap, pose, rectangles, margin=0.03, obstacles=None):
    """True when an obstacle cell (occupied; unknown unless allowed; or outside the map) lies inside one of the
    rectangles (base_link, grown by margin plus half a cell) placed at pose (x, y, yaw).

    >>> from alandr.planning.costmap import Costmap, CostmapParams
    >>> grid = np.zeros((40, 40), np.int8); grid[:, 30] = 100                    # a wall at x = 1.50 .. 1.55 m
    >>> cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.31))
    >>> rects = [(-0.25, -0.19, 0.22, 0.19)]
    >>> footprint_collides(cm, (1.20, 1.0, 0.0), rects), footprint_collides(cm, (1.30, 1.0, 0.0), rects)
    (False, True)
    >>> footprint_collides(cm, (1.25, 1.0, math.pi / 2), rects)                 # sideways: 0.19 m half-width
    False
    """
    obstacles = _obstacles(costmap) if obstacles is None else obstacles
    x, y, yaw = pose
    grow = margin + 0.5 * costmap.resolution
    c, s = math.cos(yaw), math.sin(yaw)
    for x0, y0, x1, y1 in rectangles:
        corners = np.array([(x0 - grow, y0 - grow), (x1 + grow, y0 - grow), (x1 + grow, y1 + grow),
                            (x0 - grow, y1 + grow)])
        wx = x + c * corners[:, 0] - s * corners[:, 1]
        wy = y + s * corners[:, 0] + c * corners[:, 1]
        c0, r0 = costmap.world_to_cell(wx.min(), wy.min())
        c1, r1 = costmap.world_to_cell(wx.max(), wy.max())
        if c0 < 0 or r0 < 0 or c1 >= costmap.width or r1 >= costmap.height:
            return True
        rows, cols = np.mgrid[r0:r1 + 1, c0:c1 + 1]
        block = obstacles[r0:r1 + 1, c0:c1 + 1]
        if not block.any():
            continue
        cx = costmap.origin[0] + (cols[block] + 0.5) * costmap.resolution - x
        cy = costmap.origin[1] + (rows[block] + 0.5) * costmap.resolution - y
        bx = c * cx + s * cy  # obstacle cell centres in base_link
        by = -s * cx + c * cy
        inside = (bx >= x0 - grow) & (bx <= x1 + grow) & (by >= y0 - grow) & (by <= y1 + grow)
        if inside.any():
            return True
    return False


def first_collision(costmap, poses, rectangles, margin=0.03):
    """Index of the first pose (x, y, yaw) whose footprint collides, or None when all are clear."""
    obstacles = _obstacles(costmap)
    for i, pose in enumerate(poses):
        if footprint_collides(costmap, pose, rectangles, margin, obstacles):
            return i
    return None


def turn_poses(x, y, yaw_from, yaw_to, step):
    """Poses of a turn in place from yaw_from to yaw_to the short way round, every `step` rad, both ends included."""
    delta = polyline.wrap_angle(yaw_to - yaw_from)
    n = max(1, int(math.ceil(abs(delta) / step)))
    return [(x, y, yaw_from + delta * k / n) for k in range(n + 1)]


def _headings(bearing, step, given, final_yaw=None):
    """Candidate approach headings: the given one only; else the final yaw first (no turn at the goal), then
    headings every `step` from the start-to-goal bearing outwards."""
    if given is not None:
        return [float(given)]
    n = int(round(2.0 * math.pi / step))
    offsets = sorted((polyline.wrap_angle(k * step) for k in range(n)), key=abs)
    first = [] if final_yaw is None else [polyline.wrap_angle(final_yaw)]
    return first + [polyline.wrap_angle(bearing + o) for o in offsets]


def plan_docking(costmap, start, goal, final_yaw=None, approach_heading=None, params=None, planner_params=None,
                 robot=None):
    """Plan from start (x, y) to goal (x, y) with a footprint-checked straight final stretch.

    final_yaw (rad), when given, is checked as a turn in place at the goal. approach_heading (rad) forces the
    heading of the stretch; by default headings are tried from the start-to-goal bearing outwards.
    Raises astar.PlanningError with reason 'docking_blocked' when no heading works.

    >>> from alandr.planning.costmap import Costmap, CostmapParams
    >>> grid = np.zeros((40, 60), np.int8); grid[:, 40] = 100                    # a wall at x = 2.00 .. 2.05 m
    >>> cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.314))
    >>> result = plan_docking(cm, (0.5, 1.0), (1.71, 1.0))                   # arm envelope 0.04 m from the wall
    >>> result.path[-1].tolist(), round(result.approach_heading, 3), cm.is_lethal_world(1.71, 1.0)
    ([1.71, 1.0], 0.0, True)
    >>> try:                                                                 # no room to turn there
    ...     plan_docking(cm, (0.5, 1.0), (1.72, 1.0), final_yaw=math.pi / 2, approach_heading=0.0)
    ... except astar.PlanningError as err:
    ...     print(err.reason)
    docking_blocked
    """
    params = params if params is not None else DockingParams()
    params.validate()
    planner_params = planner_params if planner_params is not None else astar.PlannerParams()
    rects = robot_rectangles(robot)
    gx, gy = float(goal[0]), float(goal[1])
    sx, sy = float(start[0]), float(start[1])
    bearing = math.atan2(gy - sy, gx - sx)
    obstacles = _obstacles(costmap)
    labels = costmap.components()
    reasons = []
    for heading in _headings(bearing, params.heading_step_rad, approach_heading, final_yaw):
        end_yaw = heading if final_yaw is None else final_yaw
        turn = turn_poses(gx, gy, heading, end_yaw, params.yaw_step_rad)
        if any(footprint_collides(costmap, p, rects, params.margin_m, obstacles) for p in turn):
            reasons.append(f'heading {heading:.2f}: footprint collides at the goal')
            continue
        ux, uy = math.cos(heading), math.sin(heading)
        n_max = int(math.ceil(params.max_approach_m / params.step_m))
        predock = None
        for k in range(n_max + 1):
            s = k * params.step_m
            px, py = gx - s * ux, gy - s * uy
            if footprint_collides(costmap, (px, py, heading), rects, params.margin_m, obstacles):
                break
            col, row = costmap.world_to_cell(px, py)
            if costmap.in_bounds(col, row) and not costmap.lethal[row, col] and labels[row, col] > 0:
                predock = (px, py)
                break
        if predock is None:
            reasons.append(f'heading {heading:.2f}: no collision-free straight stretch out of the inflated zone '
                           f'within {params.max_approach_m:.2f} m')
            continue
        try:
            result = astar.plan(costmap, (sx, sy), predock, dataclasses.replace(planner_params, goal_tolerance_m=0.0))
        except astar.PlanningError as err:
            reasons.append(f'heading {heading:.2f}: {err}')
            continue
        stretch = polyline.resample([predock, (gx, gy)], planner_params.waypoint_spacing_m)
        path = np.vstack([result.path, stretch[1:]]) if len(stretch) > 1 else result.path
        return DockingResult(path=path, approach_heading=heading, predock=predock, final_yaw=final_yaw,
                             approach_index=len(result.path) - 1, plan=result)
    detail = '; '.join(reasons[:3]) + (f' (and {len(reasons) - 3} more headings)' if len(reasons) > 3 else '')
    raise astar.PlanningError('docking_blocked', f'no final approach to ({gx:.2f}, {gy:.2f}): {detail}')


def stretch_poses(path: Sequence, heading: float, step: float):
    """Poses every `step` m along a polyline at a fixed heading (for checking a straight stretch)."""
    pts = polyline.resample(path, step)
    return [(float(x), float(y), heading) for x, y in pts]
