#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/navigate_*.test: a goal in `world`, behind an obstacle, reached with SLAM poses.

Parameters (private, set with <param> in the .test file):
  ~goal_x, ~goal_y (m), ~goal_frame (default world): the goal; ~goal_yaw (rad) optional
  ~world: world file, to check that the straight line from the start to the goal crosses an obstacle
  ~tolerance_m (0.10): final ground-truth distance to the goal; ~min_distance_m (4.0): start-to-goal distance
  ~min_start_yaw (0.1): |start yaw| at least this (a start pose with non-zero yaw)
  ~wall_x, ~wall_y: a goal inside a wall (in ~goal_frame) that must be refused
  ~timeout_s (240): ROS-time budget of the navigation; ~report_file: JSON summary written there when set
Ground truth (/ground_truth) and /sim/collisions are read for evaluation only; the stack under test uses tf.
"""
import json
import math
import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from std_msgs.msg import UInt32

from alandr.figures.geometry import yaw_from_quaternion
from alandr.msg import NavigateAction, NavigateGoal
from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.planning import polyline
from alandr.sim.world import Box, load_world
from waiting import wait_for

WALL_DEADLINE_S = 90.0  # wall seconds to wait for the stack to come up


def line_crosses_obstacle(world, a, b, step=0.01):
    """Name of the first obstacle (box or cylinder, walls and table included) the segment a-b passes through."""
    n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / step))
    pts = np.linspace(a, b, n)
    for o in world.static_boxes() + world.static_cylinders():
        if isinstance(o, Box):
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            lx = c * (pts[:, 0] - o.x) + s * (pts[:, 1] - o.y)
            ly = -s * (pts[:, 0] - o.x) + c * (pts[:, 1] - o.y)
            if ((np.abs(lx) <= o.size[0] / 2) & (np.abs(ly) <= o.size[1] / 2)).any():
                return o.name or 'box'
        elif (np.hypot(pts[:, 0] - o.x, pts[:, 1] - o.y) <= o.radius).any():
            return o.name or 'cylinder'
    return None


class NavigateTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_navigate')
        cls.lock = threading.Lock()
        cls.truth = None
        cls.collisions = None
        cls.plan = None
        cls.have_map = False
        cls.track = []  # (ground-truth x, y in world, plan points in world)
        cls.recording = False
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        rospy.Subscriber('ground_truth', Odometry, cls.on_truth, queue_size=10)
        rospy.Subscriber('sim/collisions', UInt32, cls.on_collisions, queue_size=10)
        rospy.Subscriber('plan', Path, cls.on_plan, queue_size=10)
        rospy.Subscriber('map', OccupancyGrid, cls.on_map, queue_size=1)
        cls.client = GoalClient('navigate', NavigateAction)
        cls.frame = rospy.get_param('~goal_frame', 'world')

    @classmethod
    def on_truth(cls, msg):
        p = msg.pose.pose
        with cls.lock:
            cls.truth = (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))
            if cls.recording and cls.plan is not None:
                cls.track.append((cls.truth[0], cls.truth[1], cls.plan))

    @classmethod
    def on_map(cls, msg):
        cls.have_map = True

    @classmethod
    def on_collisions(cls, msg):
        with cls.lock:
            cls.collisions = msg.data

    @classmethod
    def on_plan(cls, msg):
        try:
            t = nav_common.planar_transform(cls.buffer, 'world', msg.header.frame_id, 2.0)
        except nav_common.PoseUnavailable as err:
            rospy.logwarn('check_navigate: plan not in world: %s', err)
            return
        pts = np.array([nav_common.compose(t, p.pose.position.x, p.pose.position.y, 0.0)[:2] for p in msg.poses])
        with cls.lock:
            cls.plan = pts

    def target(self, x, y, yaw=None):
        msg = PoseStamped()
        msg.header.frame_id = self.frame
        msg.pose.position.x, msg.pose.position.y = x, y
        if yaw is None:
            msg.pose.orientation.w = 0.0
        else:
            nav_common.set_yaw(msg.pose.orientation, yaw)
        return msg

    def navigate(self, x, y, yaw=None, timeout_s=240.0):
        """(success, reason) of a navigate goal; fails the test when no result comes in time."""
        self.client.send_goal(NavigateGoal(target=self.target(x, y, yaw)))
        end_wall = time.time() + timeout_s  # sim time runs at least as fast as wall time here
        while time.time() < end_wall and not rospy.is_shutdown():
            if self.client.wait_for_result(rospy.Duration(0.5)):
                result = self.client.get_result()
                return (result.success, result.reason) if result is not None else (False, 'no result')
        self.client.cancel_goal()
        self.fail(f'navigate to ({x:.2f}, {y:.2f}) gave no result within {timeout_s:.0f} s')

    def test_1_goal_behind_obstacle_reached(self):
        wait_for(lambda: self.truth is not None and self.collisions is not None, '/ground_truth and /sim/collisions',
                 WALL_DEADLINE_S)
        self.assertTrue(self.client.wait_for_server(rospy.Duration(WALL_DEADLINE_S)), 'no navigate action server')
        wait_for(lambda: self.buffer.can_transform(self.frame, 'base_link', rospy.Time(0)),
                 f'tf {self.frame} -> base_link', WALL_DEADLINE_S)
        wait_for(lambda: self.have_map, 'the first map on /map', WALL_DEADLINE_S)
        time.sleep(0.5)  # planner_node gets the same latched message
        gx, gy = rospy.get_param('~goal_x'), rospy.get_param('~goal_y')
        gyaw = rospy.get_param('~goal_yaw', None)
        with self.lock:
            start = self.truth
        world = load_world(rospy.get_param('~world'))
        self.assertGreaterEqual(abs(start[2]), rospy.get_param('~min_start_yaw', 0.1), f'start yaw {start[2]:.3f}')
        distance = math.hypot(gx - start[0], gy - start[1])
        self.assertGreaterEqual(distance, rospy.get_param('~min_distance_m', 4.0))
        blocker = line_crosses_obstacle(world, start[:2], (gx, gy))
        self.assertIsNotNone(blocker, 'the goal must lie behind an obstacle (the straight line is blocked)')
        with self.lock:
            self.track.clear()
            type(self).recording = True
        t0 = rospy.get_time()
        success, reason = self.navigate(gx, gy, gyaw, rospy.get_param('~timeout_s', 240.0))
        try:
            est = nav_common.planar_transform(self.buffer, 'world', 'base_link', 1.0)
        except nav_common.PoseUnavailable:
            est = (math.nan, math.nan, math.nan)
        with self.lock:
            type(self).recording = False
            end = self.truth
            collisions = self.collisions
            track = list(self.track)
        self.assertTrue(success, f'navigate failed: {reason}')
        error = math.hypot(end[0] - gx, end[1] - gy)
        cte = np.array([polyline.distance_to_polyline(plan, (x, y)) for x, y, plan in track])
        summary = {'controller': rospy.get_param('~controller', ''), 'start': start, 'goal': [gx, gy],
                   'behind': blocker, 'distance_m': distance, 'final_error_m': error, 'collisions': collisions,
                   'localization_error_m': math.hypot(est[0] - end[0], est[1] - end[1]),
                   'localization_yaw_error_rad': polyline.wrap_angle(est[2] - end[2]),
                   'duration_s': rospy.get_time() - t0, 'cross_track_mean_m': float(cte.mean()) if len(cte) else None,
                   'cross_track_max_m': float(cte.max()) if len(cte) else None, 'samples': len(cte)}
        print('check_navigate: ' + json.dumps(summary), flush=True)
        rospy.loginfo('check_navigate: %s', json.dumps(summary))
        report = rospy.get_param('~report_file', '')
        if report:
            os.makedirs(os.path.dirname(report) or '.', exist_ok=True)
            with open(report, 'w') as f:
                json.dump(summary, f, indent=1)
        self.assertLessEqual(error, rospy.get_param('~tolerance_m', 0.10), f'final ground-truth error {error:.3f} m')
        self.assertEqual(collisions, 0, f'{collisions} collision contacts counted by the simulator')
        if gyaw is not None:
            self.assertLess(abs(polyline.wrap_angle(end[2] - gyaw)), 0.1, f'final yaw {end[2]:.3f}')

    def test_2_goal_in_wall_refused(self):
        self.assertTrue(self.client.wait_for_server(rospy.Duration(WALL_DEADLINE_S)), 'no navigate action server')
        with self.lock:
            before = self.truth
        success, reason = self.navigate(rospy.get_param('~wall_x'), rospy.get_param('~wall_y'), timeout_s=60.0)
        self.assertFalse(success, 'a goal inside a wall was accepted')
        self.assertTrue(reason.startswith(('goal_in_obstacle', 'goal_in_unknown')), f'reason: {reason}')
        with self.lock:
            after = self.truth
        self.assertLess(math.hypot(after[0] - before[0], after[1] - before[1]), 0.02, 'the robot moved')


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_navigate', NavigateTest, sys.argv)
