# SPDX-License-Identifier: BSD-3-Clause
"""UR3 joint position servos with velocity and acceleration limits (V-REP's joint PID in position mode).

The arm is kinematic in the simulation (its links are not ODE bodies: they touch nothing; the held block follows
the cup, see suction.py). Each of the six joints follows the set-point of the current trajectory:

    target(t)  = linear interpolation of the trajectory's set-points at t - start (held at the last one)
    e          = target(t - dt) - q,  v_ff = (target(t) - target(t - dt)) / dt
    v_cmd      = v_ff + sign(e) min(kp |e|, sqrt(2 a_max |e|))   (v_ff = the set-points' slope: tight
                 tracking; the square root brakes in time, so a step command does not overshoot)
    v          = v_cmd clipped to +-v_max and to +-a_max * dt from the last v
    q         += v * dt, clipped to the joint limits

A trajectory is (times_s (N,), positions (N, 6)) relative to its start time; a first set-point later than 0 is
reached from where the joints are at the start (as trajectory_msgs/JointTrajectory semantics want). Joints not
named in a command keep their current target. v_max and a_max are the arm model's limits (config/ur3.yaml, which
the planner obeys) times a headroom (1.2, 2.0), like a motor that is stronger than the motions asked of it: a
trajectory within the model's limits is then tracked within a few mrad.

Example:
    >>> servos = ArmServos()
    >>> servos.command([0.0, 1.0], [[0.0] * 6, [0.5, 0, 0, 0, 0, 0]], start_time=0.0)
    >>> for k in range(300):
    ...     servos.step((k + 1) * 0.01, 0.01)
    >>> round(float(servos.positions[0]), 4), servos.moving()
    (0.5, False)
"""
import dataclasses
from typing import Optional, Sequence, Tuple

import numpy as np

from alandr.arm.ur3 import JOINT_NAMES, JointLimits


@dataclasses.dataclass
class ServoParams:
    """Servo gains; limits default to the arm model's (alandr.arm.ur3.JointLimits)."""
    kp: float = 15.0                          # 1/s, position gain
    velocity_headroom: float = 1.2            # servo velocity limit = this x the arm model's (the planner's) limit
    acceleration_headroom: float = 2.0        # servo acceleration limit = this x the model's
    settle_tolerance_rad: float = 1e-4        # moving() is False once every joint is this close, at rest
    limits: JointLimits = dataclasses.field(default_factory=JointLimits)


class ArmServos:
    """Six position-servoed joints; see the module docstring."""

    def __init__(self, params: Optional[ServoParams] = None, initial: Optional[Sequence[float]] = None):
        self.params = params or ServoParams()
        lim = self.params.limits
        self._lower, self._upper = np.asarray(lim.lower), np.asarray(lim.upper)
        self._vmax = np.asarray(lim.velocity) * self.params.velocity_headroom
        self._amax = np.asarray(lim.acceleration) * self.params.acceleration_headroom
        self.positions = np.zeros(6) if initial is None else np.array(initial, dtype=float)
        self.velocities = np.zeros(6)
        self._times = np.zeros(1)
        self._points = self.positions[None].copy()
        self._start = 0.0
        self._idle = True         # settled on the last set-point: step() costs nothing
        self.commands = 0

    def command(self, times_s, positions, start_time, joint_names: Tuple[str, ...] = JOINT_NAMES):
        """Follow set-points ``positions`` (N, k) at ``times_s`` (N,) after ``start_time`` (s, sim time).

        joint_names names the k columns (any subset of the six, any order). Raises ValueError on bad input
        (the node logs it and keeps the previous trajectory).
        """
        times = np.asarray(times_s, dtype=float).reshape(-1)
        pts = np.atleast_2d(np.asarray(positions, dtype=float))
        if len(times) == 0 or pts.shape != (len(times), len(joint_names)):
            raise ValueError(f'arm command: {len(times)} times but positions of shape {pts.shape} for '
                             f'{len(joint_names)} joints')
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(pts))):
            raise ValueError('arm command: non-finite time or position')
        if np.any(np.diff(times) <= 0) or times[0] < 0:
            raise ValueError('arm command: times_from_start must be >= 0 and strictly increasing')
        index = []
        for name in joint_names:
            if name not in JOINT_NAMES:
                raise ValueError(f'arm command: unknown joint {name!r} (expected some of {", ".join(JOINT_NAMES)})')
            index.append(JOINT_NAMES.index(name))
        full = np.repeat(self.target(start_time)[None], len(times), axis=0)
        full[:, index] = pts
        if times[0] > 0:
            times = np.concatenate([[0.0], times])
            full = np.vstack([self.positions[None], full])
        self._times, self._points = times, np.clip(full, self._lower, self._upper)
        self._start = float(start_time)
        self._idle = False
        self.commands += 1

    def target(self, t):
        """Set-point (6,) at sim time t."""
        tau = t - self._start
        if len(self._times) == 1 or tau <= self._times[0]:
            return self._points[0].copy()
        if tau >= self._times[-1]:
            return self._points[-1].copy()
        k = int(np.searchsorted(self._times, tau, side='right')) - 1
        s = (tau - self._times[k]) / (self._times[k + 1] - self._times[k])
        return self._points[k] + s * (self._points[k + 1] - self._points[k])

    def step(self, t, dt):
        """Advance the joints by dt to sim time t. Returns False (and does nothing) while settled and idle."""
        if self._idle:
            return False
        before, after = self.target(t - dt), self.target(t)
        error = before - self.positions                    # both at the start of the step
        # proportional, but never faster than the joint can still brake to the target at amax (no overshoot)
        v_fb = np.sign(error) * np.minimum(self.params.kp * np.abs(error), np.sqrt(2.0 * self._amax * np.abs(error)))
        v_cmd = np.clip((after - before) / dt + v_fb, -self._vmax, self._vmax)
        dv = np.clip(v_cmd - self.velocities, -self._amax * dt, self._amax * dt)
        v = self.velocities + dv
        q = np.clip(self.positions + v * dt, self._lower, self._upper)
        self.velocities = (q - self.positions) / dt
        self.positions = q
        if t - self._start >= self._times[-1] and np.all(np.abs(self._points[-1] - q) < 1e-9) and \
                np.all(np.abs(self.velocities) < 1e-6):
            self.positions, self.velocities = self._points[-1].copy(), np.zeros(6)
            self._idle = True
        return True

    def moving(self):
        """True while a set-point lies ahead or the joints are not yet settled on the last one."""
        err = np.abs(self._points[-1] - self.positions)
        return bool(np.any(err > self.params.settle_tolerance_rad) or np.any(np.abs(self.velocities) > 1e-3))

    def hold(self, positions=None):
        """Stop where the joints are (or go to ``positions``) with a single set-point, now."""
        q = self.positions if positions is None else np.asarray(positions, dtype=float)
        self._times, self._points = np.zeros(1), np.clip(q, self._lower, self._upper)[None].copy()
        self._idle = False
        if positions is not None:
            self.positions = self._points[0].copy()
            self.velocities = np.zeros(6)
