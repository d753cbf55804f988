# SPDX-License-Identifier: BSD-3-Clause
"""The report's PD law against hand-computed wheel speeds for each branch of the V_c rule (DESIGN.md (1)-(3)): the
law as the report has it, without the speed profile (``speed_profile`` false, REPORT below)."""
import math

import numpy as np
import pytest

from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams, twist_to_wheels, wheels_to_twist
from alandr.control.pd_follower import PdFollower
from alandr.robot import load_robot

R = 0.0975  # config/robot.yaml wheel_radius
TRACK = 0.331  # config/robot.yaml wheel_track
PATH = np.array([[1.0, 0.0], [2.0, 0.0]])
REPORT = FollowerParams(speed_profile=False)  # equation (3) as it is


def check(cmd, wl, wr):
    assert cmd.wheel_left == pytest.approx(wl, abs=1e-9)
    assert cmd.wheel_right == pytest.approx(wr, abs=1e-9)
    assert cmd.v == pytest.approx(R * (wl + wr) / 2, abs=1e-12)
    assert cmd.omega == pytest.approx(R * (wr - wl) / TRACK, abs=1e-12)


def test_robot_numbers_are_the_shared_ones():
    robot = load_robot()
    assert (robot.wheel_radius, robot.wheel_track) == (R, TRACK)


def test_branch_large_angle_error_stops_and_turns():
    pd = PdFollower(PATH, params=REPORT)
    cmd = pd.compute((0.0, 0.0, -0.6), 0.0)  # theta_e = +0.6 rad > pi/6; first sample: rate 0
    check(cmd, (0.0 - 0.25 * 0.6) / R, (0.0 + 0.25 * 0.6) / R)  # -1.538462, +1.538462
    assert cmd.v == 0.0 and cmd.omega > 0, 'a waypoint to the left turns the robot left'


def test_branch_large_angle_rate_stops():
    pd = PdFollower(PATH, params=FollowerParams(speed_profile=False, derivative_filter_s=0.0))  # raw finite difference
    pd.compute((0.0, 0.0, 0.0), 0.0)  # theta_e = 0
    cmd = pd.compute((0.0, 0.0, -0.02), 0.1)  # theta_e = 0.02, rate = 0.2 rad/s > 0.1
    check(cmd, (0.0 - 0.25 * 0.02 - 0.5 * 0.2) / R, (0.0 + 0.25 * 0.02 + 0.5 * 0.2) / R)  # -1.076923, +1.076923


def test_rate_filter_is_a_first_order_low_pass():
    pd = PdFollower(PATH, params=REPORT)  # derivative_filter_s = 0.15: alpha = 0.15 / (0.15 + 0.1) = 0.6
    pd.compute((0.0, 0.0, 0.0), 0.0)
    cmd = pd.compute((0.0, 0.0, -0.02), 0.1)  # filtered rate 0.4 * 0.2 = 0.08 < 0.1: V_c = 0.3 (d = 1 m)
    assert pd.theta_rate == pytest.approx(0.08)
    check(cmd, (0.3 - 0.25 * 0.02 - 0.5 * 0.08) / R, (0.3 + 0.25 * 0.02 + 0.5 * 0.08) / R)


def test_branch_near_waypoint_slow():
    pd = PdFollower(PATH, params=REPORT)
    cmd = pd.compute((0.85, 0.0, 0.1), 0.0)  # d = 0.15 < 0.2, theta_e = -0.1
    check(cmd, (0.1 + 0.25 * 0.1) / R, (0.1 - 0.25 * 0.1) / R)  # 1.282051, 0.769231


def test_branch_far_fast():
    pd = PdFollower(PATH, params=REPORT)
    cmd = pd.compute((0.0, 0.0, 0.1), 0.0)  # d = 1, theta_e = -0.1
    check(cmd, (0.3 + 0.25 * 0.1) / R, (0.3 - 0.25 * 0.1) / R)  # 3.333333, 2.820513
    assert cmd.state == 'follow' and cmd.target_index == 0


def test_boundaries_of_the_rule():
    pd = PdFollower(PATH, params=REPORT)
    assert pd.speed(math.pi / 6, 0.0, 1.0) == 0.3 and pd.speed(math.pi / 6 + 1e-6, 0.0, 1.0) == 0.0
    assert pd.speed(0.0, 0.1, 1.0) == 0.3 and pd.speed(0.0, -0.1 - 1e-6, 1.0) == 0.0
    assert pd.speed(0.0, 0.0, 0.2) == 0.3 and pd.speed(0.0, 0.0, 0.2 - 1e-6) == 0.1


def test_switches_waypoint_within_five_centimetres_and_resets_the_rate():
    pd = PdFollower(PATH, params=REPORT)
    assert pd.compute((0.951, 0.0, 0.0), 0.0).target_index == 1
    pd = PdFollower(PATH, params=REPORT)
    assert pd.compute((0.949, 0.0, 0.0), 0.0).target_index == 0
    pd = PdFollower(np.array([[1.0, 0.0], [1.0, 1.0]]), params=REPORT)
    pd.compute((0.8, 0.0, 0.0), 0.0)
    cmd = pd.compute((0.96, 0.0, 0.0), 0.1)  # switch: theta_e jumps to about +1.33 rad
    assert cmd.target_index == 1 and pd.theta_rate == 0.0
    theta = math.atan2(1.0, 0.04)
    check(cmd, -0.25 * theta / R, 0.25 * theta / R)


