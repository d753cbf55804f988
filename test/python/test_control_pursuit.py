# SPDX-License-Identifier: BSD-3-Clause
"""Both controllers on a kinematic unicycle: convergence; the pursuit law without overshoot at corners."""
import math

import numpy as np
import pytest

from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams
from alandr.planning import polyline

CORNER = (2.0, 0.0)
L_PATH = polyline.resample([(0.0, 0.0), CORNER, (2.0, 2.0)], 0.25)


def simulate(controller, pose, dt=0.05, t_max=200.0):
    """Integrate x' = v cos(yaw), y' = v sin(yaw), yaw' = omega with the commands; returns the poses and commands."""
    x, y, yaw = pose
    poses, commands = [], []
    t = 0.0
    while t < t_max:
        cmd = controller.compute((x, y, yaw), t)
        commands.append(cmd)
        if cmd.state == 'done':
            break
        x += cmd.v * math.cos(yaw) * dt
        y += cmd.v * math.sin(yaw) * dt
        yaw += cmd.omega * dt
        poses.append((x, y, yaw))
        t += dt
    return np.array(poses), commands


@pytest.mark.parametrize('name', ['pd', 'pursuit'])
@pytest.mark.parametrize('start_yaw', [0.0, 1.2, -2.5])
def test_both_controllers_reach_the_goal_and_final_yaw(name, start_yaw):
    ctl = make_controller(L_PATH, final_yaw=-1.0, params=FollowerParams(controller=name))
    poses, cmds = simulate(ctl, (0.0, 0.0, start_yaw))
    assert cmds[-1].state == 'done', f'{name} did not finish'
    x, y, yaw = poses[-1]
    tol = FollowerParams().waypoint_tolerance_m if name == 'pd' else FollowerParams().goal_tolerance_m
    assert math.hypot(x - 2.0, y - 2.0) <= tol + 1e-3
    assert abs(polyline.wrap_angle(yaw + 1.0)) <= FollowerParams().yaw_tolerance_rad + 1e-3
    cte = [polyline.distance_to_polyline(L_PATH, p[:2]) for p in poses]
    assert max(cte) < 0.05, f'{name}: max cross-track error {max(cte):.3f} m'


def test_pursuit_has_no_overshoot_at_the_corner_and_little_cross_track_error():
    ctl = make_controller(L_PATH, params=FollowerParams(controller='pursuit'))
    poses, cmds = simulate(ctl, (0.0, 0.0, 0.0))
    overshoot = poses[:, 0].max() - CORNER[0]
    assert overshoot <= 0.01, f'overshoot past the corner {overshoot:.3f} m'
    cte = np.array([polyline.distance_to_polyline(L_PATH, p[:2]) for p in poses])
    assert cte.max() <= 0.02, f'max cross-track error {cte.max():.3f} m'
    turning = [c for c in cmds if c.state == 'follow' and abs(c.v) < 1e-9 and abs(c.omega) > 0.1]
    assert turning, 'the corner is taken by turning in place'


def test_pursuit_converges_onto_a_straight_path_from_an_offset_without_crossing_it():
    path = polyline.resample([(0.0, 0.0), (4.0, 0.0)], 0.25)
    ctl = make_controller(path, params=FollowerParams(controller='pursuit'))
    poses, cmds = simulate(ctl, (0.0, 0.15, 0.0))
    assert cmds[-1].state == 'done'
    ys = poses[:, 1]
    assert ys.min() > -0.01, f'crossed the path by {-ys.min():.3f} m (overshoot)'
    assert abs(ys[-1]) < 0.03
    assert abs(ys[len(ys) // 2]) < 0.02


def test_feedback_values_decrease_along_the_path():
    ctl = make_controller(L_PATH, params=FollowerParams(controller='pursuit'))
    _, cmds = simulate(ctl, (0.0, 0.0, 0.0))
    remaining = [c.distance_remaining for c in cmds]
    assert remaining[0] == pytest.approx(4.0, abs=0.01)
    assert remaining[-1] == 0.0
    assert all(b <= a + 0.02 for a, b in zip(remaining, remaining[1:]))
    assert max(c.cross_track_error for c in cmds) < 0.03
    assert cmds[0].straight_ahead_m == pytest.approx(2.0, abs=0.01)


def test_single_point_path():
    ctl = make_controller(np.array([[1.0, 0.0]]), params=FollowerParams(controller='pursuit'))
    poses, cmds = simulate(ctl, (0.0, 0.0, 0.5))
    assert cmds[-1].state == 'done' and math.hypot(poses[-1][0] - 1.0, poses[-1][1]) < 0.03


def test_pd_with_odometry_converges_despite_localisation_jumps():
    """The localised pose jumps by up to 2 cm / 0.02 rad every 0.1 s (like SLAM corrections); odometry is exact."""
    rng = np.random.default_rng(3)
    ctl = make_controller(L_PATH, final_yaw=0.5, params=FollowerParams(controller='pd'))
    x = y = yaw = 0.0
    offset = np.zeros(3)
    dt, t, k = 0.05, 0.0, 0
    while t < 200.0 and not ctl.done:
        if k % 2 == 0:
            offset = rng.uniform([-0.02, -0.02, -0.02], [0.02, 0.02, 0.02])
        cmd = ctl.compute((x + offset[0], y + offset[1], yaw + offset[2]), t, odom_pose=(x, y, yaw))
        x, y = x + cmd.v * math.cos(yaw) * dt, y + cmd.v * math.sin(yaw) * dt
        yaw, t, k = yaw + cmd.omega * dt, t + dt, k + 1
    assert ctl.done, 'PD did not finish'
    assert math.hypot(x - 2.0, y - 2.0) < 0.08
