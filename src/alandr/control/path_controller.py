# SPDX-License-Identifier: BSD-3-Clause
"""What both path followers share: parameters, the command, the follow -> final turn -> done sequence.

A controller is built for one path (an (N, 2) array in the frame of the poses it gets) and an optional final yaw;
``compute(pose, time)`` takes the robot pose (x, y, yaw) in that frame and the time in seconds, keeps its state in
the object and returns a Command with wheel speeds and the equivalent (v, omega) for /cmd_vel. Subclasses implement
``_follow`` (the path-following law); this class adds the final turn in place to the goal yaw, the cross-track error
and distance remaining (for the action feedback) and wheel-speed saturation.

Plan switches. A planner replaces the path while the robot drives it (a replan starts where the robot stood when it
was planned, a few centimetres behind it). The controller of the new path may get the old one's ``handover()``;
at its first sample it decides whether the new path *continues* the motion (``continues``): the robot is within
``continue_distance_m`` of it, the command was a forward motion less than HANDOVER_MAX_AGE_S ago, and the bearing
from the robot to the path point ``continue_distance_m`` beyond its nearest point differs from the heading by at
most ``sharp_turn_rad``. Then the path is cut to start at that nearest point (the part behind the robot is
dropped) and the law keeps the handed-over speed until it reaches the new path's first waypoint or corner, turning
while it drives instead of in place (``_continue`` in the subclasses). A path that leaves in another direction
(a reversal, or any turn sharper than ``sharp_turn_rad``) starts as a fresh one does: turn in place first.
"""
import dataclasses
import math

import numpy as np

from alandr.control.speed_profile import SpeedProfile
from alandr.planning import polyline
from alandr.robot import load_robot

STATES = ('follow', 'turn', 'done')
HANDOVER_MAX_AGE_S = 1.0  # s: an older handover is a robot that has stopped, not one in motion


@dataclasses.dataclass
class FollowerParams:
    """Follower parameters; the defaults are the one source of config/follower.yaml's values."""

    controller: str = 'pd'  # 'pd' (the report's equations (1)-(3)) or 'pursuit' (no overshoot)
    # The report's PD law (DESIGN.md, equations (1)-(3)).
    kp: float = 0.25  # proportional gain on theta_e
    kd: float = 0.5  # derivative gain on d(theta_e)/dt
    v_fast: float = 0.3  # m/s, V_c far from the waypoint
    v_slow: float = 0.1  # m/s, V_c closer than slow_radius_m
    slow_radius_m: float = 0.2
    stop_angle_rad: float = math.pi / 6  # V_c = 0 when |theta_e| exceeds this ...
    stop_rate_rad_s: float = 0.1  # ... or |d(theta_e)/dt| exceeds this
    waypoint_tolerance_m: float = 0.05  # switch to the next waypoint (and the goal tolerance of 'pd')
    derivative_filter_s: float = 0.15  # time constant of the low-pass filter on d(theta_e)/dt (0 = raw difference)
    # Pursuit law ('pursuit').
    lookahead_m: float = 0.4  # look-ahead distance along the path, clipped at the next corner
    v_max: float = 0.3  # m/s
    v_min: float = 0.04  # m/s, the slowest forward speed while driving
    slow_gain: float = 1.0  # 1/s, speed = slow_gain * distance to the next corner (or the goal), clipped
    turn_in_place_rad: float = 0.5  # stop and turn in place when the look-ahead bearing exceeds this ...
    resume_rad: float = 0.08  # ... until it is below this
    corner_angle_rad: float = 0.25  # a vertex where the path turns more than this is a corner
    corner_tolerance_m: float = 0.02  # a corner counts as reached this close to it
    goal_tolerance_m: float = 0.03  # 'pursuit' goal tolerance
    # Both: turns in place and the final yaw.
    turn_gain: float = 3.0  # rad/s per rad of heading error
    max_turn_rate: float = 2.0  # rad/s
    min_turn_rate: float = 0.15  # rad/s, so a small final error still closes
    yaw_tolerance_rad: float = 0.03  # final yaw tolerance
    # Both: plan switches (see the module docstring).
    sharp_turn_rad: float = 0.5  # a new plan leaving more than this off the heading is turned to in place
    continue_distance_m: float = 0.3  # a new plan this close to the robot may continue its motion
    # Both: the speed profile along the path (alandr.control.speed_profile); False = each law's own speed rule
    # (PD: equation (3) as the report has it).
    speed_profile: bool = True
    profile_accel_mps2: float = 0.4  # m/s^2, braking before the end, turns in place and bends
    profile_v_floor: float = 0.05  # m/s, the profile's lowest speed (the robot still arrives)
    clearance_v_min: float = 0.15  # m/s where the clearance beyond the robot's radius is zero (or less)
    clearance_fast_m: float = 0.25  # m of clearance beyond the robot's radius from which the top speed is allowed
    # Safety and progress (used by follower_node).
    stop_distance_m: float = 0.15  # stop when an obstacle is closer than this ahead of the footprint
    min_clearance_m: float = 0.03  # ... unless the robot stops before it anyway, this far from it
    progress_timeout_s: float = 15.0  # fail when the progress value has not dropped by min_progress_m for this long
    min_progress_m: float = 0.05

    def validate(self):
        if self.controller not in ('pd', 'pursuit'):
            raise ValueError(f"controller must be 'pd' or 'pursuit', got {self.controller!r}")
        for f in dataclasses.fields(self):
            if f.name == 'controller':
                continue
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f'follower parameter {f.name} must be a finite number >= 0, got {value!r}')
        for name in ('waypoint_tolerance_m', 'goal_tolerance_m', 'corner_tolerance_m', 'lookahead_m', 'v_max',
                     'continue_distance_m', 'profile_accel_mps2', 'profile_v_floor', 'clearance_fast_m',
                     'max_turn_rate', 'yaw_tolerance_rad', 'progress_timeout_s'):
            if getattr(self, name) <= 0:
                raise ValueError(f'follower parameter {name} must be > 0, got {getattr(self, name)!r}')


