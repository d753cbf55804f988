#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/slam_tf_wait.test (issue 3): slam_node while tf is withheld.

Publishes synthetic scans of a rectangular room (frame laser, 10 Hz). For ~withhold_s no tf at all is published:
slam_node must stay up (its services answer), publish no /slam_out_pose and log at least one and at most
ceil(withhold_s / 5) + 1 tf warnings (throttled to one per 5 s; ~10 scans per second were dropped). Then the static
base_link -> laser, map -> odom (~map_odom) and odom -> base_link (~odom_base, stamped like the scans) appear: within
~timeout s the node must publish /slam_out_pose, the first one at map -> base_link from tf (use_tf_pose_start_estimate,
1 mm / 0.1 deg) and later ones within 5 cm / 2 deg of it (the robot stands still), and /dynamic_map must hold a map
with occupied cells. Then restart_mapping_with_new_pose (alandr/ResetMapping) refuses a zero quaternion and
restarts at a given pose (later poses within 5 cm / 2 deg of it). Last, /initialpose restarts at another pose, and a
scan stamped before it arrived (as one still waiting for tf after a simulator reset) is dropped: no pose with its
stamp, slam_node says so, and the scans after it keep the pose within 5 cm / 2 deg of the initial pose.
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from alandr.figures.geometry import yaw_from_quaternion
from alandr.srv import ResetMapping
from geometry_msgs.msg import Pose, PoseStamped, PoseWithCovarianceStamped, TransformStamped
from nav_msgs.srv import GetMap
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import LaserScan

ROOM = (-3.0, -2.5, 5.0, 3.0)  # x0, y0, x1, y1 (m) in map
LASER_X = 0.1  # laser ahead of base_link (m)


def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def room_ranges(laser, angles):
    """Ranges from the laser pose (x, y, yaw in map) to the walls of ROOM along each beam angle."""
    x0, y0, x1, y1 = ROOM
    out = []
    for a in angles:
        dx, dy = math.cos(laser[2] + a), math.sin(laser[2] + a)
        ts = []
        if abs(dx) > 1e-9:
            ts += [(x0 - laser[0]) / dx, (x1 - laser[0]) / dx]
        if abs(dy) > 1e-9:
            ts += [(y0 - laser[1]) / dy, (y1 - laser[1]) / dy]
        out.append(min(t for t in ts if t > 0.0))
    return out


def transform(parent, child, pose, stamp):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y = pose[0], pose[1]
    t.transform.rotation.z, t.transform.rotation.w = math.sin(pose[2] / 2.0), math.cos(pose[2] / 2.0)
    return t