def test_last_waypoint_finishes_then_turns_to_the_final_yaw():
    pd = PdFollower(PATH, final_yaw=1.0, params=REPORT)
    assert pd.compute((1.0, 0.0, 0.0), 0.0).target_index == 1
    cmd = pd.compute((1.94, 0.0, 0.0), 0.05)
    assert cmd.target_index == 1 and cmd.state == 'follow'
    cmd = pd.compute((1.99, 0.0, 0.0), 0.1)
    assert cmd.state == 'turn' and cmd.v == pytest.approx(0.0) and cmd.omega == pytest.approx(REPORT.max_turn_rate)
    cmd = pd.compute((1.99, 0.0, 0.9), 0.2)
    assert cmd.omega == pytest.approx(REPORT.turn_gain * 0.1), 'turn_gain rad/s per rad of yaw error'
    cmd = pd.compute((1.99, 0.0, 0.96), 0.25)
    assert cmd.omega == pytest.approx(REPORT.min_turn_rate), 'the minimum turn rate closes a small error'
    cmd = pd.compute((1.99, 0.0, 0.99), 0.3)
    assert cmd.state == 'done' and cmd.v == 0.0 and cmd.omega == 0.0 and pd.done
    assert PdFollower(PATH, params=REPORT).compute((1.99, 0.0, 2.0), 0.0).state == 'follow', 'waypoint 0 comes first'
    no_yaw = PdFollower(PATH, params=REPORT)
    no_yaw.compute((1.0, 0.0, 0.0), 0.0)
    assert no_yaw.compute((1.99, 0.0, 0.0), 0.1).state == 'done'


def test_wheel_speed_limit_keeps_the_curvature():
    pd = PdFollower(np.array([[0.0, 1.0]]), params=FollowerParams(speed_profile=False, kp=2.0))
    cmd = pd.compute((0.0, 0.0, -math.pi / 2 + 0.01), 0.0)  # turn = 2 * pi/2 / r = 32 rad/s: saturated at 8
    assert max(abs(cmd.wheel_left), abs(cmd.wheel_right)) == pytest.approx(load_robot().max_wheel_speed)


def test_twist_and_wheels_are_inverse():
    for v, w in ((0.3, 0.0), (0.0, 1.0), (0.1, -0.7)):
        assert wheels_to_twist(*twist_to_wheels(v, w, R, TRACK), R, TRACK) == pytest.approx((v, w))


def test_parameters_are_validated():
    with pytest.raises(ValueError, match='controller'):
        make_controller(PATH, params=FollowerParams(speed_profile=False, controller='mpc'))
    with pytest.raises(ValueError, match='kp'):
        PdFollower(PATH, params=FollowerParams(speed_profile=False, kp=-1.0))
    with pytest.raises(ValueError, match='path'):
        PdFollower(np.zeros((0, 2)), params=REPORT)


def test_rate_with_odometry_differentiates_only_the_robots_motion():
    pd = PdFollower(PATH, params=FollowerParams(speed_profile=False, derivative_filter_s=0.0))
    pd.compute((0.0, 0.0, 0.0), 0.0, odom_pose=(5.0, 5.0, 1.0))
    # the robot turned by 0.02 rad (odometry), and the localisation also jumped by 3 cm sideways and 0.01 rad
    cmd = pd.compute((0.0, 0.03, -0.03), 0.1, odom_pose=(5.0, 5.0, 0.98))
    # previous pose seen through the current localisation: (0, 0.03, -0.01); theta_e there atan2(-0.03, 1) + 0.01
    prev = math.atan2(-0.03, 1.0) + 0.01
    now = math.atan2(-0.03, 1.0) + 0.03
    assert pd.theta_rate == pytest.approx((now - prev) / 0.1)  # 0.2 rad/s: the 0.02 rad turn only
    check(cmd, (0.0 - 0.25 * now - 0.5 * 0.2) / R, (0.0 + 0.25 * now + 0.5 * 0.2) / R)  # 0.2 > 0.1: V_c = 0


def test_a_localisation_jump_does_not_kick_the_rate_with_odometry():
    jump = [(0.0, 0.0, 0.0), (0.015, 0.03, 0.0)]  # 3 cm sideways in 50 ms while driving straight at 0.3 m/s
    odom = [(0.0, 0.0, 0.0), (0.015, 0.0, 0.0)]
    with_odom = PdFollower(PATH, params=REPORT)
    raw = PdFollower(PATH, params=REPORT)
    for t, pose, o in zip((0.0, 0.05), jump, odom):
        with_odom.compute(pose, t, odom_pose=o)
        raw.compute(pose, t)
    assert abs(with_odom.theta_rate) < 0.01
    assert abs(raw.theta_rate) > 0.1, 'the finite difference of the localised pose sees the jump'


def test_a_new_path_skips_the_waypoints_just_behind_the_robot():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])  # a replan: waypoint 0 is where the robot stood
    cmd = PdFollower(path, params=REPORT).compute((0.09, 0.03, 0.0), 0.0)
    assert cmd.target_index == 1 and cmd.v == pytest.approx(0.3, abs=0.01), 'on to waypoint 1, not back'
    assert PdFollower(path, params=REPORT).compute((-0.09, 0.0, 0.0), 0.0).target_index == 0, 'not passed yet'
    assert PdFollower(path, params=REPORT).compute((0.5, 0.0, 0.0), 0.0).target_index == 0, 'farther than slow_radius_m'
    pd = PdFollower(path, params=REPORT)
    pd.compute((-0.3, 0.0, 0.0), 0.0)
    assert pd.compute((0.09, 0.0, 0.0), 0.1).target_index == 0, 'only at the first sample: later the report rule'
