# SPDX-License-Identifier: BSD-3-Clause
"""Reachability (alandr.arm.reach): the analytic tool-down test agrees with IK; grasp and camera poses."""
import doctest
import math

import numpy as np
import pytest

from alandr.arm import reach as reach_module
from alandr.arm.ik import IKSolver
from alandr.arm.reach import GraspPlanner, ToolDownReach, reachable_by_ik, tool_down_pose
from alandr.arm.ur3 import load_ur3
from alandr.robot import load_robot

UR3 = load_ur3()
REACH = ToolDownReach(UR3)
SOLVER = IKSolver(UR3)
PLANNER = GraspPlanner(UR3, load_robot())
BAND_M = 0.002      # the analytic test ignores the screw axes' ~0.1 mm offsets: no verdict this close to its edge


def test_docstring_examples():
    failures, tried = doctest.testmod(reach_module)
    assert tried > 0 and failures == 0


def test_tool_down_pose_points_the_cup_down():
    for yaw in np.linspace(-math.pi, math.pi, 9):
        T = tool_down_pose((0.3, 0.1, -0.1), yaw)
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
        np.testing.assert_allclose(T[:3, 0], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(T[:3, 1], [math.cos(yaw), math.sin(yaw), 0], atol=1e-12)


def test_analytic_reach_agrees_with_ik():
    """Random tool-down poses around the arm: reachable by the analytic test <=> the IK converges."""
    rng = np.random.default_rng(31)
    checked, disagreements = 0, []
    reachable_count = 0
    while checked < 150:
        p = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.35, 0.6)])
        yaw = rng.uniform(-math.pi, math.pi)
        margin = REACH.margin_m(p, yaw)
        if abs(margin) < BAND_M:
            continue
        checked += 1
        result = reachable_by_ik(SOLVER, p, yaw)
        reachable_count += margin > 0
        if result.success != (margin > 0):
            disagreements.append((p.round(3).tolist(), round(yaw, 3), round(margin, 4), result.reason))
        if result.success:
            assert np.allclose(UR3.fk(result.q)[:3, 0], [0, 0, -1], atol=0.01)
    assert not disagreements, disagreements
    assert 30 < reachable_count < 120, 'the sample should hold both answers'


def test_height_intervals_agree_with_ik():
    for x, y in ((0.3, 0.0), (0.0, -0.25), (-0.2, 0.3)):
        intervals = REACH.height_intervals(x, y)
        assert intervals, f'nothing reachable above ({x}, {y})'
        for low, high in intervals:
            for z, expected in ((low + 0.005, True), (high - 0.005, True), (high + 0.01, False)):
                yaw, margin = REACH.best_yaw((x, y, z))
                assert (margin > 0) == expected
                assert reachable_by_ik(SOLVER, (x, y, z), yaw).success == expected, (x, y, z)
    # the floor block's top face (0.05 m above the floor = -0.19 m in ur3_base_link) in front of the robot
    assert any(low < -0.19 < high for low, high in REACH.height_intervals(0.3, 0.0))
    assert REACH.height_intervals(0.0, 0.0) == []          # never straight down onto joint 1's axis


def test_block_checks_agree_with_ik_and_explain_refusals():
    base = (0.0, 0.0, 0.0)
    rng = np.random.default_rng(32)
    graspable = 0
    for _ in range(40):
        distance, bearing = rng.uniform(0.15, 0.55), rng.uniform(-math.pi, math.pi)
        top = np.array([distance * math.cos(bearing), distance * math.sin(bearing), -0.19])
        block = PLANNER.ur3_to_base(top)[:2]
        fast = PLANNER.check_block(block, base)
        exact = PLANNER.check_block(block, base, exact=True)
        margins = [REACH.margin_m(T[:3, 3], math.atan2(T[1, 1], T[0, 1]))
                   for T in (fast.grasp_pose, fast.approach_pose, fast.camera_tool_pose)]
        if min(abs(m) for m in margins) < BAND_M:
            continue
        assert fast.graspable == exact.graspable, (distance, bearing, fast.reasons, exact.reasons)
        graspable += exact.graspable
        np.testing.assert_allclose(fast.block_in_ur3, top, atol=1e-12)
        if not exact.graspable:
            assert exact.reasons
    assert graspable > 5
    far = PLANNER.check_block(PLANNER.ur3_to_base((0.7, 0.0, 0.0))[:2], base)
    assert not far.graspable and any('unreachable' in r for r in far.reasons)
    under = PLANNER.check_block((0.0, 0.0), base)
    assert not under.graspable and any('footprint' in r for r in under.reasons)


def test_report_region_in_front_of_the_robot_is_graspable():
    """The report's grasp region (0.2-0.375 m, +-130 deg): its front half is graspable here, its rear part lies
    under our robot's footprint (the UR3 stands 0.10 m ahead of the axle), which check_block reports."""
    base = (0.0, 0.0, 0.0)
    for distance in (0.2, 0.25, 0.3, 0.375):
        for bearing_deg in (-90, -45, 0, 45, 90):
            b = math.radians(bearing_deg)
            top = (distance * math.cos(b), distance * math.sin(b), -0.19)
            check = PLANNER.check_block(PLANNER.ur3_to_base(top)[:2], base, exact=True)
            assert check.in_report_region
            if distance >= 0.3 or bearing_deg == 0:
                assert check.graspable, (distance, bearing_deg, check.reasons)
    behind = PLANNER.check_block(PLANNER.ur3_to_base((0.2 * math.cos(2.2), 0.2 * math.sin(2.2), -0.19))[:2], base)
    assert behind.in_report_region and not behind.graspable


def test_camera_pose_over_block_sees_the_block_at_the_image_centre():
    rng = np.random.default_rng(33)
    for _ in range(20):
        distance, bearing = rng.uniform(0.25, 0.375), rng.uniform(-math.pi / 2, math.pi / 2)
        top = np.array([distance * math.cos(bearing), distance * math.sin(bearing), -0.19])
        T_tool, T_cam = PLANNER.camera_pose_over(top)
        result = SOLVER.solve(T_tool, UR3.home)
        assert result.success, result.reason
        T_cam_fk = UR3.camera_pose(result.q)
        np.testing.assert_allclose(T_cam_fk, T_cam, atol=2e-3)
        block_in_cam = np.linalg.inv(T_cam_fk) @ np.append(top, 1.0)
        assert np.hypot(block_in_cam[0], block_in_cam[1]) < 2e-3        # on the optical axis
        assert block_in_cam[2] == pytest.approx(0.2, abs=2e-3)          # 0.2 m in front of the lens
        tip = UR3.fk(result.q)[:3, 3]
        assert tip[2] - top[2] > 0.1                                    # the cup stays well above the block
        assert np.hypot(*tip[:2]) < np.hypot(*top[:2])                  # and nearer the base than the camera


def test_world_to_ur3_and_base_pose_search():
    # base at (1, 2) facing +y: a world point 0.4 m further along +y is 0.3 m ahead of the UR3 base
    p = PLANNER.world_to_ur3((1.0, 2.4, 0.05), (1.0, 2.0, math.pi / 2))
    np.testing.assert_allclose(p, [0.3, 0.0, -0.19], atol=1e-12)
    block = (1.0, 0.5)
    xs = np.arange(0.3, 1.71, 0.1)
    poses = PLANNER.graspable_base_poses(block, xs, np.arange(-0.2, 1.21, 0.1), np.radians([0, 90, 180, 270]))
    assert 10 < len(poses)
    for pose in poses[::max(1, len(poses) // 8)]:
        assert PLANNER.check_block(block, pose, exact=True).graspable, pose
