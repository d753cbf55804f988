# SPDX-License-Identifier: BSD-3-Clause
"""Pure pursuit with corners and turn-in-place: the second controller, without the PD law's overshoot.

The report saw overshoot at corners because its PD law turns while driving at up to 0.3 m/s and prefers "slow
gradual turns rather than turning in place" (section 5.0.3). This law keeps the robot on the polyline:

1. Project the robot onto the path (monotone along it) to get its arc length s.
2. The look-ahead point lies ``lookahead_m`` further along the path, but never past the next corner (a vertex
   where the path turns by more than ``corner_angle_rad``) or the end; a corner counts as passed within
   ``corner_tolerance_m`` of it, or once the projection is past it.
3. alpha = bearing of the look-ahead point from the robot's heading. If |alpha| > ``turn_in_place_rad`` the robot
   stops and turns in place until |alpha| < ``resume_rad``.
4. Otherwise v = the speed profile's at s (at least v_min; alandr.control.speed_profile: braking before the end
   and the vertices turned in place at, slower through bends and tight passages), or without the profile
   (``speed_profile`` false) clip(slow_gain * distance to the next corner or the end, v_min, v_max); the pure pursuit
   curvature kappa = 2 sin(alpha) / L_d (Coulter 1992, L_d = distance to the look-ahead point) gives
   omega = v kappa, limited to max_turn_rate by lowering v.
5. Finished within ``goal_tolerance_m`` of the last point.

A path that continues the previous one's motion (path_controller's plan switches) starts at the robot's nearest
point without a turn in place: until its first corner, the turn-in-place threshold is the larger of
``turn_in_place_rad`` and ``sharp_turn_rad``.

Slowing to the corner and turning there in place removes the overshoot; the cross-track error stays at the level
of the localisation noise on straight stretches.
"""
import math

from alandr.control.path_controller import PathController, twist_to_wheels
from alandr.planning import polyline


class PursuitFollower(PathController):
    """See the module docstring.

    >>> import numpy as np
    >>> pp = PursuitFollower(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    >>> cmd = pp.compute((0.0, 0.0, math.pi / 2), 0.0)         # facing away from the path: turn in place, right
    >>> round(cmd.v, 3), round(cmd.omega, 3)                   # at max_turn_rate
    (0.0, -2.0)
    >>> cmd = pp.compute((0.0, 0.0, 0.0), 0.1)                 # lined up: drive; 1 m to the corner, v = v_max
    >>> round(cmd.v, 3), round(cmd.omega, 3)
    (0.3, 0.0)
    """

    def __init__(self, path, final_yaw=None, params=None, robot=None, handover=None, clearance=None):
        super().__init__(path, final_yaw, params, robot, handover, clearance)
        self.corner = 0  # index into self.corners of the next corner to reach
        self.turning = False
        self.alpha = 0.0
        self.blending = False  # a continued path, before its first corner

    def _continue(self, x, y, yaw, time):
        self.blending = True

    def _top_speed(self):
        return self.params.v_max

    def _stop_angle(self):
        return self.params.turn_in_place_rad

    def _follow(self, x, y, yaw, time, odom_pose=None):
        p = self.params
        end = self.path[-1]
        if math.hypot(end[0] - x, end[1] - y) < p.goal_tolerance_m:
            return (0.0, 0.0), True
        if len(self.path) == 1:
            target, corner_arc, s = end, 0.0, 0.0
        else:
            while True:
                corner_vertex = self.corners[self.corner]
                _, _, seg, s, _ = self._project(x, y, last_segment=corner_vertex)
                corner_arc = self.cumulative[corner_vertex]
                is_last = self.corner == len(self.corners) - 1
                near = math.hypot(*(self.path[corner_vertex] - (x, y))) < p.corner_tolerance_m
                if is_last or not (near or seg >= corner_vertex):
                    break
                self.corner += 1
                self._segment = max(self._segment, corner_vertex)
            target = self._point_at(min(s + p.lookahead_m, corner_arc))
        dx, dy = target[0] - x, target[1] - y
        distance = math.hypot(dx, dy)
        alpha = polyline.wrap_angle(math.atan2(dy, dx) - yaw) if distance > 1e-9 else 0.0
        self.alpha = alpha
        if self.corner > 0:
            self.blending = False
        turn_in_place = max(p.turn_in_place_rad, p.sharp_turn_rad) if self.blending else p.turn_in_place_rad
        if self.turning and abs(alpha) < p.resume_rad:
            self.turning = False
        elif not self.turning and abs(alpha) > turn_in_place:
            self.turning = True
        if self.turning:
            return twist_to_wheels(0.0, self._turn_rate(alpha), self.robot.wheel_radius,
                                   self.robot.wheel_track), False
        if self.profile is not None and len(self.path) > 1:
            v = max(p.v_min, self.profile.speed_at(s))
        else:
            to_stop = max(0.0, corner_arc - s) if len(self.path) > 1 else distance
            to_stop = max(to_stop, distance if self.corner == len(self.corners) - 1 else 0.0)
            v = min(p.v_max, max(p.v_min, p.slow_gain * to_stop))
        kappa = 2.0 * math.sin(alpha) / max(distance, 1e-3)
        if abs(v * kappa) > p.max_turn_rate:
            v = p.max_turn_rate / abs(kappa)
        return twist_to_wheels(v, v * kappa, self.robot.wheel_radius, self.robot.wheel_track), False
