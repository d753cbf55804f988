# SPDX-License-Identifier: BSD-3-Clause
"""Conversions shared by planner_node, follower_node and goto: planar poses from tf and messages, Path messages,
parameters read into the cores' dataclasses."""
import dataclasses
import math

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from alandr.figures.geometry import yaw_from_quaternion


class PoseUnavailable(Exception):
    """No transform between two frames (yet)."""


def quaternion_is_valid(q):
    return abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) < 0.1


def set_yaw(q, yaw):
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def planar_transform(buffer, target, source, timeout_s):
    """(tx, ty, tyaw) of source in target from tf (latest), raising PoseUnavailable with the tf error."""
    try:
        t = buffer.lookup_transform(target, source, rospy.Time(0), rospy.Duration(timeout_s))
    except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException,
            tf2_ros.TransformException) as err:
        raise PoseUnavailable(f'no transform {target} <- {source}: {err}') from err
    tr = t.transform.translation
    return tr.x, tr.y, yaw_from_quaternion(t.transform.rotation)


def compose(frame, x, y, yaw):
    """Pose (x, y, yaw) given in a frame, expressed in the parent through frame = (tx, ty, tyaw)."""
    tx, ty, tyaw = frame
    c, s = math.cos(tyaw), math.sin(tyaw)
    return tx + c * x - s * y, ty + s * x + c * y, tyaw + yaw


def robot_pose(buffer, global_frame, robot_frame, timeout_s):
    """(x, y, yaw) of robot_frame in global_frame."""
    return planar_transform(buffer, global_frame, robot_frame, timeout_s)


def pose_in(buffer, pose_stamped, target, timeout_s):
    """(x, y, yaw) of a PoseStamped in the target frame; an empty frame_id means target. The yaw is None when the
    orientation is not a unit quaternion (e.g. all zeros: no orientation given)."""
    p = pose_stamped.pose
    yaw = yaw_from_quaternion(p.orientation) if quaternion_is_valid(p.orientation) else None
    frame = pose_stamped.header.frame_id.lstrip('/') or target
    if frame == target:
        return p.position.x, p.position.y, yaw
    t = planar_transform(buffer, target, frame, timeout_s)
    x, y, _ = compose(t, p.position.x, p.position.y, 0.0)
    return x, y, (None if yaw is None else math.atan2(math.sin(yaw + t[2]), math.cos(yaw + t[2])))


def path_message(points, frame, stamp, final_yaw=None, headings=None):
    """nav_msgs/Path through points ((N, 2)); each pose faces the next point (or `headings[i]`), the last one
    final_yaw when given."""
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    points = np.asarray(points, dtype=float)
    n = len(points)
    for i, (x, y) in enumerate(points):
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        if headings is not None:
            yaw = headings[i]
        elif i + 1 < n:
            yaw = math.atan2(points[i + 1, 1] - y, points[i + 1, 0] - x)
        elif n > 1:
            yaw = math.atan2(y - points[i - 1, 1], x - points[i - 1, 0])
        else:
            yaw = 0.0
        if i == n - 1 and final_yaw is not None:
            yaw = final_yaw
        set_yaw(pose.pose.orientation, yaw)
        msg.poses.append(pose)
    return msg


def read_params(obj, prefix='', name_prefix=''):
    """Fill a parameter dataclass from ~<prefix><field> (default: its current value); ValueError names a bad one."""
    for f in dataclasses.fields(obj):
        default = getattr(obj, f.name)
        value = rospy.get_param('~' + prefix + f.name, default)
        if default is not None and value is not None:
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise ValueError(f'parameter ~{prefix}{f.name} must be true or false, got {value!r}')
            elif isinstance(default, (int, float)):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f'parameter ~{prefix}{f.name} must be a number, got {value!r}')
                value = type(default)(value) if isinstance(default, float) or float(value).is_integer() else value
            elif isinstance(default, str) and not isinstance(value, str):
                raise ValueError(f'parameter ~{prefix}{f.name} must be a string, got {value!r}')
        setattr(obj, f.name, value)
    return obj
