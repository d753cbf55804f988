# SPDX-License-Identifier: BSD-3-Clause
"""Synchronised joint trajectories: time-stamped set-points from the current configuration to a goal.

The path is the straight line q(s) = q0 + s (q1 - q0), s in [0, 1], so every joint starts and stops together and
the path stays inside the (convex) joint limit box. Joint i moves at dq_i = (q1_i - q0_i) ds, so the limits
|dq_i| <= v_i and |ddq_i| <= a_i become ds <= min_i v_i / |q1_i - q0_i| and dds <= min_i a_i / |q1_i - q0_i|.
On s either profile is used:
- ``trapezoid`` (minimum time for bounded velocity and acceleration): accelerate at A, cruise at V, decelerate;
  a triangle when the move is too short to reach V;
- ``quintic`` s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (zero velocity and acceleration at both ends), whose peaks
  ds = 15 / (8 T) and dds = 10 / (sqrt(3) T^2) set the shortest admissible duration T.
Set-points are sampled every ``dt_s`` and the last one is the goal exactly, at rest (the report sent such
sequences to V-REP's joint controllers; arm_node sends them as a trajectory_msgs/JointTrajectory).
``cartesian_line`` + ``time_parametrize`` give a straight-line tool motion instead (the descent onto a block).
"""
import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class JointTrajectory:
    """times_s (N,), positions (N, n) rad, velocities (N, n) rad/s, accelerations (N, n) rad/s^2."""

    times_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def duration_s(self):
        return float(self.times_s[-1])

    def __len__(self):
        return len(self.times_s)


def _profile_trapezoid(distance_limit_v, distance_limit_a):
    """(duration, s(t), ds(t), dds(t)) of a rest-to-rest trapezoid on s in [0, 1] with ds <= V, dds <= A."""
    V, A = distance_limit_v, distance_limit_a
    if V * V / A >= 1.0:                       # triangle: the peak speed sqrt(A) stays below V
        t_a = math.sqrt(1.0 / A)
        V = A * t_a
        t_c = 0.0
    else:
        t_a = V / A
        t_c = 1.0 / V - t_a
    T = 2 * t_a + t_c

    def evaluate(t):
        t = np.clip(t, 0.0, T)
        s = np.where(t < t_a, 0.5 * A * t * t,
                     np.where(t < t_a + t_c, 0.5 * A * t_a * t_a + V * (t - t_a),
                              1.0 - 0.5 * A * (T - t) ** 2))
        ds = np.where(t < t_a, A * t, np.where(t < t_a + t_c, V, A * (T - t)))
        dds = np.where(t < t_a, A, np.where(t < t_a + t_c, 0.0, -A))
        return s, ds, dds

    return T, evaluate


def _profile_quintic(distance_limit_v, distance_limit_a):
    T = max(15.0 / (8.0 * distance_limit_v), math.sqrt(10.0 / (math.sqrt(3.0) * distance_limit_a)))

    def evaluate(t):
        tau = np.clip(t, 0.0, T) / T
        s = tau ** 3 * (10 - 15 * tau + 6 * tau * tau)
        ds = 30 * tau ** 2 * (1 - tau) ** 2 / T
        dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T)
        return s, ds, dds

    return T, evaluate


def plan_joint_trajectory(q_start, q_goal, limits, dt_s=0.05, profile='trapezoid', speed_scale=1.0):
    """A synchronised rest-to-rest trajectory from q_start to q_goal within ``limits`` (a ur3.JointLimits).

    speed_scale in (0, 1] scales the velocity limits (and the acceleration limits by its square). Raises ValueError
    if either configuration is outside the joint limits or an argument is invalid.

    >>> from alandr.arm.ur3 import JointLimits
    >>> limits = JointLimits(velocity=(1.0,) * 6, acceleration=(2.0,) * 6)
    >>> traj = plan_joint_trajectory([0, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0], limits, dt_s=0.1)
    >>> round(traj.duration_s, 3), traj.positions[-1].tolist(), bool(np.all(np.abs(traj.velocities) <= 1.0))
    (1.5, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], True)
    """
    q0 = np.asarray(q_start, dtype=float)
    q1 = np.asarray(q_goal, dtype=float)
    v_max = np.asarray(limits.velocity, dtype=float) * speed_scale
    a_max = np.asarray(limits.acceleration, dtype=float) * speed_scale ** 2
    if q0.shape != v_max.shape or q1.shape != v_max.shape:
        raise ValueError(f'trajectory: start and goal need {v_max.size} joint values, got {q0.shape}, {q1.shape}')
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(q1))):
        raise ValueError('trajectory: start and goal must be finite')
    for name, q in (('start', q0), ('goal', q1)):
        if not limits.within(q, tol=1e-6):
            raise ValueError(f'trajectory: {name} {np.round(q, 4).tolist()} is outside the joint limits')
    if not (dt_s > 0 and 0 < speed_scale <= 1):
        raise ValueError(f'trajectory: need dt_s > 0 and 0 < speed_scale <= 1, got {dt_s}, {speed_scale}')
    delta = q1 - q0
    span = np.abs(delta)
    if span.max() < 1e-12:
        zero = np.zeros((1, q0.size))
        return JointTrajectory(np.zeros(1), q1[None].copy(), zero, zero.copy())
    moving = span > 1e-12
    V = float(np.min(v_max[moving] / span[moving]))
    A = float(np.min(a_max[moving] / span[moving]))
    if profile == 'trapezoid':
        T, evaluate = _profile_trapezoid(V, A)
    elif profile == 'quintic':
        T, evaluate = _profile_quintic(V, A)
    else:
        raise ValueError(f'trajectory: profile must be trapezoid or quintic, got {profile!r}')
    steps = max(1, int(math.ceil(T / dt_s - 1e-9)))
    times = np.minimum(np.arange(steps + 1) * dt_s, T)
    s, ds, dds = evaluate(times)
    s[-1], ds[-1], dds[-1] = 1.0, 0.0, 0.0
    positions = q0 + s[:, None] * delta
    positions[-1] = q1
    return JointTrajectory(times, positions, ds[:, None] * delta, dds[:, None] * delta)


