# SPDX-License-Identifier: BSD-3-Clause
"""Survey stops: base poses outside the block region from which oblique camera looks (Arm SURVEY) cover it.

The lidar cannot see the 0.05 m block, so the base must not drive over the block region before the camera has
found the block. A survey look puts the camera ``survey_height_m`` above the UR3 base and aims it at a point
``aim_distance_m`` ahead (GraspPlanner.survey_camera_pose); a floor point counts as seen when the block's top face
there projects inside the image (``border_px`` in) onto at least ``min_area_px`` pixels (the blob detector needs
20): area = fx fy s^2 cos(theta) / r^2 (r the distance, theta between the face normal and the line of sight).
Candidate stops lie on the outline of the region grown by ``region_margin_m`` plus the footprint's circumscribed
radius plus ``standoff_m``, every ``candidate_step_m``, facing the region centre; a candidate is kept when the
robot's rectangles (grown by nothing) stay ``region_margin_m`` clear of the region (approach.keep_out_violated)
and ``is_free(pose)`` (the node checks the map). Stops are chosen greedily: the most newly covered grid points
(``grid_step_m`` over the region) per metre driven from the previous stop, until the grid is covered.

>>> from alandr.arm.reach import GraspPlanner
>>> from alandr.arm.ur3 import load_ur3
>>> from alandr.robot import load_robot
>>> planner = GraspPlanner(load_ur3(), load_robot())
>>> plan = plan_survey(planner, ((0.0, 1.2), (-0.6, 0.2)), robot_xy=(-2.7, -2.0))
>>> plan.uncovered, len(plan.stops) <= 4, plan.stops[0].pose[0] < 0.0     # all seen; the first stop west of it
(0, True, True)
"""
import dataclasses
import math
from typing import Callable, List, Sequence, Tuple

import numpy as np

from alandr.task.approach import keep_out_violated

Pose = Tuple[float, float, float]


@dataclasses.dataclass
class SurveyParams:
    region_margin_m: float = 0.10        # m, the base keeps this clear of the block region until the block is found
    standoff_m: float = 0.05             # m, candidate stops this much beyond the closest allowed distance
    candidate_step_m: float = 0.25       # m, spacing of the candidate stops along the grown outline
    aim_distance_m: float = 0.9          # m, aim point ahead of the UR3 base (base_link x)
    aim_bearings_rad: Sequence[float] = (0.0, -0.55, 0.55)   # aim directions in base_link
    min_area_px: float = 60.0            # block top face in the image; the blob detector needs 20
    border_px: float = 8.0
    grid_step_m: float = 0.1             # m, region points that must be seen
    distance_weight: float = 1.0         # score = new points / (distance_weight * metres + 1)
    camera_radius_m: float = 0.2         # = SequenceParams.survey_radius_m
    camera_height_m: float = 0.4         # = SequenceParams.survey_height_m


@dataclasses.dataclass
class SurveyStop:
    pose: Pose                           # base_link in world
    aims: List[Tuple[float, float]]      # world floor points to aim SURVEY looks at, in order
    covers: int                          # grid points newly seen from this stop


@dataclasses.dataclass
class SurveyPlan:
    stops: List[SurveyStop]
    uncovered: int                       # grid points no stop sees
    grid: int                            # grid points in all


def region_box(region, margin_m=0.0):
    """((x0, x1), (y0, y1)) -> keep-out box (x, y, yaw, size_x, size_y) grown by margin_m."""
    (x0, x1), (y0, y1) = region
    return (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0, x1 - x0 + 2 * margin_m, y1 - y0 + 2 * margin_m)


def region_outline(region, margin_m=0.0):
    """((x0, x1), (y0, y1)) grown by margin_m -> its four corners (counter-clockwise from the lower left).

    >>> region_outline(((0.0, 1.0), (0.0, 0.5)), 0.5)
    [(-0.5, -0.5), (1.5, -0.5), (1.5, 1.0), (-0.5, 1.0)]
    """
    (x0, x1), (y0, y1) = region
    m = margin_m
    return [(x0 - m, y0 - m), (x1 + m, y0 - m), (x1 + m, y1 + m), (x0 - m, y1 + m)]


def in_region(point, region, grow_m=0.0):
    """Is point (x, y) inside region ((x0, x1), (y0, y1)) grown by grow_m (edges included)? False for None.

    >>> in_region((1.05, 0.0), ((0.0, 1.0), (0.0, 0.5)), 0.1), in_region((1.15, 0.0), ((0.0, 1.0), (0.0, 0.5)), 0.1)
    (True, False)
    """
    if point is None:
        return False
    (x0, x1), (y0, y1) = region
    return x0 - grow_m <= point[0] <= x1 + grow_m and y0 - grow_m <= point[1] <= y1 + grow_m


def region_grid(region, step_m):
    """Points step_m apart over the region (edges included)."""
    (x0, x1), (y0, y1) = region
    xs = np.linspace(x0, x1, max(2, int(round((x1 - x0) / step_m)) + 1))
    ys = np.linspace(y0, y1, max(2, int(round((y1 - y0) / step_m)) + 1))
    return np.array([(x, y) for x in xs for y in ys])


