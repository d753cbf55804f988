# SPDX-License-Identifier: BSD-3-Clause
"""Approach poses: where the base should stand so the arm reaches a target (a block on the floor, a place point).

The target is put beside the robot (to its left or right, abeam of the UR3 base), so the last straight stretch of
a docking approach runs parallel to the target instead of over it, and the base never has to turn next to it.
Candidates are generated around the target for a ring of headings, kept when the arm's reachability test passes
(`GraspPlanner.check_block` for a pick, the tool-down reach of the place pose and the pose above it for a place)
and when `is_free(pose)` says the footprint is clear (the node checks the map), then ordered by preference (the
nominal lateral offset first) plus the distance from the robot.

>>> from alandr.arm.reach import GraspPlanner
>>> from alandr.arm.ur3 import load_ur3
>>> from alandr.robot import load_robot
>>> planner = GraspPlanner(load_ur3(), load_robot())
>>> best = choose_approach(planner, (0.6, -0.2), 'pick', robot_xy=(-2.7, -2.0))
>>> best.ok, round(math.hypot(best.pose[0] - 0.6, best.pose[1] + 0.2), 2)
(True, 0.36)
"""
import dataclasses
import math
from typing import Callable, List, Optional, Sequence, Tuple

Pose = Tuple[float, float, float]


@dataclasses.dataclass
class ApproachParams:
    """Where the target may lie in base_link (ahead of the UR3 base by `forward_m`, beside it by `lateral_m`)."""

    lateral_m: Sequence[float] = (0.35, 0.40, 0.45, 0.30)   # m, target to the UR3 base's side; first = preferred
    forward_m: Sequence[float] = (0.0, 0.05, -0.05)   # m, target ahead (+) of the UR3 base
    yaw_step_rad: float = math.pi / 12                # heading spacing of the candidates
    place_margin_m: float = 0.02                      # reach margin required for the place poses
    place_approach_m: float = 0.06                    # the place approach above the place pose (SequenceParams)
    rank_weight_m: float = 0.3                        # m of driving distance one preference rank is worth


@dataclasses.dataclass
class Approach:
    ok: bool
    pose: Optional[Pose] = None          # base_link (x, y, yaw) in the target's frame
    reason: str = ''
    candidates: int = 0                  # how many passed the reach test (up to the chosen one, if any)


def candidate_poses(target_xy, ur3_x, params=None) -> List[Tuple[int, Pose]]:
    """(preference rank, base pose) with target_xy at (ur3_x + forward, +-lateral) in base_link, every heading.

    >>> poses = candidate_poses((0.0, 0.0), 0.10, ApproachParams(lateral_m=(0.35,), forward_m=(0.0,),
    ...                                                        yaw_step_rad=math.pi / 2))
    >>> [(r, tuple(round(v, 2) for v in p)) for r, p in poses[:2]]
    [(0, (-0.1, -0.35, 0.0)), (0, (-0.1, 0.35, 0.0))]
    """
    p = params or ApproachParams()
    n = max(1, int(round(2 * math.pi / p.yaw_step_rad)))
    out = []
    for rank_l, lateral in enumerate(p.lateral_m):
        for rank_f, forward in enumerate(p.forward_m):
            for k in range(n):
                yaw = math.atan2(math.sin(k * 2 * math.pi / n), math.cos(k * 2 * math.pi / n))
                c, s = math.cos(yaw), math.sin(yaw)
                for side in (1.0, -1.0):
                    bx, by = ur3_x + forward, side * lateral      # the target in base_link
                    pose = (target_xy[0] - (c * bx - s * by), target_xy[1] - (s * bx + c * by), yaw)
                    out.append((rank_l + rank_f, pose))
    return out


def reachable(planner, target_xy, pose, purpose, surface_z=0.0, params=None) -> bool:
    """Can the arm pick (a block on the floor at target_xy) or place (on a surface at height surface_z) from pose?"""
    p = params or ApproachParams()
    if purpose == 'pick':
        return planner.check_block(target_xy, pose).graspable
    point = planner.world_to_ur3((target_xy[0], target_xy[1], surface_z), pose)
    for lift in (0.0, p.place_approach_m):
        T = planner.place_pose(point + (0.0, 0.0, lift))
        yaw = math.atan2(T[1, 1], T[0, 1])
        if planner.reach.margin_m(T[:3, 3], yaw) <= p.place_margin_m:
            return False
    centre = planner.ur3_to_base(point)
    return planner.footprint_gap_m(centre, planner.params.block_size_m / math.sqrt(2)) >= \
        planner.params.footprint_clearance_m


