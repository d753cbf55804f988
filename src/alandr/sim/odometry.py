# SPDX-License-Identifier: BSD-3-Clause
"""Differential-drive wheel odometry integrated from wheel joint angle increments (as a real base driver does).

Each update takes the change of the left and right wheel joint angles (rad) over dt, optionally scales each by
(1 + N(0, noise^2)) drawn from the injected Generator, and integrates with the midpoint heading
(Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, eq. 5.7):
    ds = r (dl + dr) / 2,  dtheta = r (dr - dl) / b,
    x += ds cos(theta + dtheta / 2),  y += ds sin(theta + dtheta / 2),  theta += dtheta.
Because it uses the wheel angles, not the chassis motion, it drifts with wheel slip.

Example:
    >>> odo = DiffDriveOdometry(0.1, 0.3)
    >>> odo.update(1.0, 1.0, 0.5)      # both wheels turn 1 rad in 0.5 s: 0.1 m straight ahead
    >>> odo.pose, odo.v, odo.omega
    (array([0.1, 0. , 0. ]), 0.2, 0.0)
"""
import math

import numpy as np


class DiffDriveOdometry:
    """Pose (x, y, theta) in the odom frame and body twist (v, omega) from wheel angle increments."""

    def __init__(self, wheel_radius, wheel_track, noise=0.0, rng=None):
        if wheel_radius <= 0 or wheel_track <= 0:
            raise ValueError(f'wheel_radius and wheel_track must be positive, got {wheel_radius}, {wheel_track}')
        self.wheel_radius = float(wheel_radius)
        self.wheel_track = float(wheel_track)
        self.noise = float(noise)
        self.rng = rng
        self.reset()

    def reset(self, pose=(0.0, 0.0, 0.0)):
        self.pose = np.array(pose, float)
        self.v = 0.0
        self.omega = 0.0

    def update(self, d_left, d_right, dt):
        """Integrate wheel angle increments d_left, d_right (rad) over dt (s)."""
        if self.noise > 0.0 and self.rng is not None:
            d_left *= 1.0 + self.rng.normal(0.0, self.noise)
            d_right *= 1.0 + self.rng.normal(0.0, self.noise)
        ds = self.wheel_radius * (d_left + d_right) / 2.0
        dtheta = self.wheel_radius * (d_right - d_left) / self.wheel_track
        mid = self.pose[2] + dtheta / 2.0
        self.pose[0] += ds * math.cos(mid)
        self.pose[1] += ds * math.sin(mid)
        self.pose[2] = math.remainder(self.pose[2] + dtheta, 2.0 * math.pi)
        self.v = ds / dt
        self.omega = dtheta / dt
