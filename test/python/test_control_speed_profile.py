# SPDX-License-Identifier: BSD-3-Clause
"""The speed profile (alandr.control.speed_profile) and both controllers driving with it on a kinematic unicycle:
top speed on straight free stretches, braking before the goal and the turns in place, slower through bends, and
never above the clearance limit."""
import math

import numpy as np
import pytest

from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams
from alandr.control.speed_profile import SpeedProfile, turn_angles
from alandr.planning import polyline

DT = 0.05
CONTROLLERS = ('pd', 'pursuit')
P = FollowerParams()
A, V_MIN, FAST = P.profile_accel_mps2, P.clearance_v_min, P.clearance_fast_m      # 0.4 m/s^2, 0.15 m/s, 0.25 m
ARGS = dict(v_top=0.3, accel_mps2=A, stop_angle=0.5, clearance_v_min=V_MIN, clearance_fast_m=FAST, v_floor=0.05)


def clearance_limit(c):
    return V_MIN + np.clip(c / FAST, 0.0, 1.0) * (0.3 - V_MIN)


def test_a_straight_free_path_is_driven_at_the_top_speed_and_braked_to_its_end():
    path = polyline.resample([(0.0, 0.0), (4.0, 0.0)], 0.25)
    profile = SpeedProfile(path, **ARGS)
    for s in np.linspace(0.0, 4.0, 401):
        v = profile.speed_at(s)
        brake = math.sqrt(2.0 * A * (4.0 - s))
        assert v <= max(0.05, min(0.3, brake)) + 1e-9
        assert v >= min(0.3, max(0.05, brake)) - 1e-9, f'slower than needed at s = {s:.2f}'
    assert profile.speed_at(2.0) == pytest.approx(0.3)
    assert profile.speed_at(4.0) == pytest.approx(0.05), 'the floor: the robot still arrives'


def test_the_clearance_limits_the_speed_on_every_segment():
    rng = np.random.default_rng(3)
    path = polyline.resample([(0.0, 0.0), (6.0, 0.0)], 0.25)
    for _ in range(20):
        clearance = rng.uniform(-0.1, 0.4, len(path))
        profile = SpeedProfile(path, clearance, **ARGS)
        limit = np.minimum(clearance_limit(clearance[:-1]), clearance_limit(clearance[1:]))
        for i in range(len(path) - 1):
            for s in np.linspace(profile.cumulative[i], profile.cumulative[i + 1], 5)[1:-1]:
                assert profile.speed_at(s) <= max(0.05, limit[i]) + 1e-9
    tight = SpeedProfile(path, np.zeros(len(path)), **ARGS)
    assert tight.speed_at(3.0) == pytest.approx(V_MIN), 'no clearance beyond the robot radius: clearance_v_min'
    free = SpeedProfile(path, np.full(len(path), FAST), **ARGS)
    assert free.speed_at(3.0) == pytest.approx(0.3), 'clearance_fast_m and more: the top speed'
    assert SpeedProfile(path, np.full(len(path), np.inf), **ARGS).speed_at(3.0) == pytest.approx(0.3)


def test_a_turn_in_place_is_a_stop_and_a_bend_is_taken_slower_the_sharper_it_is():
    corner = np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)])   # a right angle: turned in place
    profile = SpeedProfile(corner, **ARGS)
    assert turn_angles(corner)[1] == pytest.approx(math.pi / 2)
    assert profile.speed_at(2.0) == pytest.approx(0.05)
    assert profile.speed_at(1.9) == pytest.approx(math.sqrt(2 * A * 0.1))
    assert profile.speed_at(1.0) == pytest.approx(0.3)
    speeds = []
    for bend in (0.1, 0.25, 0.4):
        path = np.array([(0.0, 0.0), (2.0, 0.0), (2.0 + 2.0 * math.cos(bend), 2.0 * math.sin(bend))])
        speeds.append(SpeedProfile(path, **ARGS).vertex_speed[1])
    assert speeds == pytest.approx([0.3 * (1 - b / 0.5) for b in (0.1, 0.25, 0.4)])


