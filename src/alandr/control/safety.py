# SPDX-License-Identifier: BSD-3-Clause
"""Safety stop: is there a lidar return closer than a stop distance in the direction of travel?

Scan points (REP 117: +Inf = no return, NaN and out-of-range values ignored) are put in base_link with the laser
pose, then in a travel frame whose x axis is the commanded direction (0 = forward, pi = backward). A point counts
when it lies ahead of the footprint (the footprint's extent along the direction) and within its half-width (plus
``lateral_margin_m``) across it. The robot must stop when the nearest such point is closer than ``stop_distance``,
unless it will stop before it anyway: when it is at least ``min_clearance`` farther than ``remaining`` (the distance
the robot still drives straight, e.g. to the end of a docking stretch that was checked with the footprint).
"""
import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class SafetyResult:
    blocked: bool
    distance: float  # m from the footprint's edge to the nearest point in the corridor ahead (inf: none)
    point: tuple = None  # (x, y) of that point in base_link

    def describe(self):
        if self.point is None:
            return 'no obstacle ahead'
        return (f'obstacle {self.distance:.2f} m ahead of the footprint at ({self.point[0]:.2f}, {self.point[1]:.2f}) '
                f'in base_link')


def scan_points(ranges, angles, laser_pose, range_min=0.0, range_max=math.inf):
    """Valid scan returns as an (N, 2) array in base_link; laser_pose = (x, y, yaw) or (x, y, z, yaw)."""
    ranges = np.asarray(ranges, dtype=np.float64)
    angles = np.asarray(angles, dtype=np.float64)
    if ranges.shape != angles.shape:
        raise ValueError(f'scan has {ranges.size} ranges but {angles.size} angles')
    lx, ly, lyaw = (laser_pose[0], laser_pose[1], laser_pose[-1])
    ok = np.isfinite(ranges) & (ranges >= range_min) & (ranges <= range_max)
    r, a = ranges[ok], angles[ok] + lyaw
    return np.column_stack([lx + r * np.cos(a), ly + r * np.sin(a)])


def obstacle_ahead(ranges, angles, laser_pose, footprint, direction, stop_distance, remaining=math.inf,
                   min_clearance=0.03, lateral_margin_m=0.02, range_min=0.0, range_max=math.inf):
    """SafetyResult for travel in `direction` (rad in base_link) with the footprint (x_min, y_min, x_max, y_max).

    >>> angles = np.linspace(-1.4, 1.4, 683); ranges = np.full(683, np.inf)
    >>> ranges[341] = 0.30                                     # straight ahead of a laser at x = 0.20: x = 0.50
    >>> fp = (-0.25, -0.19, 0.22, 0.19)
    >>> r = obstacle_ahead(ranges, angles, (0.2, 0.0, 0.0), fp, 0.0, stop_distance=0.35)
    >>> r.blocked, round(r.distance, 3)
    (True, 0.28)
    >>> obstacle_ahead(ranges, angles, (0.2, 0.0, 0.0), fp, 0.0, 0.35, remaining=0.2).blocked   # stops before it
    False
    >>> obstacle_ahead(ranges, angles, (0.2, 0.0, 0.0), fp, math.pi, 0.35).blocked             # reversing
    False
    """
    pts = scan_points(ranges, angles, laser_pose, range_min, range_max)
    x0, y0, x1, y1 = footprint
    c, s = math.cos(direction), math.sin(direction)
    corners = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    front = (corners @ np.array([c, s])).max()
    lateral = corners @ np.array([-s, c])
    if len(pts) == 0:
        return SafetyResult(False, math.inf)
    along = pts @ np.array([c, s]) - front
    across = pts @ np.array([-s, c])
    half = (lateral.min() - lateral_margin_m, lateral.max() + lateral_margin_m)
    inside = (along >= 0.0) & (across >= half[0]) & (across <= half[1])
    if not inside.any():
        return SafetyResult(False, math.inf)
    k = int(np.argmin(np.where(inside, along, np.inf)))
    distance = float(along[k])
    blocked = distance < stop_distance and distance - remaining < min_clearance
    return SafetyResult(blocked, distance, (float(pts[k, 0]), float(pts[k, 1])))