@dataclasses.dataclass
class Handover:
    """The motion a controller hands to the controller of the path that replaces its own."""

    v: float  # m/s, the last commanded forward speed
    omega: float  # rad/s, the last commanded turn rate
    time: float  # s, when it was commanded


@dataclasses.dataclass
class Command:
    v: float  # m/s, forward speed for /cmd_vel linear.x
    omega: float  # rad/s, for /cmd_vel angular.z
    wheel_left: float  # rad/s
    wheel_right: float  # rad/s
    state: str  # 'follow', 'turn' (final yaw) or 'done'
    target_index: int  # current waypoint (pd) or segment (pursuit)
    distance_remaining: float  # m along the path from the robot's projection to the end
    cross_track_error: float  # m, distance from the robot to the path
    straight_ahead_m: float  # m along the path to the next corner or the end (where the robot stops or turns)
    progress: float  # decreases while the robot makes progress: distance_remaining + 0.2 m/rad * final yaw error


def wheels_to_twist(wheel_left, wheel_right, wheel_radius, wheel_track):
    """(v, omega) of a differential drive from its wheel speeds (rad/s).

    >>> [round(x, 6) for x in wheels_to_twist(2.0, 4.0, 0.0975, 0.331)]
    [0.2925, 0.589124]
    """
    return (0.5 * wheel_radius * (wheel_left + wheel_right), wheel_radius * (wheel_right - wheel_left) / wheel_track)


def twist_to_wheels(v, omega, wheel_radius, wheel_track):
    """Wheel speeds (rad/s) for (v, omega); the inverse of wheels_to_twist."""
    return ((v - 0.5 * omega * wheel_track) / wheel_radius, (v + 0.5 * omega * wheel_track) / wheel_radius)


def corner_indices(path, angle):
    """Indices of the vertices where the path turns by more than `angle` (rad), plus the last index."""
    path = polyline.as_path(path)
    out = []
    seg = np.diff(path, axis=0)
    keep = np.hypot(seg[:, 0], seg[:, 1]) > 1e-9
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    last_heading = None
    for i in range(len(seg)):
        if not keep[i]:
            continue
        if last_heading is not None and abs(polyline.wrap_angle(heading[i] - last_heading)) > angle:
            out.append(i)
        last_heading = heading[i]
    out.append(len(path) - 1)
    return out


