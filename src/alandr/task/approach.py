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
    candidates: int = 0                  # how many passed the reach test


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
    scored, reach_ok = [], 0
    for rank, pose in candidate_poses(target_xy, ur3_x, p):
        if any(math.hypot(pose[0] - e[0], pose[1] - e[1]) < exclude_radius_m
               and abs(math.remainder(pose[2] - e[2], 2 * math.pi)) < 0.2 for e in exclude):
            continue
        if not reachable(planner, target_xy, pose, purpose, surface_z, p):
            continue
        reach_ok += 1
        distance = 0.0 if robot_xy is None else math.hypot(pose[0] - robot_xy[0], pose[1] - robot_xy[1])
        scored.append((distance + p.rank_weight_m * rank, pose))
    scored.sort(key=lambda item: item[0])
    for _, pose in scored:
        if is_free(pose):
            return Approach(True, pose, '', reach_ok)
    what = 'no reachable base pose' if not reach_ok else f'all {reach_ok} reachable base poses are blocked'
    return Approach(False, None, f'unreachable: {what} for {purpose} at ({target_xy[0]:.2f}, {target_xy[1]:.2f})',
                    reach_ok)