def choose_approach(planner, target_xy, purpose, robot_xy=None, is_free: Callable[[Pose], bool] = None,
                    surface_z=0.0, exclude: Sequence[Pose] = (), params=None, exclude_radius_m=0.05) -> Approach:
    """The best free base pose from which the arm reaches target_xy (purpose 'pick' or 'place').

    Poses within exclude_radius_m (and 0.2 rad) of one in `exclude` (approaches that already failed) are skipped.
    Returns Approach(ok=False, reason='unreachable: ...') when no candidate passes.
    """
    p = params or ApproachParams()
    if purpose not in ('pick', 'place'):
        raise ValueError(f"purpose must be 'pick' or 'place', got {purpose!r}")
    is_free = is_free or (lambda pose: True)
    ur3_x = planner.robot.ur3_base_pose[0]
    scored = []
    for rank, pose in candidate_poses(target_xy, ur3_x, p):
        if any(math.hypot(pose[0] - e[0], pose[1] - e[1]) < exclude_radius_m
               and abs(math.remainder(pose[2] - e[2], 2 * math.pi)) < 0.2 for e in exclude):
            continue
        distance = 0.0 if robot_xy is None else math.hypot(pose[0] - robot_xy[0], pose[1] - robot_xy[1])
        scored.append((distance + p.rank_weight_m * rank, pose))
    scored.sort(key=lambda item: item[0])
    reach_ok = 0
    for _, pose in scored:
        # best score first, and the reach test (inverse kinematics) only up to the first free pose: it costs far
        # more than the score, and most candidates lie behind the chosen one
        if not reachable(planner, target_xy, pose, purpose, surface_z, p):
            continue
        reach_ok += 1
        if is_free(pose):
            return Approach(True, pose, '', reach_ok)
    what = 'no reachable base pose' if not reach_ok else f'all {reach_ok} reachable base poses are blocked'
    return Approach(False, None, f'unreachable: {what} for {purpose} at ({target_xy[0]:.2f}, {target_xy[1]:.2f})',
                    reach_ok)


@dataclasses.dataclass
class MapChoice:
    approach: Approach
    over_unknown: bool = False          # the chosen footprint lies (partly) on unknown cells
    dock_failures: int = 0              # candidates refused because no docking plan reaches them


def _corners(cx, cy, yaw, x0, y0, x1, y1):
    c, s = math.cos(yaw), math.sin(yaw)
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]


def rectangles_overlap(a, b) -> bool:
    """Do two convex quadrilaterals (4 corners each, in order) overlap? Separating-axis test on their edge normals.

    >>> square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    >>> rectangles_overlap(square, [(0.9, 0.9), (2, 0.9), (2, 2), (0.9, 2)]), rectangles_overlap(
    ...     square, [(1.1, 0), (2, 0), (2, 1), (1.1, 1)])
    (True, False)
    """
    for poly in (a, b):
        for i in range(4):
            (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % 4]
            nx, ny = y0 - y1, x1 - x0
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) < min(pb) or max(pb) < min(pa):
                return False
    return True


def keep_out_violated(pose, rectangles, keep_out, margin_m) -> bool:
    """Does any robot rectangle (base_link, grown by margin_m) at pose (world) overlap a keep-out box (world)?

    keep_out: boxes (x, y, yaw, size_x, size_y) such as the table; exact geometry, no grid quantisation.
    """
    for x0, y0, x1, y1 in rectangles:
        mine = _corners(pose[0], pose[1], pose[2], x0 - margin_m, y0 - margin_m, x1 + margin_m, y1 + margin_m)
        for bx, by, byaw, sx, sy in keep_out:
            if rectangles_overlap(mine, _corners(bx, by, byaw, -sx / 2, -sy / 2, sx / 2, sy / 2)):
                return True
    return False


