# SPDX-License-Identifier: BSD-3-Clause
"""Speed profile along a path: fast on straight free stretches, slow in tight passages, before bends and the end.

Each vertex i of the path gets a limit:

- 0 at the end and where the path turns by more than ``stop_angle`` (the controller turns in place there);
- ``v_top (1 - turn / stop_angle)`` where it bends by less, so the robot takes a bend slower the sharper it is;
- from the clearance (m from the vertex to the nearest obstacle beyond the robot's circumscribed radius, the
  planner's costmap): ``clearance_v_min`` at ``clearance <= 0``, rising linearly to ``v_top`` at
  ``clearance >= clearance_fast_m``; a segment takes the lower limit of its two ends.

A backward pass makes the limits reachable with the deceleration ``accel_mps2``:
``V[i] = min(L[i], sqrt(V[i + 1]^2 + 2 a len_i))``, and inside a segment the speed is the lower of the segment's
limit and that braking curve to its end: ``v(s) = min(L_seg, sqrt(V[i + 1]^2 + 2 a (s_(i+1) - s)))``. The result
never falls below ``v_floor``, so the robot still arrives where the profile stops (the controllers stop there by
their own tolerances).

>>> import numpy as np
>>> path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])         # straight, 2 m, free
>>> profile = SpeedProfile(path, v_top=0.3, accel_mps2=0.4, stop_angle=0.5)
>>> [round(profile.speed_at(s), 3) for s in (0.0, 1.0, 1.95, 2.0)]  # v_top, then braking: sqrt(2 a d)
[0.3, 0.3, 0.2, 0.05]
>>> tight = SpeedProfile(path, [0.3, 0.0, 0.3], v_top=0.3, clearance_v_min=0.15)
>>> round(tight.speed_at(0.5), 3)                                   # a segment ending at a tight vertex
0.15
"""
import math

import numpy as np

from alandr.planning import polyline


def turn_angles(path):
    """|heading change| (rad) at each vertex of an (N, 2) path; 0 at both ends and beside zero-length segments."""
    path = polyline.as_path(path)
    out = np.zeros(len(path))
    seg = np.diff(path, axis=0)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    keep = np.hypot(seg[:, 0], seg[:, 1]) > 1e-9
    for i in range(1, len(path) - 1):
        if keep[i - 1] and keep[i]:
            out[i] = abs(polyline.wrap_angle(heading[i] - heading[i - 1]))
    return out


class SpeedProfile:
    """Speed limits along one path; see the module docstring.

    clearance: per vertex (m beyond the robot's radius), or None / empty for no clearance limit.
    """

    def __init__(self, path, clearance=None, v_top=0.3, accel_mps2=0.4, stop_angle=0.5, clearance_v_min=0.15,
                 clearance_fast_m=0.25, v_floor=0.05):
        self.path = polyline.as_path(path)
        n = len(self.path)
        self.cumulative = polyline.cumulative_length(self.path)
        self.v_floor = min(v_floor, v_top)
        self.turns = turns = turn_angles(self.path)   # per vertex, rad
        limit = np.where(turns > stop_angle, 0.0, v_top * (1.0 - turns / max(stop_angle, 1e-9)))
        limit[-1] = 0.0
        if clearance is not None and len(clearance) > 0:
            clearance = np.asarray(clearance, dtype=np.float64)
            if clearance.shape != (n,):
                raise ValueError(f'clearance must have one value per waypoint ({n}), got {clearance.shape[0]}')
            fraction = np.clip(clearance / max(clearance_fast_m, 1e-9), 0.0, 1.0)
            free = np.minimum(clearance_v_min + fraction * (v_top - clearance_v_min), v_top)
        else:
            free = np.full(n, float(v_top))
        self.segment_limit = np.minimum(free[:-1], free[1:]) if n > 1 else np.zeros(0)
        limit = np.minimum(limit, free)
        v = limit.copy()
        lengths = np.diff(self.cumulative)
        for i in range(n - 2, -1, -1):
            v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * accel_mps2 * lengths[i]))
        self.vertex_speed = v
        self.accel = accel_mps2

    def speed_at(self, arc):
        """The profile's speed (m/s) at arc length `arc` along the path (clamped to it)."""
        n = len(self.path)
        if n < 2:
            return self.v_floor
        arc = min(max(float(arc), 0.0), float(self.cumulative[-1]))
        i = int(min(max(0, self.cumulative.searchsorted(arc, side='left') - 1), n - 2))  # a vertex ends its segment
        brake = math.sqrt(self.vertex_speed[i + 1] ** 2 + 2.0 * self.accel * (self.cumulative[i + 1] - arc))
        return max(self.v_floor, min(float(self.segment_limit[i]), brake))
