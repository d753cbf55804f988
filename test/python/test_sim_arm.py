# SPDX-License-Identifier: BSD-3-Clause
"""The simulator's UR3 joint servos (alandr.sim.arm): tracking, velocity/acceleration limits, settling, commands."""
import math

import numpy as np
import pytest

from alandr.arm.trajectory import plan_joint_trajectory
from alandr.arm.ur3 import JOINT_NAMES, JointLimits
from alandr.sim.arm import ArmServos, ServoParams

DT = 0.01


def run(servos, t0, seconds):
    """Step the servos from t0 for `seconds`; returns (times, positions, velocities) of every step."""
    n = int(round(seconds / DT))
    T, Q, V = [], [], []
    for k in range(1, n + 1):
        t = t0 + k * DT
        servos.step(t, DT)
        T.append(t)
        Q.append(servos.positions.copy())
        V.append(servos.velocities.copy())
    return np.array(T), np.array(Q), np.array(V)


def test_follows_a_planned_trajectory_within_the_limits_and_settles_on_the_goal():
    limits = JointLimits()
    rng = np.random.default_rng(1)
    for _ in range(10):
        q0 = rng.uniform(-1.5, 1.5, 6)
        q1 = rng.uniform(-1.5, 1.5, 6)
        params = ServoParams(limits=limits)
        servos = ArmServos(params, initial=q0)
        traj = plan_joint_trajectory(q0, q1, limits, dt_s=0.05)
        servos.command(traj.times_s, traj.positions, start_time=0.0)
        T, Q, V = run(servos, 0.0, traj.duration_s + 1.0)
        assert np.all(np.abs(V) <= np.asarray(limits.velocity) * params.velocity_headroom + 1e-9)
        A = np.diff(np.vstack([np.zeros(6), V]), axis=0) / DT
        assert np.all(np.abs(A) <= np.asarray(limits.acceleration) * params.acceleration_headroom + 1e-6)
        # tracking error along the way (the set-points obey the same limits: the feed-forward does the work)
        during = T <= traj.duration_s
        targets = np.array([np.array([np.interp(t, traj.times_s, traj.positions[:, j]) for j in range(6)])
                            for t in T[during]])
        assert np.max(np.abs(Q[during] - targets)) < 0.005
        np.testing.assert_allclose(Q[-1], q1, atol=1e-4)
        assert not servos.moving()


def test_a_step_command_is_rate_limited():
    servos = ArmServos()
    p = servos.params
    servos.command([0.0], [[1.0, 0, 0, 0, 0, 0]], start_time=0.0)
    T, Q, V = run(servos, 0.0, 3.0)
    v_max, a_max = p.limits.velocity[0], p.limits.acceleration[0]                 # joint 1
    assert np.max(V[:, 0]) == pytest.approx(v_max * p.velocity_headroom, abs=1e-9)
    assert V[0, 0] == pytest.approx(a_max * p.acceleration_headroom * DT, abs=1e-9)
    assert Q[-1, 0] == pytest.approx(1.0, abs=1e-4)
    assert np.max(Q[:, 0]) < 1.0 + 0.01                              # brakes in time: < 10 mrad overshoot


def test_partial_commands_and_delayed_first_point():
    servos = ArmServos(initial=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    servos.command([2.0], [[-0.5]], start_time=1.0, joint_names=('elbow_joint',))
    assert servos.target(1.0)[2] == pytest.approx(0.3)              # starts from where the joint is
    assert servos.target(2.0)[2] == pytest.approx(-0.1)             # half way at half time
    run(servos, 0.0, 5.0)
    np.testing.assert_allclose(servos.positions, [0.1, 0.2, -0.5, 0.4, 0.5, 0.6], atol=1e-4)


def test_targets_are_clipped_to_the_joint_limits():
    servos = ArmServos()
    servos.command([0.0], [[0.0, 3.0, 0.0, 0.0, 0.0, 0.0]], start_time=0.0)
    run(servos, 0.0, 5.0)
    assert servos.positions[1] == pytest.approx(math.pi / 2 + 0.6, abs=1e-4)


@pytest.mark.parametrize('times, positions, names, message', [
    ([], [], JOINT_NAMES, 'times'),
    ([0.0, 1.0], [[0.0] * 6], JOINT_NAMES, 'times'),
    ([1.0, 0.5], [[0.0] * 6, [0.0] * 6], JOINT_NAMES, 'increasing'),
    ([0.0], [[math.nan] * 6], JOINT_NAMES, 'non-finite'),
    ([0.0], [[0.0]], ('tool_joint',), 'unknown joint'),
])
def test_bad_commands_are_refused_with_a_message(times, positions, names, message):
    servos = ArmServos()
    with pytest.raises(ValueError, match=message):
        servos.command(times, positions, start_time=0.0, joint_names=names)
    np.testing.assert_allclose(servos.target(1.0), np.zeros(6))
