# SPDX-License-Identifier: BSD-3-Clause
"""The report's waypoint PD controller, equations (1)-(3) of DESIGN.md:

    omega_L = (V_c - K_p theta_e - K_d dtheta_e/dt) / r                                       (1)
    omega_R = (V_c + K_p theta_e + K_d dtheta_e/dt) / r                                       (2)
    V_c = 0    if |theta_e| > pi/6 or |dtheta_e/dt| > 0.1
          0.1  else if d < 0.2 m
          0.3  otherwise                                                                      (3)

with K_p = 0.25, K_d = 0.5, r the wheel radius, theta_e the angle from the robot's heading to the current waypoint
(positive to the left), d the distance to it; the robot switches to the next waypoint within 0.05 m and has
finished at the last one. (v, omega) for /cmd_vel follow from the wheel speeds with the wheel track.

Implementation choices the report leaves open, for dtheta_e/dt:

- It is a finite difference of theta_e over the time passed in, restarted at zero when the waypoint changes (the
  jump of theta_e to the new waypoint is not differentiated).
- When the odometry pose is passed to ``compute`` too, the previous sample is the previous pose moved by the
  odometry's motion since then, i.e. the previous odom pose seen through the current localisation
  (pose_prev' = pose_k (+) (odom_k^-1 (+) odom_(k-1))), so SLAM's corrections of map -> odom, which jump by
  centimetres at every scan, are not differentiated; only the robot's own motion is.
- A new path starts where the robot stood when it was planned, and a replanned one reaches the follower after the
  robot has moved on: at the first sample, waypoints within ``slow_radius_m`` that the robot has already passed
  (it lies beyond them along the next segment) are skipped. Otherwise the robot turns back to a waypoint a few
  centimetres behind it and, that close, circles it (seen after replans: a full turn on the spot).
- A path that continues the previous one's motion (path_controller's plan switches) is cut at the robot's nearest
  point; its first target is the first waypoint at least ``slow_radius_m`` along it (never past its first
  corner), so a waypoint a few centimetres beside the robot does not make theta_e jump, and until that waypoint
  V_c is at least the handed-over speed (at most ``v_slow`` within ``slow_radius_m`` of it): equation (3)'s
  V_c = 0 branch would otherwise stop the robot for the correction of a join no sharper than ``sharp_turn_rad``
  (beyond it, the law applies again).
- The raw rate is low-pass filtered with time constant ``derivative_filter_s``: with the raw value the sampled
  loop omega_k = c1 theta_e - c2 omega_(k-1), c2 = 2 K_d / track = 3.0, oscillates and diverges; a filter with a
  time constant above one sample period makes it stable.
"""
import math

import numpy as np

from alandr.control.path_controller import PathController
from alandr.planning import polyline


def _previous_pose(pose, odom_pose, last_odom_pose):
    """The previous pose in the current localisation: pose (+) (odom^-1 (+) last_odom), all (x, y, yaw).

    >>> [round(v, 6) for v in _previous_pose((1.0, 1.0, math.pi / 2), (5.0, 0.0, 0.0), (4.9, 0.0, 0.0))]
    [1.0, 0.9, 1.570796]
    """
    ox, oy, oyaw = odom_pose
    lx, ly, lyaw = last_odom_pose
    c, s = math.cos(oyaw), math.sin(oyaw)
    dx, dy = c * (lx - ox) + s * (ly - oy), -s * (lx - ox) + c * (ly - oy)  # last odom pose in the current one
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * dx - s * dy, y + s * dx + c * dy, yaw + (lyaw - oyaw)