def choose_on_map(planner, grid, resolution, origin, T_map_world, target_xy, purpose, robot_world, margin_m=0.03,
                  surface_z=0.0, exclude: Sequence[Pose] = (), params=None, dock_checks=12, robot=None,
                  docking_params=None, keep_out=(), keep_out_margin_m=0.08, straight_in=False,
                  obstacles=()) -> MapChoice:
    """choose_approach on an occupancy grid (map frame; poses and points in world, T_map_world = world in map).

    A candidate must have its footprint and arm envelope (grown by margin_m) on free cells - known free ones first,
    and only when no candidate passes, free or unknown ones - keep keep_out_margin_m from every keep_out box (world
    (x, y, yaw, size_x, size_y), exact), and have a docking plan (alandr.planning.docking, the planner's algorithm,
    through unknown cells as the planner plans) from robot_world; at most dock_checks docking checks per pass. A
    docking failure caused by the robot's own cell (start_in_obstacle, ...) does not count against the candidate.
    straight_in: the docking stretch must run along the pose's own heading (no turn in place at the end), the
    report's sideways approach; the planner tries that heading first.
    obstacles: polygons ((x, y) vertices in world) whose cells count as occupied in both checks, as planner_node's
    keep-out area does (the seen block while the base drives to it), so the chosen pose has the docking plan the
    planner will find.
    """
    from alandr.planning import astar
    from alandr.planning.costmap import Costmap, CostmapParams
    from alandr.planning.docking import DockingParams, footprint_collides, plan_docking, robot_rectangles
    from alandr.task.map_view import to_map as pose_to_map

    def to_map(pose):
        return tuple(float(v) for v in pose_to_map(T_map_world, *pose))

    rects = robot_rectangles(robot if robot is not None else planner.robot)
    obstacles = [[to_map((x, y, 0.0))[:2] for x, y in polygon] for polygon in obstacles]
    docking_map = Costmap(grid, resolution, origin, CostmapParams(allow_unknown=True), obstacles)
    start = to_map(robot_world)[:2]
    failures = 0
    for allow_unknown in (False, True):
        costmap = Costmap(grid, resolution, origin, CostmapParams(allow_unknown=allow_unknown), obstacles)
        left = [dock_checks]

        def usable(pose):
            nonlocal failures
            mx, my, myaw = to_map(pose)
            if keep_out and keep_out_violated(pose, rects, keep_out, keep_out_margin_m):
                return False
            if footprint_collides(costmap, (mx, my, myaw), rects, margin=margin_m) or left[0] <= 0:
                return False
            left[0] -= 1
            try:
                plan_docking(docking_map, start, (mx, my), final_yaw=myaw,
                             approach_heading=myaw if straight_in else None,
                             params=docking_params or DockingParams(), robot=robot or planner.robot)
            except astar.PlanningError as err:
                if err.reason in ('start_in_obstacle', 'start_outside_map', 'no_map'):
                    return True         # says nothing about this pose: the planner will escape or refuse
                failures += 1
                return False
            return True

        best = choose_approach(planner, target_xy, purpose, robot_xy=robot_world[:2], is_free=usable,
                               surface_z=surface_z, exclude=exclude, params=params)
        if best.ok:
            return MapChoice(best, allow_unknown, failures)
    if failures:
        best.reason += f' ({failures} had no docking plan)'
    return MapChoice(best, False, failures)


def place_target(dropoff_xy, table, shift_m, inset_m):
    """The point to put the block on: the drop-off point moved shift_m towards the table's nearest edge, but kept
    inset_m inside it. The base can then stand that much farther from the table (the drop-off tolerance pays for it).

    table: anything with x, y, yaw, size (the world's table box).
    >>> from alandr.sim.world import load_world
    >>> t = load_world('worlds/scene1.yaml').table                  # north edge at y = -1.7
    >>> [round(v, 3) for v in place_target((2.8, -1.85), t, 0.06, 0.06)], place_target((2.8, -1.75), t, 0.06, 0.06)
    ([2.8, -1.79], (2.8, -1.75))
    """
    if shift_m < 0 or inset_m < 0:
        raise ValueError(f'place_target: shift_m and inset_m must be >= 0, got {shift_m}, {inset_m}')
    c, s = math.cos(table.yaw), math.sin(table.yaw)
    dx, dy = dropoff_xy[0] - table.x, dropoff_xy[1] - table.y
    lx, ly = c * dx + s * dy, -s * dx + c * dy                     # in the table's frame
    hx, hy = table.size[0] / 2, table.size[1] / 2
    # the nearest edge: +-x or +-y, by the distance from the point to it
    gaps = {(1, 0): hx - lx, (-1, 0): hx + lx, (0, 1): hy - ly, (0, -1): hy + ly}
    (ex, ey), gap = min(gaps.items(), key=lambda item: item[1])
    move = max(0.0, min(shift_m, gap - inset_m))
    lx, ly = lx + ex * move, ly + ey * move
    return (round(table.x + c * lx - s * ly, 9), round(table.y + s * lx + c * ly, 9))


def place_points(dropoff_xy, target_xy, steps):
    """Where Release tries to put the block: the drop-off point, then `steps` equal steps on the way to target_xy
    (the shifted place point); just target_xy when steps is 0.

    >>> [tuple(round(v, 3) for v in p) for p in place_points((2.8, -1.85), (2.8, -1.77), 2)]
    [(2.8, -1.85), (2.8, -1.81), (2.8, -1.77)]
    """
    n = max(0, int(steps))
    if not n:
        return [tuple(target_xy)]
    return [tuple(d + k / n * (t - d) for d, t in zip(dropoff_xy, target_xy)) for k in range(n + 1)]