class PathController:
    """Base of the path followers; see the module docstring."""

    def __init__(self, path, final_yaw=None, params=None, robot=None, handover=None, clearance=None):
        """clearance: per waypoint, m to the nearest obstacle beyond the robot's radius (the planner's costmap; inf
        where there is none), for the speed profile; None or empty = no clearance limit."""
        self.params = params if params is not None else FollowerParams()
        self.params.validate()
        self.robot = robot if robot is not None else load_robot()
        self.path = polyline.as_path(path)
        if final_yaw is not None and not math.isfinite(final_yaw):
            raise ValueError(f'final yaw must be finite, got {final_yaw!r}')
        self.clearance = None
        if clearance is not None and len(clearance) > 0:
            self.clearance = np.asarray(clearance, dtype=np.float64)
            if self.clearance.shape != (len(self.path),) or np.isnan(self.clearance).any():
                raise ValueError(f'clearance must be one number per waypoint ({len(self.path)}), got '
                                 f'{len(self.clearance)} values')
        self.final_yaw = final_yaw
        self.state = 'follow'
        self._set_path(self.path)
        self._handover = handover  # decided at the first sample
        self.continued = False  # this path continued the previous one's motion
        self.blend_v = 0.0  # m/s kept from the previous path while blending
        self._last_cmd = None

    def _set_path(self, path):
        self.path = path
        self.cumulative = polyline.cumulative_length(self.path)
        self.corners = corner_indices(self.path, self.params.corner_angle_rad)
        self._segment = 0  # monotone projection window start
        p = self.params
        self.profile = SpeedProfile(self.path, self.clearance, self._top_speed(), p.profile_accel_mps2,
                                    self._stop_angle(), p.clearance_v_min, p.clearance_fast_m,
                                    p.profile_v_floor) if p.speed_profile else None

    @property
    def done(self):
        return self.state == 'done'

    def handover(self):
        """The motion to hand to the next path's controller (Handover), or None when this one is not driving."""
        if self.state != 'follow' or self._last_cmd is None:
            return None
        return self._last_cmd

    def join(self, x, y, yaw):
        """(arc length of the path point nearest the robot, offset to it, bearing of the path ahead minus yaw) for
        a robot at (x, y, yaw), searching the path's first stretch only (a replan starts near the robot)."""
        if len(self.path) == 1:
            dx, dy = self.path[0, 0] - x, self.path[0, 1] - y
            return 0.0, math.hypot(dx, dy), polyline.wrap_angle(math.atan2(dy, dx) - yaw)
        reach = math.hypot(x - self.path[0, 0], y - self.path[0, 1]) + self.params.continue_distance_m
        last = int(min(len(self.path) - 2, max(0, self.cumulative.searchsorted(reach, side='right') - 1)))
        offset, _, _, arc, _ = polyline.project(self.path, (x, y), 0, last)
        ahead = min(float(self.cumulative[-1]), arc + self.params.continue_distance_m)
        px, py = self._point_at(ahead)
        if math.hypot(px - x, py - y) < 1e-6:
            bearing = yaw
        else:
            bearing = math.atan2(py - y, px - x)
        return float(arc), float(offset), polyline.wrap_angle(bearing - yaw)

    def continues(self, pose, handover, time):
        """True when this path continues the motion `handover` describes for a robot at `pose` at `time`."""
        p = self.params
        if handover is None or p.sharp_turn_rad <= 0.0 or len(self.path) < 2:
            return False
        if handover.v <= 0.0 or not 0.0 <= time - handover.time <= HANDOVER_MAX_AGE_S:
            return False
        _, offset, angle = self.join(*pose)
        return offset <= p.continue_distance_m and abs(angle) <= p.sharp_turn_rad

    def _point_at(self, arc):
        """The path's point at arc length `arc` (clamped to the path)."""
        return polyline.point_at(self.path, self.cumulative, arc)

    def _cut(self, arc):
        """Start the path at arc length `arc` (its point there, then the vertices beyond it)."""
        keep = self.cumulative > arc + 1e-6
        if self.clearance is not None:
            first = int(np.argmax(keep)) - 1 if keep.any() else len(self.path) - 1
            self.clearance = np.concatenate([[self.clearance[max(first, 0)]], self.clearance[keep]])
        self._set_path(np.vstack([self._point_at(arc), self.path[keep]]))

    def compute(self, pose, time, odom_pose=None):
        """Command for the robot pose (x, y, yaw) at `time` (s). `odom_pose`, the same instant's pose in the odom
        frame (smooth, drifting), when given lets a law take rates from the odometry's motion instead of
        differentiating the localisation, whose corrections jump."""
        x, y, yaw = (float(v) for v in pose)
        if self._handover is not None:
            handover, self._handover = self._handover, None
            if self.continues((x, y, yaw), handover, float(time)):
                self._cut(self.join(x, y, yaw)[0])
                self.continued = True
                self.blend_v = min(handover.v, self.robot.max_wheel_speed * self.robot.wheel_radius)
                self._continue(x, y, yaw, float(time))
        if self.state == 'follow':
            wheels, finished = self._follow(x, y, yaw, float(time), odom_pose)
            if finished:
                self.state = 'done' if self.final_yaw is None else 'turn'
        if self.state == 'turn':
            err = polyline.wrap_angle(self.final_yaw - yaw)
            if abs(err) <= self.params.yaw_tolerance_rad:
                self.state = 'done'
            else:
                wheels = twist_to_wheels(0.0, self._turn_rate(err), self.robot.wheel_radius, self.robot.wheel_track)
        if self.state == 'done':
            wheels = (0.0, 0.0)
        wheel_left, wheel_right = self._saturate(*wheels)
        v, omega = wheels_to_twist(wheel_left, wheel_right, self.robot.wheel_radius, self.robot.wheel_track)
        cte, remaining, ahead = self._tracking(x, y)
        self._last_cmd = Handover(v=v, omega=omega, time=float(time))
        yaw_left = 0.0 if self.final_yaw is None or self.state == 'done' else abs(
            polyline.wrap_angle(self.final_yaw - yaw))
        return Command(v=v, omega=omega, wheel_left=wheel_left, wheel_right=wheel_right, state=self.state,
                       target_index=self._target_index(), distance_remaining=remaining, cross_track_error=cte,
                       straight_ahead_m=ahead, progress=remaining + 0.2 * yaw_left)

    # For subclasses ----------------------------------------------------------------------------------------------
    def _follow(self, x, y, yaw, time, odom_pose=None):
        """((wheel_left, wheel_right) in rad/s, finished) for the path-following phase."""
        raise NotImplementedError

    def _target_index(self):
        return self._segment

    def _continue(self, x, y, yaw, time):
        """Called once, at the first sample, when this path continues the previous one's motion (after the cut)."""

    def _top_speed(self):
        """The law's top forward speed (m/s), the speed profile's ceiling."""
        raise NotImplementedError

    def _stop_angle(self):
        """A vertex turning more than this (rad) is one the law turns in place at: the profile stops there."""
        raise NotImplementedError

    def _turn_rate(self, err):
        p = self.params
        rate = min(p.max_turn_rate, max(p.min_turn_rate, p.turn_gain * abs(err)))
        return math.copysign(rate, err)

    # Helpers -----------------------------------------------------------------------------------------------------
    def _saturate(self, wheel_left, wheel_right):
        """Scale both wheel speeds down together (same curvature) when one exceeds the motors' limit."""
        top = max(abs(wheel_left), abs(wheel_right))
        limit = self.robot.max_wheel_speed
        if top > limit:
            return wheel_left * limit / top, wheel_right * limit / top
        return wheel_left, wheel_right

    def _project(self, x, y, last_segment=None):
        """Monotone projection onto the path from the current window; advances the window."""
        if len(self.path) == 1:
            return polyline.project(self.path, (x, y))
        next_corner = next((c for c in self.corners if c > self._segment), len(self.path) - 1)
        last = next_corner if last_segment is None else last_segment
        result = polyline.project(self.path, (x, y), self._segment, last)
        self._segment = result[2]
        return result

    def _tracking(self, x, y):
        """(cross-track error, distance remaining, distance to the next corner) at (x, y)."""
        if self.state == 'done' or len(self.path) == 1:
            d = float(math.hypot(x - self.path[-1, 0], y - self.path[-1, 1]))
            return d, (0.0 if self.state == 'done' else d), d
        dist, _, seg, arc, _ = self._project(x, y)
        remaining = float(self.cumulative[-1] - arc)
        corner = next((c for c in self.corners if c > seg), len(self.path) - 1)
        return dist, remaining, float(self.cumulative[corner] - arc)