class PdFollower(PathController):
    """Equations (1)-(3) over the path's waypoints.

    >>> import numpy as np
    >>> pd = PdFollower(np.array([[0.0, 0.0], [1.0, 0.0]]))
    >>> cmd = pd.compute((0.0, 0.0, 0.0), 0.0)   # first waypoint reached at once; theta_e = 0, d = 1 m: V_c = 0.3
    >>> round(cmd.wheel_left, 4), round(cmd.wheel_right, 4), round(cmd.v, 3), cmd.target_index
    (3.0769, 3.0769, 0.3, 1)
    """

    def __init__(self, path, final_yaw=None, params=None, robot=None, handover=None, clearance=None):
        super().__init__(path, final_yaw, params, robot, handover, clearance)
        self.waypoint = 0
        self.arc = 0.0  # the robot's projection onto the path (m along it), for the speed profile
        self.blending = False  # V_c >= blend_v until the first target of a continued path
        self._last_theta = None
        self._last_time = None
        self._last_odom = None
        self.theta_rate = 0.0
        self.theta_e = 0.0

    def _target_index(self):
        return self.waypoint

    def _top_speed(self):
        return self.params.v_fast

    def _stop_angle(self):
        return self.params.stop_angle_rad

    def _set_path(self, path):
        super()._set_path(path)
        # With the speed profile, a waypoint where the path bends less than corner_angle_rad is passed within
        # slow_radius_m: closer, a centimetre beside the line makes theta_e swing faster than stop_rate_rad_s at
        # speed, and equation (3) would stop the robot at every waypoint.
        p = self.params
        self.switch_radius = np.full(len(self.path), p.waypoint_tolerance_m)
        if self.profile is not None:
            gentle = self.profile.turns < p.corner_angle_rad
            gentle[-1] = False
            self.switch_radius[gentle] = max(p.slow_radius_m, p.waypoint_tolerance_m)

    def _continue(self, x, y, yaw, time):
        last = len(self.path) - 1
        far = next((i for i in range(1, last + 1) if self.cumulative[i] >= self.params.slow_radius_m), last)
        self.waypoint = min(far, next(c for c in self.corners if c > 0))
        self.blending = True

    def _follow(self, x, y, yaw, time, odom_pose=None):
        p = self.params
        last = len(self.path) - 1
        switched = False
        if self._last_time is None:
            while self.waypoint < last and self._passed(self.waypoint, x, y):
                self.waypoint += 1
                switched = True
        d = math.hypot(self.path[self.waypoint, 0] - x, self.path[self.waypoint, 1] - y)
        while self.waypoint < last and d < self.switch_radius[self.waypoint]:
            self.waypoint += 1
            switched = True
            d = math.hypot(self.path[self.waypoint, 0] - x, self.path[self.waypoint, 1] - y)
        if self.waypoint == last and d < p.waypoint_tolerance_m:
            return (0.0, 0.0), True
        tx, ty = self.path[self.waypoint]
        theta_e = polyline.wrap_angle(math.atan2(ty - y, tx - x) - yaw)
        if switched or abs(theta_e) > p.sharp_turn_rad:
            self.blending = False
        if self.profile is not None:
            self.arc = self._project(x, y)[3]
        self._update_rate(theta_e, time, switched, (x, y, yaw), odom_pose)
        return self.wheel_speeds(theta_e, self.theta_rate, d), False

    def _passed(self, i, x, y):
        """Waypoint i lies within slow_radius_m behind the robot along the segment to waypoint i + 1."""
        (ax, ay), (bx, by) = self.path[i], self.path[i + 1]
        near = math.hypot(x - ax, y - ay) < self.params.slow_radius_m
        return near and (x - ax) * (bx - ax) + (y - ay) * (by - ay) > 0.0

    def _update_rate(self, theta_e, time, reset, pose, odom_pose=None):
        """Filtered d(theta_e)/dt (see the module docstring); zero at the first sample and after a waypoint switch."""
        last_odom, self._last_odom = self._last_odom, odom_pose
        if reset or self._last_time is None:
            self.theta_rate = 0.0
        else:
            dt = time - self._last_time
            if dt <= 0.0:
                return
            last_theta = self._last_theta
            if odom_pose is not None and last_odom is not None:
                px, py, pyaw = _previous_pose(pose, odom_pose, last_odom)
                tx, ty = self.path[self.waypoint]
                last_theta = polyline.wrap_angle(math.atan2(ty - py, tx - px) - pyaw)
            raw = polyline.wrap_angle(theta_e - last_theta) / dt
            tau = self.params.derivative_filter_s
            alpha = tau / (tau + dt)
            self.theta_rate = alpha * self.theta_rate + (1.0 - alpha) * raw
        self._last_theta = theta_e
        self._last_time = time
        self.theta_e = theta_e

    def speed(self, theta_e, theta_rate, d):
        """V_c of equation (3); while blending into a continued path at least the handed-over speed (at most v_slow
        closer than slow_radius_m to the waypoint, and not at the goal). With the speed profile, the profile's
        speed at the robot's arc length replaces equation (3)'s 0.1 / 0.3 (its V_c = 0 branch stays)."""
        p = self.params
        stop = abs(theta_e) > p.stop_angle_rad or abs(theta_rate) > p.stop_rate_rad_s
        if self.profile is not None:
            top = self.profile.speed_at(self.arc)
            vc = 0.0 if stop else top
            return max(vc, min(self.blend_v, top)) if self.blending else vc
        if stop:
            vc = 0.0
        elif d < p.slow_radius_m:
            vc = p.v_slow
        else:
            vc = p.v_fast
        if self.blending and not (self.waypoint == len(self.path) - 1 and d < p.slow_radius_m):
            return max(vc, min(self.blend_v, p.v_slow) if d < p.slow_radius_m else self.blend_v)
        return vc

    def wheel_speeds(self, theta_e, theta_rate, d):
        """(omega_L, omega_R) in rad/s of equations (1)-(2) for the given error, error rate and distance.

        >>> pd = PdFollower([(0.0, 0.0), (1.0, 0.0)])
        >>> [round(w, 4) for w in pd.wheel_speeds(0.6, 0.0, 1.0)]   # |theta_e| > pi/6: V_c = 0, turn in place
        [-1.5385, 1.5385]
        """
        p = self.params
        r = self.robot.wheel_radius
        vc = self.speed(theta_e, theta_rate, d)
        turn = p.kp * theta_e + p.kd * theta_rate
        return (vc - turn) / r, (vc + turn) / r
