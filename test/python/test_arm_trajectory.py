# SPDX-License-Identifier: BSD-3-Clause
"""Joint trajectories (alandr.arm.trajectory): limits respected, synchronised, end at the goal."""
import doctest

import numpy as np
import pytest

from alandr.arm import trajectory as trajectory_module
from alandr.arm.trajectory import plan_joint_trajectory
from alandr.arm.ur3 import JointLimits, load_ur3

UR3 = load_ur3()
LIMITS = UR3.limits


def test_docstring_examples():
    failures, tried = doctest.testmod(trajectory_module)
    assert tried > 0 and failures == 0


@pytest.mark.parametrize('profile', ['trapezoid', 'quintic'])
def test_random_moves_respect_limits_and_end_at_goal(profile):
    rng = np.random.default_rng(7)
    lower, upper = np.array(LIMITS.lower), np.array(LIMITS.upper)
    v_max, a_max = np.array(LIMITS.velocity), np.array(LIMITS.acceleration)
    for trial in range(100):
        q0, q1 = rng.uniform(lower, upper), rng.uniform(lower, upper)
        if trial % 10 == 0:
            q1 = q0 + rng.normal(0, 0.01, 6)            # tiny moves: triangular profiles
            q1 = np.clip(q1, lower, upper)
        dt = 0.02
        traj = plan_joint_trajectory(q0, q1, LIMITS, dt_s=dt, profile=profile)
        np.testing.assert_allclose(traj.positions[0], q0, atol=1e-12)
        np.testing.assert_array_equal(traj.positions[-1], q1)
        assert np.all(traj.velocities[-1] == 0) and np.all(traj.velocities[0] == 0)
        assert np.all(np.diff(traj.times_s) > 0) and np.all(np.diff(traj.times_s) <= dt + 1e-12)
        assert np.all(np.abs(traj.velocities) <= v_max * (1 + 1e-9)), 'velocity limit exceeded'
        assert np.all(np.abs(traj.accelerations) <= a_max * (1 + 1e-9)), 'acceleration limit exceeded'
        # the sampled set-points themselves: finite-difference speeds within the limits
        fd_v = np.diff(traj.positions, axis=0) / np.diff(traj.times_s)[:, None]
        assert np.all(np.abs(fd_v) <= v_max * (1 + 1e-6)), f'sampled speed {np.abs(fd_v).max(axis=0)}'
        # synchronised straight line in joint space: every set-point lies on the segment q0 -> q1
        delta = q1 - q0
        s = (traj.positions - q0) @ delta / (delta @ delta)
        np.testing.assert_allclose(traj.positions, q0 + s[:, None] * delta, atol=1e-9)
        assert np.all(np.diff(s) >= -1e-12) and s[-1] == pytest.approx(1.0)
        assert all(LIMITS.within(q, tol=1e-9) for q in traj.positions)


def test_trapezoid_is_time_optimal_for_the_limiting_joint():
    limits = JointLimits(velocity=(1.0,) * 3 + (2.0,) * 3, acceleration=(2.0,) * 3 + (4.0,) * 3)
    # joint 1 moves 2 rad at <= 1 rad/s, <= 2 rad/s^2: 0.5 s ramps, 1.5 s cruise -> 2.5 s
    traj = plan_joint_trajectory(np.zeros(6), [2.0, 0.5, 0, 0, 0, 0], limits, dt_s=0.01)
    assert traj.duration_s == pytest.approx(2.5)
    assert np.abs(traj.velocities[:, 0]).max() == pytest.approx(1.0)
    quintic = plan_joint_trajectory(np.zeros(6), [2.0, 0.5, 0, 0, 0, 0], limits, dt_s=0.01, profile='quintic')
    assert quintic.duration_s > traj.duration_s
    slow = plan_joint_trajectory(np.zeros(6), [2.0, 0.5, 0, 0, 0, 0], limits, dt_s=0.01, speed_scale=0.5)
    assert slow.duration_s == pytest.approx(5.0)


def test_no_motion_and_bad_input():
    traj = plan_joint_trajectory(UR3.release, UR3.release, LIMITS)
    assert len(traj) == 1 and traj.duration_s == 0.0
    with pytest.raises(ValueError, match='outside the joint limits'):
        plan_joint_trajectory(np.zeros(6), [0, 3.0, 0, 0, 0, 0], LIMITS)
    with pytest.raises(ValueError, match='profile'):
        plan_joint_trajectory(np.zeros(6), np.ones(6) * 0.1, LIMITS, profile='cubic')
    with pytest.raises(ValueError, match='joint values'):
        plan_joint_trajectory(np.zeros(5), np.zeros(6), LIMITS)


def test_cartesian_descent_stays_on_the_line_within_limits():
    from alandr.arm.ik import IKSolver
    from alandr.arm.reach import tool_down_pose
    from alandr.arm.trajectory import cartesian_line, time_parametrize
    solver = IKSolver(UR3)
    start = solver.solve(tool_down_pose((0.3, 0.05, -0.09), 1.7), UR3.home)
    assert start.success
    goal = tool_down_pose((0.3, 0.05, -0.19), 1.7)
    waypoints, reason = cartesian_line(solver, start.q, goal)
    assert waypoints is not None, reason
    assert len(waypoints) >= 20
    traj = time_parametrize(waypoints, LIMITS, dt_s=0.02)
    np.testing.assert_array_equal(traj.positions[-1], waypoints[-1])
    assert np.all(np.abs(traj.velocities) <= np.array(LIMITS.velocity) * (1 + 1e-9))
    for q in traj.positions:                       # every set-point keeps the tool on the vertical line
        T = UR3.fk(q)
        assert np.hypot(T[0, 3] - 0.3, T[1, 3] - 0.05) < 1e-3
        assert -0.19 - 1e-3 <= T[2, 3] <= -0.09 + 1e-3
    assert np.linalg.norm(UR3.fk(traj.positions[-1])[:3, 3] - goal[:3, 3]) < 1e-3
    unreachable, reason = cartesian_line(solver, start.q, tool_down_pose((0.0, 0.0, -0.19), 1.7))
    assert unreachable is None and reason.startswith('cartesian line:')