def cartesian_line(solver, q_start, T_goal, step_m=0.005, max_joint_step_rad=0.2):
    """Joint waypoints that move the tool along the straight line from FK(q_start) to T_goal (the pick descent).

    The position is interpolated linearly and the orientation along the geodesic (MR Eq. 3.51 on log(R0^T R1)),
    one IK per ``step_m``, each seeded with the previous waypoint so the arm stays on its branch. Returns
    (waypoints (N, n), reason): waypoints is None and reason says why if a step has no IK solution or needs a
    joint jump over max_joint_step_rad (a singularity or a branch change on the way).
    """
    from alandr.arm.kinematics import exp_twist, log_rotation
    model = solver.model
    q = np.asarray(q_start, dtype=float)
    T0 = model.fk(q)
    T1 = np.asarray(T_goal, dtype=float)
    w = log_rotation(T0[:3, :3].T @ T1[:3, :3])
    distance = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    steps = max(1, int(math.ceil(max(distance / step_m, np.linalg.norm(w) / 0.05))))
    waypoints = [q]
    for k in range(1, steps + 1):
        s = k / steps
        T = np.eye(4)
        T[:3, :3] = T0[:3, :3] @ exp_twist(np.concatenate([w, np.zeros(3)]), s)[:3, :3]
        T[:3, 3] = T0[:3, 3] + s * (T1[:3, 3] - T0[:3, 3])
        result = solver.solve(T, waypoints[-1])
        if not result.success:
            return None, f'cartesian line: no IK at {s * 100:.0f} % of the way: {result.reason}'
        jump = float(np.max(np.abs(result.q - waypoints[-1])))
        if jump > max_joint_step_rad:
            return None, f'cartesian line: a joint jumps {jump:.2f} rad at {s * 100:.0f} % of the way'
        waypoints.append(result.q)
    return np.array(waypoints), 'ok'


def time_parametrize(waypoints, limits, dt_s=0.05, speed_scale=1.0):
    """A rest-to-rest trajectory through joint waypoints (N, n): a trapezoid on the joint-space arc length.

    The path speed is capped so that on every segment each joint stays within its velocity limit and the path
    acceleration within its acceleration limit (corners between nearly collinear segments, as on a Cartesian
    line, add little). Set-points are sampled every dt_s; the last one is the final waypoint, at rest.
    """
    P = np.asarray(waypoints, dtype=float)
    if P.ndim != 2 or len(P) < 1:
        raise ValueError(f'trajectory: waypoints must be an N x n array, got shape {P.shape}')
    for q in P:
        if not limits.within(q, tol=1e-6):
            raise ValueError(f'trajectory: waypoint {np.round(q, 4).tolist()} is outside the joint limits')
    seg = np.diff(P, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    keep = lengths > 1e-12
    if not keep.any():
        zero = np.zeros((1, P.shape[1]))
        return JointTrajectory(np.zeros(1), P[-1:].copy(), zero, zero.copy())
    P = np.vstack([P[:1], P[1:][keep]])
    seg, lengths = seg[keep], lengths[keep]
    u = np.abs(seg / lengths[:, None])
    v_max = np.asarray(limits.velocity) * speed_scale
    a_max = np.asarray(limits.acceleration) * speed_scale ** 2
    with np.errstate(divide='ignore'):
        V = float(np.min(np.where(u > 0, v_max / u, np.inf)))
        A = float(np.min(np.where(u > 0, a_max / u, np.inf)))
    total = float(lengths.sum())
    T, evaluate = _profile_trapezoid(V / total, A / total)
    steps = max(1, int(math.ceil(T / dt_s - 1e-9)))
    times = np.minimum(np.arange(steps + 1) * dt_s, T)
    s, ds, dds = evaluate(times)
    s[-1], ds[-1], dds[-1] = 1.0, 0.0, 0.0
    arc = np.concatenate([[0.0], np.cumsum(lengths)]) / total
    k = np.clip(np.searchsorted(arc, s, side='right') - 1, 0, len(seg) - 1)
    frac = (s - arc[k]) / (arc[k + 1] - arc[k])
    positions = P[k] + frac[:, None] * seg[k]
    positions[-1] = P[-1]
    direction = seg[k] / (lengths[k] / total)[:, None]
    return JointTrajectory(times, positions, ds[:, None] * direction, dds[:, None] * direction)
