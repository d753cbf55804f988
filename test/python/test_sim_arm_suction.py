# SPDX-License-Identifier: BSD-3-Clause
"""Suction cup (alandr.sim.suction) and its hook in the simulator: contact test, rigid hold, release and fall."""
import doctest
import math

import numpy as np
import pytest

import alandr.sim.suction as suction_module
from alandr.arm.reach import GraspPlanner, tool_down_pose
from alandr.robot import load_robot
from alandr.sim.simulator import SimParams, Simulator
from alandr.sim.suction import SuctionCup, top_face_contact
from alandr.sim.world import load_world

SIZE = 0.05


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def cup_at(p, yaw=0.0, tilt=0.0):
    T = tool_down_pose(p, yaw)
    T[:3, :3] = rot_x(tilt) @ T[:3, :3]
    return T


def test_doctests():
    assert doctest.testmod(suction_module).failed == 0


@pytest.mark.parametrize('tip, tilt, expected', [
    ((0.0, 0.0, 0.0505), 0.0, True),        # 0.5 mm above the face
    ((0.0, 0.0, 0.045), 0.0, True),         # pressed 5 mm in (the kinematic arm passes through)
    ((0.0, 0.0, 0.06), 0.0, False),         # 1 cm above: no seal
    ((0.0, 0.0, 0.02), 0.0, False),         # far inside the block
    ((0.019, 0.0, 0.05), 0.0, True),        # near the edge, still on the face
    ((0.022, 0.0, 0.05), 0.0, False),       # over the edge margin
    ((0.0, 0.0, 0.05), 0.3, True),          # tilted 17 deg
    ((0.0, 0.0, 0.05), 0.5, False),         # tilted 29 deg: the lip leaks
])
def test_contact_with_the_top_face(tip, tilt, expected):
    block = np.array([0.0, 0.0, SIZE / 2])
    assert top_face_contact(cup_at(tip, tilt=tilt), block, np.eye(3), SIZE)[0] is expected


def test_the_top_face_is_whichever_face_points_up():
    R = rot_z(0.4) @ rot_x(math.pi / 2)          # block turned on a side face: its y axis points up
    block = np.array([0.3, 0.1, SIZE / 2])
    touching, gap, _ = top_face_contact(cup_at(block + (0, 0, SIZE / 2 + 0.001)), block, R, SIZE)
    assert touching and gap == pytest.approx(0.001)


def test_the_cup_holds_the_block_rigidly_and_releases_it():
    cup = SuctionCup(SIZE)
    block, R = np.array([0.0, 0.0, SIZE / 2]), rot_z(0.3)
    T = cup_at((0.005, 0.0, 0.051), yaw=0.2)
    assert cup.update(0.0, T, block, R) == (None, None)      # not enabled: nothing happens
    cup.enable(True)
    action, T_block = cup.update(0.01, T, block, R)
    assert action == 'hold' and cup.held
    np.testing.assert_allclose(T_block[:3, 3], block, atol=1e-12)
    T2 = T.copy()
    T2[:3, :3] = rot_z(0.5) @ T[:3, :3]
    T2[:3, 3] += (0.1, 0.0, 0.2)
    _, T_block2 = cup.update(0.02, T2, block, R)
    # the block's pose in the cup frame is frozen
    np.testing.assert_allclose(np.linalg.inv(T2) @ T_block2, np.linalg.inv(T) @ T_block, atol=1e-12)
    cup.enable(False)
    action, (v, w) = cup.update(0.03, T2, T_block2[:3, 3], T_block2[:3, :3])
    assert action == 'release' and not cup.held
    assert v[2] == pytest.approx(0.2 / 0.01)                  # released with the velocity of the last step


@pytest.fixture(scope='module')
def sim():
    return Simulator(load_world('worlds/empty.yaml'), load_robot(), SimParams(seed=2, start_x=0.0, start_y=0.0,
                                                                              start_yaw=0.0))


def test_in_the_simulator_a_released_block_falls_and_settles(sim):
    planner = GraspPlanner(sim.ur3, sim.robot)
    block_base = np.array([0.42, 0.12])
    sim.set_block_pose(block_base[0], block_base[1], 0.2)
    top = planner.world_to_ur3((block_base[0], block_base[1], SIZE), (0.0, 0.0, 0.0))
    yaw = planner.grasp_yaw(top)
    q_grasp = planner.solver.solve(tool_down_pose(top - (0, 0, 0.001), yaw), sim.ur3.home).q
    q_high = planner.solver.solve(tool_down_pose(top + (0, 0, 0.1), yaw), q_grasp).q
    sim.servos.hold(q_high)
    sim.set_suction(True)
    for _ in range(10):
        sim.step()
    assert not sim.suction.held                               # 0.1 m above: no contact
    sim.command_arm([1.0], [q_grasp])
    for _ in range(150):
        sim.step()
    assert sim.suction.held
    sim.command_arm([1.0], [q_high])
    for _ in range(150):
        sim.step()
    pos, _ = sim.physics.block_pose()
    # lifted with the cup, which sealed on the face up to suction_range (3 mm) above it
    assert SIZE / 2 + 0.1 - 0.0035 <= pos[2] <= SIZE / 2 + 0.1 + 0.001
    sim.set_suction(False)
    for _ in range(100):
        sim.step()
    assert not sim.suction.held
    pos, R = sim.physics.block_pose()
    assert pos[2] == pytest.approx(SIZE / 2, abs=0.002)        # fell 0.1 m and rests on the floor
    np.testing.assert_allclose(pos[:2], block_base, atol=0.005)
    assert abs(R[2, 2]) > 0.999                               # upright
    v = sim.physics._block.getLinearVel()
    assert max(abs(c) for c in v) < 0.01


def test_teleporting_a_held_block_drops_it(sim):
    sim.set_block_pose(0.42, 0.12, 0.0)
    sim.suction.held = True
    sim.set_block_pose(1.0, 1.0, 0.0)
    assert not sim.suction.held and not sim.physics.block_held
