# SPDX-License-Identifier: BSD-3-Clause
"""Waypoint route driver for mapping runs: turn on the spot towards the next waypoint, then drive to it.

A deliberately simple law (not the report's PD follower, which lives in alandr.control): with e the heading error to
the current waypoint, turn in place at w = clamp(k_turn * e, +-max_angular) while |e| > turn_tolerance; otherwise
drive at v = min(max_linear, k_lin * distance) (at least min_linear) with w = k_heading * e. A waypoint is reached
within goal_tolerance; the route is done after the last one.

Example:
    >>> d = RouteDriver([(1.0, 0.0)], RouteDriverParams())
    >>> v, w = d.command(0.0, 0.0, 0.0)
    >>> round(v, 2), round(w, 2)
    (0.25, 0.0)
    >>> d.command(0.99, 0.0, 0.0)
    (0.0, 0.0)
    >>> d.done
    True
"""
import dataclasses
import math
from typing import List, Sequence, Tuple


@dataclasses.dataclass
class RouteDriverParams:
    max_linear: float = 0.25       # m/s
    min_linear: float = 0.05       # m/s
    k_lin: float = 0.8             # 1/s
    max_angular: float = 0.8       # rad/s
    k_turn: float = 1.5            # 1/s
    k_heading: float = 1.0         # 1/s, heading correction while driving
    turn_tolerance: float = 0.15   # rad: drive only when the heading error is below this
    goal_tolerance: float = 0.08   # m


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class RouteDriver:
    """Follows waypoints [(x, y)] given in the frame of the poses passed to command()."""

    def __init__(self, waypoints: Sequence[Tuple[float, float]], params: RouteDriverParams):
        if not waypoints:
            raise ValueError('route: no waypoints')
        for i, w in enumerate(waypoints):
            if len(w) != 2 or not all(math.isfinite(float(c)) for c in w):
                raise ValueError('route: waypoint %d must be [x, y] with finite numbers, got %r' % (i, w))
        self.waypoints: List[Tuple[float, float]] = [(float(x), float(y)) for x, y in waypoints]
        self.params = params
        self.index = 0

    @property
    def done(self):
        return self.index >= len(self.waypoints)

    def command(self, x, y, theta):
        """Velocity command (v m/s, w rad/s) for the robot at (x, y, theta); (0, 0) once done."""
        p = self.params
        while not self.done:
            gx, gy = self.waypoints[self.index]
            dist = math.hypot(gx - x, gy - y)
            if dist > p.goal_tolerance:
                break
            self.index += 1
        if self.done:
            return 0.0, 0.0
        err = _wrap(math.atan2(gy - y, gx - x) - theta)
        if abs(err) > p.turn_tolerance:
            return 0.0, max(-p.max_angular, min(p.max_angular, p.k_turn * err))
        v = max(p.min_linear, min(p.max_linear, p.k_lin * dist))
        return v, max(-p.max_angular, min(p.max_angular, p.k_heading * err))


def route_length(start, waypoints):
    """Length (m) of the polyline start -> waypoints."""
    total, (px, py) = 0.0, start
    for x, y in waypoints:
        total += math.hypot(x - px, y - py)
        px, py = x, y
    return total