def test_a_clearance_of_the_wrong_length_is_refused_naming_it():
    path = np.array([(0.0, 0.0), (1.0, 0.0)])
    with pytest.raises(ValueError, match='clearance'):
        SpeedProfile(path, [0.1, 0.2, 0.3], **ARGS)
    with pytest.raises(ValueError, match='clearance'):
        make_controller(path, clearance=[0.1])
    with pytest.raises(ValueError, match='clearance'):
        make_controller(path, clearance=[0.1, float('nan')])


def drive(ctl, pose=(0.0, 0.0, 0.0), seconds=40.0):
    """Kinematic unicycle under the controller; the commands and poses until it is done."""
    t, out = 0.0, []
    x, y, yaw = pose
    while t < seconds:
        cmd = ctl.compute((x, y, yaw), t)
        out.append((cmd, (x, y, yaw)))
        if cmd.state == 'done':
            break
        x, y, yaw = x + cmd.v * math.cos(yaw) * DT, y + cmd.v * math.sin(yaw) * DT, yaw + cmd.omega * DT
        t += DT
    return out


@pytest.mark.parametrize('name', CONTROLLERS)
def test_on_a_straight_planned_path_both_controllers_keep_the_top_speed(name):
    """The planner's paths have waypoints every 0.25 m: equation (3) alone drives them at v_slow."""
    path = polyline.resample([(0.0, 0.0), (4.0, 0.0)], 0.25)
    run = drive(make_controller(path, params=FollowerParams(controller=name)))
    assert run[-1][0].state == 'done'
    middle = [cmd.v for cmd, (x, _, _) in run if 0.5 <= x <= 3.0]
    assert min(middle) >= 0.29, f'{name}: slowed to {min(middle):.3f} m/s on a straight free stretch'
    for cmd, (x, _, _) in run:
        assert cmd.v <= max(0.05, math.sqrt(2 * A * max(0.0, 4.0 - x))) + 0.02, f'{name}: late braking at x = {x}'
    assert max(abs(y) for _, (_, y, _) in run) < 0.01
    if name == 'pd':
        report = drive(make_controller(path, params=FollowerParams(speed_profile=False)))
        middle = [cmd.v for cmd, (x, _, _) in report if 0.5 <= x <= 3.0]
        assert np.median(middle) == pytest.approx(0.1), "the report's law: v_slow near every waypoint"


@pytest.mark.parametrize('name', CONTROLLERS)
def test_in_a_tight_passage_the_speed_stays_within_the_clearance_limit(name):
    path = polyline.resample([(0.0, 0.0), (4.0, 0.0)], 0.25)
    clearance = np.where((path[:, 0] > 1.4) & (path[:, 0] < 2.6), 0.05, 1.0)    # 0.05 m from 1.5 to 2.5 m
    run = drive(make_controller(path, params=FollowerParams(controller=name), clearance=clearance))
    assert run[-1][0].state == 'done'
    inside = [cmd.v for cmd, (x, _, _) in run if 1.5 <= x <= 2.5]
    assert max(inside) <= clearance_limit(0.05) + 1e-6, f'{name}: {max(inside):.3f} m/s in the passage'
    assert max(cmd.v for cmd, (x, _, _) in run if 0.6 <= x <= 0.9) >= 0.29, f'{name}: fast before it'


@pytest.mark.parametrize('name', CONTROLLERS)
def test_a_right_angle_corner_is_braked_for_and_turned_at_in_place(name):
    path = np.vstack([polyline.resample([(0.0, 0.0), (2.0, 0.0)], 0.25)[:-1],
                      polyline.resample([(2.0, 0.0), (2.0, 2.0)], 0.25)])
    run = drive(make_controller(path, params=FollowerParams(controller=name)))
    assert run[-1][0].state == 'done'
    near = [cmd.v for cmd, (x, y, yaw) in run if 1.9 <= x and abs(yaw) < 0.3]      # before the turn
    assert max(near) <= math.sqrt(2 * A * 0.1) + 0.03, f'{name}: {max(near):.3f} m/s 0.1 m before the corner'
    assert any(cmd.v == 0.0 and abs(cmd.omega) > 0.5 for cmd, _ in run), f'{name}: no turn in place'
    assert max(abs(x - 2.0) for _, (x, y, _) in run if y > 0.3) < 0.05, f'{name}: off the second leg'