class SlamTfWait(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.poses, self.pose_stamps = [], []
        self.tf_warnings = []
        self.infos = []
        self.map_odom = rospy.get_param('~map_odom', [1.0, -0.5, 0.4])
        self.odom_base = rospy.get_param('~odom_base', [0.3, 0.2, -0.1])
        self.withhold_s = rospy.get_param('~withhold_s', 6.0)
        self.timeout = rospy.get_param('~timeout', 20.0)
        self.base = compose(self.map_odom, self.odom_base)
        self.angles = [-2.0 + 0.01 * k for k in range(401)]
        self.ranges = room_ranges(compose(self.base, (LASER_X, 0.0, 0.0)), self.angles)
        self.scan_pub = rospy.Publisher('scan', LaserScan, queue_size=10)
        rospy.Subscriber('slam_out_pose', PoseStamped, self.on_pose)
        rospy.Subscriber('/rosout', Log, self.on_log)
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self.static_pub = tf2_ros.StaticTransformBroadcaster()
        self.publish_tf = False
        self.scans_sent = 0

    def on_pose(self, msg):
        with self.lock:
            self.poses.append((msg.pose.position.x, msg.pose.position.y, yaw_from_quaternion(msg.pose.orientation)))
            self.pose_stamps.append(msg.header.stamp)

    def on_log(self, msg):
        if msg.name.endswith('slam_node') and msg.level == Log.INFO:
            with self.lock:
                self.infos.append(msg.msg)
        if msg.name.endswith('slam_node') and msg.level == Log.WARN and 'tf' in msg.msg and 'odom frame' not in msg.msg:
            with self.lock:
                self.tf_warnings.append(msg.msg)

    def send_scan(self, stamp=None):
        stamp = stamp or rospy.Time.now()
        if self.publish_tf:
            self.tf_pub.sendTransform(transform('odom', 'base_link', self.odom_base, stamp))
        s = LaserScan()
        s.header.stamp = stamp
        s.header.frame_id = 'laser'
        s.angle_min, s.angle_increment = self.angles[0], 0.01
        s.angle_max = self.angles[-1]
        s.range_min, s.range_max = 0.05, 20.0
        s.ranges = self.ranges
        self.scan_pub.publish(s)
        self.scans_sent += 1

    def wait_for(self, condition, what, timeout_s):
        deadline = time.time() + timeout_s
        while time.time() < deadline and not rospy.is_shutdown():
            if condition():
                return
            self.send_scan()
            time.sleep(0.1)
        raise AssertionError(f'timed out after {timeout_s} s waiting for {what}')

    def test_tf_withheld_then_mapping(self):
        rospy.wait_for_service('dynamic_map', timeout=self.timeout)
        self.wait_for(lambda: self.scan_pub.get_num_connections() > 0, 'slam_node subscribing to scan', self.timeout)
        start = time.time()
        while time.time() - start < self.withhold_s:
            self.send_scan()
            time.sleep(0.1)
        rospy.wait_for_service('dynamic_map', timeout=2.0)  # still up and answering
        # /rosout is delivered asynchronously: give the last warning a moment (deadline, not a fixed sleep)
        self.wait_for(lambda: len(self.tf_warnings) > 0, 'a tf warning from slam_node', 5.0)
        with self.lock:
            n_warn, n_poses = len(self.tf_warnings), len(self.poses)
        self.assertEqual(n_poses, 0, 'slam_node published a pose without tf')
        self.assertGreaterEqual(self.scans_sent, 5 * self.withhold_s, 'too few scans sent while tf was withheld')
        self.assertLessEqual(n_warn, math.ceil(self.withhold_s / 5.0) + 1,
                             f'tf warnings not throttled: {self.tf_warnings}')

        stamp = rospy.Time.now()
        self.static_pub.sendTransform([transform('base_link', 'laser', (LASER_X, 0.0, 0.0), stamp),
                                       transform('map', 'odom', self.map_odom, stamp)])
        self.publish_tf = True
        self.wait_for(lambda: len(self.poses) >= 10, '10 poses on slam_out_pose after tf appeared', self.timeout)
        with self.lock:
            first, last = self.poses[0], self.poses[-1]
        self.assertAlmostEqual(first[0], self.base[0], delta=1e-3, msg=f'first pose {first} vs tf {self.base}')
        self.assertAlmostEqual(first[1], self.base[1], delta=1e-3, msg=f'first pose {first} vs tf {self.base}')
        self.assertLess(abs(math.remainder(first[2] - self.base[2], 2 * math.pi)), math.radians(0.1))
        self.assertLess(math.hypot(last[0] - self.base[0], last[1] - self.base[1]), 0.05, f'pose drifted: {last}')
        self.assertLess(abs(math.remainder(last[2] - self.base[2], 2 * math.pi)), math.radians(2.0))
        grid = rospy.ServiceProxy('dynamic_map', GetMap)().map
        occupied = sum(1 for v in grid.data if v == 100)
        self.assertGreater(occupied, 50, 'the map has (almost) no occupied cells')

        # restart_mapping_with_new_pose (hector's ResetMapping): a zero quaternion is refused, a pose is taken.
        restart = rospy.ServiceProxy('restart_mapping_with_new_pose', ResetMapping)
        with self.assertRaises(rospy.ServiceException):
            restart(Pose())
        want = (2.0, 1.0, 0.5)
        p = Pose()
        p.position.x, p.position.y = want[0], want[1]
        p.orientation.z, p.orientation.w = math.sin(want[2] / 2.0), math.cos(want[2] / 2.0)
        restart(p)
        with self.lock:
            n0 = len(self.poses)
        self.wait_for(lambda: len(self.poses) >= n0 + 10, '10 poses after restart_mapping_with_new_pose', self.timeout)
        with self.lock:
            last = self.poses[-1]
        self.assertLess(math.hypot(last[0] - want[0], last[1] - want[1]), 0.05, f'pose after restart: {last}')
        self.assertLess(abs(math.remainder(last[2] - want[2], 2 * math.pi)), math.radians(2.0))

        # /initialpose: the scan stamped before it arrived shows the robot before the restart and is dropped.
        early = rospy.Time.now()
        self.tf_pub.sendTransform(transform('odom', 'base_link', self.odom_base, early))
        time.sleep(0.2)
        want = (-1.0, 0.5, -0.3)
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id, msg.header.stamp = 'map', rospy.Time.now()
        msg.pose.pose.position.x, msg.pose.pose.position.y = want[0], want[1]
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(want[2] / 2.0), math.cos(want[2] / 2.0)
        rospy.Publisher('initialpose', PoseWithCovarianceStamped, queue_size=1, latch=True).publish(msg)
        self.wait_until(lambda: any('initialpose received' in m for m in self.infos), 'slam_node taking initialpose')
        self.send_scan(early)
        self.wait_until(lambda: early in self.pose_stamps or any('before the restart' in m for m in self.infos),
                        'slam_node dropping or using the early scan')
        with self.lock:
            n0 = len(self.poses)
        self.wait_for(lambda: len(self.poses) >= n0 + 10, '10 poses after initialpose', self.timeout)
        with self.lock:
            last, stamps = self.poses[-1], list(self.pose_stamps)
        self.assertFalse(early in stamps, 'slam_node used a scan stamped before the initial pose arrived')
        self.assertLess(math.hypot(last[0] - want[0], last[1] - want[1]), 0.05, f'pose after initialpose: {last}')
        self.assertLess(abs(math.remainder(last[2] - want[2], 2 * math.pi)), math.radians(2.0))

    def wait_until(self, condition, what):
        """Like wait_for, without sending scans."""
        deadline = time.time() + self.timeout
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if condition():
                    return
            time.sleep(0.05)
        raise AssertionError(f'timed out after {self.timeout} s waiting for {what}')


if __name__ == '__main__':
    rospy.init_node('check_slam_tf_wait')
    rostest.rosrun('alandr', 'slam_tf_wait', SlamTfWait, sys.argv)