def _pose_matrix(pose):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([[c, -s, 0, pose[0]], [s, c, 0, pose[1]], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def look_camera(planner, pose, aim_xy, params=None):
    """(camera pose in world (4 x 4), IK ok) of a SURVEY look from base pose at the floor point aim_xy."""
    p = params or SurveyParams()
    size = planner.params.block_size_m
    aim_ur3 = planner.world_to_ur3((aim_xy[0], aim_xy[1], size), pose)
    T_tool, T_cam = planner.survey_camera_pose(aim_ur3, p.camera_radius_m, p.camera_height_m)
    ok = planner.solver.solve(T_tool, planner.model.home).success
    return _pose_matrix(pose) @ planner.base_to_ur3_matrix() @ T_cam, ok


def seen(T_world_cam, points_xy, intrinsics, size_m, params=None):
    """Boolean mask: which floor points (block top face at z = size_m) a camera at T_world_cam sees (see above)."""
    p = params or SurveyParams()
    P = np.column_stack([points_xy, np.full(len(points_xy), size_m)])
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    C = (P - t) @ R                       # optical frame
    z = C[:, 2]
    ok = z > 0.05
    zs = np.where(ok, z, 1.0)
    u = intrinsics.fx * C[:, 0] / zs + intrinsics.cx
    v = intrinsics.fy * C[:, 1] / zs + intrinsics.cy
    ok &= (u >= p.border_px) & (u <= intrinsics.width - 1 - p.border_px)
    ok &= (v >= p.border_px) & (v <= intrinsics.height - 1 - p.border_px)
    r = np.linalg.norm(P - t, axis=1)
    cos_theta = np.abs(t[2] - size_m) / np.maximum(r, 1e-6)
    area = intrinsics.fx * intrinsics.fy * size_m ** 2 * cos_theta / np.maximum(r, 1e-6) ** 2
    return ok & (area >= p.min_area_px)


def candidate_stops(region, footprint, params=None) -> List[Pose]:
    """Base poses on the grown region outline every candidate_step_m, facing the region centre."""
    p = params or SurveyParams()
    (x0, x1), (y0, y1) = region
    fx0, fy0, fx1, fy1 = footprint
    radius = max(math.hypot(a, b) for a in (fx0, fx1) for b in (fy0, fy1))
    g = p.region_margin_m + radius + p.standoff_m
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    corners = [(x0 - g, y0 - g), (x1 + g, y0 - g), (x1 + g, y1 + g), (x0 - g, y1 + g)]
    out = []
    for i in range(4):
        (ax, ay), (bx, by) = corners[i], corners[(i + 1) % 4]
        n = max(1, int(math.ceil(math.hypot(bx - ax, by - ay) / p.candidate_step_m)))
        for k in range(n):
            x, y = ax + (bx - ax) * k / n, ay + (by - ay) * k / n
            out.append((x, y, math.atan2(cy - y, cx - x)))
    return out


def plan_survey(planner, region, robot_xy, is_free: Callable[[Pose], bool] = None, params=None,
                intrinsics=None, rectangles=None) -> SurveyPlan:
    """Survey stops covering region ((x0, x1), (y0, y1)) from outside it, nearest first (see the module docstring).

    rectangles: the robot's rectangles in base_link (default: the footprint and the arm's transit envelope).
    """
    from alandr.vision.blob import CameraIntrinsics
    p = params or SurveyParams()
    if intrinsics is None:
        from alandr.sim.camera import CameraParams
        c = CameraParams()
        intrinsics = CameraIntrinsics.from_fov(c.horizontal_fov_rad, c.width, c.height)
    robot = planner.robot
    rects = rectangles or [tuple(robot.footprint), tuple(robot.arm_transit_envelope)]
    box = region_box(region)
    is_free = is_free or (lambda pose: True)
    size = planner.params.block_size_m
    grid = region_grid(region, p.grid_step_m)
    # the looks are the same in base_link for every stop: their IK once
    base_looks = []
    for bearing in p.aim_bearings_rad:
        aim = (robot.ur3_base_pose[0] + p.aim_distance_m * math.cos(bearing), p.aim_distance_m * math.sin(bearing))
        T_cam, ok = look_camera(planner, (0.0, 0.0, 0.0), aim, p)
        if ok:
            base_looks.append((aim, T_cam))
    options = []
    for pose in candidate_stops(region, robot.footprint, p):
        if keep_out_violated(pose, rects, [box], p.region_margin_m) or not is_free(pose):
            continue
        T = _pose_matrix(pose)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        looks = [((pose[0] + c * ax - s * ay, pose[1] + s * ax + c * ay), seen(T @ T_cam, grid, intrinsics, size, p))
                 for (ax, ay), T_cam in base_looks]
        if looks:
            options.append((pose, looks))
    uncovered = np.ones(len(grid), dtype=bool)
    here = tuple(robot_xy)
    stops = []
    while uncovered.any() and options:
        best = None
        for index, (pose, looks) in enumerate(options):
            new = np.zeros(len(grid), dtype=bool)
            for _, mask in looks:
                new |= mask
            gain = int((new & uncovered).sum())
            if gain == 0:
                continue
            score = gain / (p.distance_weight * math.hypot(pose[0] - here[0], pose[1] - here[1]) + 1.0)
            if best is None or score > best[0]:
                best = (score, index)
        if best is None:
            break
        pose, looks = options.pop(best[1])
        aims, before = [], int(uncovered.sum())
        for aim, mask in sorted(looks, key=lambda look: -int((look[1] & uncovered).sum())):
            if (mask & uncovered).any():
                aims.append(aim)
                uncovered &= ~mask
        stops.append(SurveyStop(pose, aims, before - int(uncovered.sum())))
        here = pose[:2]
    return SurveyPlan(stops, int(uncovered.sum()), len(grid))
