# SPDX-License-Identifier: BSD-3-Clause
"""Docking: the final stretch is checked with the real footprint and may enter the inflated zone."""
import math

import numpy as np
import pytest

from alandr.planning import astar, docking, polyline
from alandr.planning.costmap import Costmap
from alandr.robot import load_robot

RES = 0.05


def room_with_table():
    """A 4 m x 3 m room with a 0.8 m x 0.6 m table centred at (3.0, 1.0)."""
    grid = np.zeros((60, 80), np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    grid[14:26, 52:68] = 100  # x 2.60 .. 3.40, y 0.70 .. 1.30
    return Costmap(grid, RES)


def test_footprint_and_arm_rectangles_come_from_the_robot_file():
    robot = load_robot()
    assert docking.robot_rectangles() == [tuple(robot.footprint), tuple(robot.arm_transit_envelope)]


def test_footprint_collision_depends_on_orientation():
    cm = room_with_table()
    rects = docking.robot_rectangles()
    # table face at x = 2.60; facing it the arm envelope reaches 0.25 m forward, sideways the footprint 0.19 m
    assert not docking.footprint_collides(cm, (2.30, 1.0, 0.0), rects, margin=0.0)
    assert docking.footprint_collides(cm, (2.40, 1.0, 0.0), rects, margin=0.0)
    assert not docking.footprint_collides(cm, (2.38, 1.0, math.pi / 2), rects, margin=0.0)
    assert docking.footprint_collides(cm, (2.38, 1.0, math.pi / 4), rects, margin=0.0)
    assert docking.footprint_collides(cm, (0.05, 1.0, 0.0), rects), 'the room wall'


@pytest.mark.parametrize('goal, final_yaw', [((2.33, 1.0), None), ((2.36, 1.0), -math.pi / 2),
                                             ((3.0, 0.43), math.pi)])
def test_docking_reaches_inside_the_inflated_zone_with_the_footprint_clear(goal, final_yaw):
    cm = room_with_table()
    assert cm.is_lethal_world(*goal), 'the goal is closer to the table than the circumscribed radius'
    with pytest.raises(astar.PlanningError):
        astar.plan(cm, (0.5, 0.5), goal)
    result = docking.plan_docking(cm, (0.5, 0.5), goal, final_yaw=final_yaw)
    assert np.allclose(result.path[-1], goal)
    assert np.hypot(*np.diff(result.path, axis=0).T).max() <= 0.25 + 1e-9
    rects = docking.robot_rectangles()
    stretch = result.path[result.approach_index:]
    poses = docking.stretch_poses(stretch, result.approach_heading, 0.01)
    if final_yaw is not None:
        poses += docking.turn_poses(goal[0], goal[1], result.approach_heading, final_yaw, 0.01)
    assert docking.first_collision(cm, poses, rects, margin=0.0) is None
    assert not cm.is_lethal_world(*result.predock)
    for x, y in polyline.resample(result.path[:result.approach_index + 1], 0.01):
        assert not cm.is_lethal_world(x, y), 'the A* part stays out of the inflated zone'
    table_gap = min(abs(goal[0] - 2.6), abs(goal[1] - 0.7))
    assert table_gap < load_robot().circumscribed_radius


def test_sideways_docking_arrives_in_the_final_yaw():
    cm = room_with_table()
    goal = (3.0, 0.44)  # beside the table's south edge (y = 0.70), facing east: the table on the robot's left
    result = docking.plan_docking(cm, (0.5, 0.5), goal, final_yaw=0.0)
    assert result.approach_heading == 0.0, 'the final yaw itself is the first candidate heading'
    assert 0.70 - goal[1] < load_robot().circumscribed_radius


def test_docking_into_the_table_is_refused():
    cm = room_with_table()
    with pytest.raises(astar.PlanningError) as err:
        docking.plan_docking(cm, (0.5, 0.5), (2.50, 1.0))
    assert err.value.reason == 'docking_blocked' and 'footprint' in str(err.value)


def test_docking_with_a_given_heading_that_cannot_turn_is_refused():
    cm = room_with_table()
    with pytest.raises(astar.PlanningError) as err:
        docking.plan_docking(cm, (0.5, 0.5), (2.33, 1.0), final_yaw=math.pi / 2, approach_heading=0.0)
    assert err.value.reason == 'docking_blocked'


def test_turn_poses_go_the_short_way():
    poses = docking.turn_poses(0.0, 0.0, 3.0, -3.0, 0.05)
    yaws = [p[2] for p in poses]
    assert yaws[0] == 3.0 and polyline.wrap_angle(yaws[-1] + 3.0) == pytest.approx(0.0, abs=1e-12)
    assert max(abs(b - a) for a, b in zip(yaws, yaws[1:])) <= 0.05 + 1e-12
    assert abs(yaws[-1] - yaws[0]) < 0.3
