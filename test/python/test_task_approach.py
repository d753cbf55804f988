# SPDX-License-Identifier: BSD-3-Clause
"""Approach-pose selection (alandr.task.approach) and the block search grid (alandr.task.search)."""
import math

import numpy as np
import pytest

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.planning.docking import footprint_collides, robot_rectangles
from alandr.robot import load_robot
from alandr.sim.world import load_world
from alandr.task.approach import ApproachParams, candidate_poses, choose_approach, reachable
from alandr.task.search import search_points

WORLD = load_world('worlds/scene1.yaml')


@pytest.fixture(scope='module')
def planner():
    return GraspPlanner(load_ur3(), load_robot())


def in_base(pose, xy):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = xy[0] - pose[0], xy[1] - pose[1]
    return c * dx + s * dy, -s * dx + c * dy


def test_candidates_put_the_target_beside_the_ur3_base():
    params = ApproachParams(lateral_m=(0.35,), forward_m=(0.0,), yaw_step_rad=math.pi / 6)
    poses = candidate_poses((1.0, -0.5), 0.10, params)
    assert len(poses) == 24
    for _, pose in poses:
        bx, by = in_base(pose, (1.0, -0.5))
        assert bx == pytest.approx(0.10, abs=1e-9)
        assert abs(by) == pytest.approx(0.35, abs=1e-9)


def test_pick_approach_is_graspable_exactly_and_near_the_robot(planner):
    block = (0.6, -0.2)
    best = choose_approach(planner, block, 'pick', robot_xy=(-2.7, -2.0))
    assert best.ok, best.reason
    assert planner.check_block(block, best.pose, exact=True).graspable      # the IK agrees with the analytic test
    bx, by = in_base(best.pose, block)
    assert bx == pytest.approx(0.10, abs=1e-6) and abs(by) == pytest.approx(0.35, abs=1e-6)
    # of the preferred candidates, the one nearest the robot
    nearest = min(math.hypot(p[0] + 2.7, p[1] + 2.0) for r, p in candidate_poses(block, 0.10) if r == 0)
    assert math.hypot(best.pose[0] + 2.7, best.pose[1] + 2.0) == pytest.approx(nearest, abs=1e-6)


def test_blocked_candidates_are_skipped(planner):
    block = (0.6, -0.2)
    first = choose_approach(planner, block, 'pick', robot_xy=(-2.7, -2.0))
    # everything west of the block is "occupied": the next choice stands east of it
    best = choose_approach(planner, block, 'pick', robot_xy=(-2.7, -2.0), is_free=lambda p: p[0] > 0.6)
    assert best.ok and best.pose[0] > 0.6 and best.pose != first.pose
    again = choose_approach(planner, block, 'pick', robot_xy=(-2.7, -2.0), exclude=[first.pose])
    assert again.ok and again.pose != first.pose


def test_place_approach_beside_the_table_edge(planner):
    table, drop = WORLD.table, (WORLD.dropoff.x, WORLD.dropoff.y)
    # the table and the east and south walls of scene1 on a 5 cm grid over x 1.0 .. 4.0, y -3.0 .. 0.0
    res, origin = 0.05, (1.0, -3.0)
    grid = np.zeros((60, 60), np.int8)
    xs = origin[0] + (np.arange(60) + 0.5) * res
    ys = origin[1] + (np.arange(60) + 0.5) * res
    X, Y = np.meshgrid(xs, ys)
    grid[(np.abs(X - table.x) <= table.size[0] / 2) & (np.abs(Y - table.y) <= table.size[1] / 2)] = 100
    grid[(X >= 3.95) | (Y <= -2.95)] = 100
    costmap = Costmap(grid, res, origin, CostmapParams(allow_unknown=True))
    rects = robot_rectangles()

    def free(pose):
        return not footprint_collides(costmap, pose, rects, margin=0.05)

    best = choose_approach(planner, drop, 'place', robot_xy=(0.3, 0.2), is_free=free, surface_z=table.top)
    assert best.ok, best.reason
    assert reachable(planner, drop, best.pose, 'place', table.top)
    assert free(best.pose)
    bx, by = in_base(best.pose, drop)
    assert abs(by) >= 0.29 and abs(bx - 0.10) <= 0.051                      # beside the arm, not ahead of it
    assert best.pose[1] > table.y + table.size[1] / 2                         # on the drop-off (north) side


def test_unreachable_when_everything_is_blocked(planner):
    best = choose_approach(planner, (0.6, -0.2), 'pick', is_free=lambda p: False)
    assert not best.ok and best.reason.startswith('unreachable') and best.candidates > 0
    with pytest.raises(ValueError, match='purpose'):
        choose_approach(planner, (0.6, -0.2), 'throw')


def test_place_too_high_is_unreachable(planner):
    best = choose_approach(planner, (0.0, 0.0), 'place', surface_z=1.5)
    assert not best.ok and 'no reachable base pose' in best.reason


def test_search_points_nearest_first():
    points = search_points((1.0, 2.0), 0.15, 1)
    assert len(points) == 9 and points[0] == (1.0, 2.0)
    d = [round(math.hypot(x - 1.0, y - 2.0), 9) for x, y in points]
    assert d == sorted(d) and max(d) == pytest.approx(0.15 * math.sqrt(2))
    with pytest.raises(ValueError):
        search_points((0, 0), 0.0, 1)
