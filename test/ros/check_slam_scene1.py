#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/slam_scene1.test (issue 3).

While the route driver drives the robot (start pose with non-zero yaw), every ~sample_period s of /ground_truth the
SLAM pose composed through tf world -> map -> odom -> base_link at the same stamp is compared with ground truth;
at the end the route must be at least ~min_route_m long, the pose error at most ~max_position_error (m) and
~max_yaw_error_deg, and at least ~min_surface_fraction of the occupied cells of /dynamic_map must lie within
~surface_cells cells of a wall or obstacle surface of ~world (alandr.mapping.map_files.surface_distance).
"""
import math
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetMap
from std_msgs.msg import Bool

from alandr.mapping.map_files import surface_distance
from alandr.sim.world import load_world


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class SlamScene1(unittest.TestCase):
    def setUp(self):
        self.world = load_world(rospy.get_param('~world'))
        self.max_pos = float(rospy.get_param('~max_position_error', 0.05))
        self.max_yaw = math.radians(float(rospy.get_param('~max_yaw_error_deg', 2.0)))
        self.min_route = float(rospy.get_param('~min_route_m', 15.0))
        self.min_frac = float(rospy.get_param('~min_surface_fraction', 0.95))
        self.surface_cells = float(rospy.get_param('~surface_cells', 2.0))
        self.timeout = float(rospy.get_param('~timeout', 150.0))
        self.sample_period = float(rospy.get_param('~sample_period', 0.2))
        self.buf = tf2_ros.Buffer(rospy.Duration(60.0))
        self.listener = tf2_ros.TransformListener(self.buf)
        self.lock = threading.Lock()
        self.pending = []
        self.last_sample = None
        self.last_xy = None
        self.route = 0.0
        self.done = False
        rospy.Subscriber('ground_truth', Odometry, self.on_truth, queue_size=100)
        rospy.Subscriber('route_driver/done', Bool, self.on_done, queue_size=1)

    def on_truth(self, msg):
        p = msg.pose.pose
        with self.lock:
            if self.last_xy is not None:
                self.route += math.hypot(p.position.x - self.last_xy[0], p.position.y - self.last_xy[1])
            self.last_xy = (p.position.x, p.position.y)
            t = msg.header.stamp
            if self.last_sample is None or (t - self.last_sample).to_sec() >= self.sample_period:
                self.last_sample = t
                self.pending.append((t, p.position.x, p.position.y, yaw_of(p.orientation)))

    def on_done(self, msg):
        self.done = self.done or msg.data

    def evaluate_pending(self, errors, final=False):
        with self.lock:
            batch, self.pending = self.pending, []
        keep = []
        for t, x, y, yaw in batch:
            try:
                tr = self.buf.lookup_transform('world', 'base_link', t)
            except (tf2_ros.ExtrapolationException, tf2_ros.LookupException, tf2_ros.ConnectivityException) as e:
                if not final and (rospy.Time.now() - t).to_sec() < 2.0:
                    keep.append((t, x, y, yaw))  # SLAM's map -> odom for this stamp may not be out yet
                else:
                    errors['missing'] += 1
                    errors['last_missing'] = str(e)
                continue
            ex = tr.transform.translation.x - x
            ey = tr.transform.translation.y - y
            dyaw = yaw_of(tr.transform.rotation) - yaw
            eyaw = math.atan2(math.sin(dyaw), math.cos(dyaw))
            errors['n'] += 1
            pe = math.hypot(ex, ey)
            if pe > errors['pos'][0]:
                errors['pos'] = (pe, t.to_sec(), x, y)
            errors['yaw'] = max(errors['yaw'], abs(eyaw))
        with self.lock:
            self.pending = keep + self.pending

    def test_slam_tracks_ground_truth_and_maps_real_surfaces(self):
        errors = {'n': 0, 'pos': (0.0, 0.0, 0.0, 0.0), 'yaw': 0.0, 'missing': 0, 'last_missing': ''}
        deadline = rospy.Time.now() + rospy.Duration(self.timeout)
        rate = rospy.Rate(5.0)
        while not rospy.is_shutdown() and not self.done:
            self.assertLess(rospy.Time.now(), deadline, 'route not done within %.0f s of sim time (route so far %.1f m)'
                            % (self.timeout, self.route))
            self.evaluate_pending(errors)
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                pass
        end = rospy.Time.now() + rospy.Duration(1.0)
        while rospy.Time.now() < end and not rospy.is_shutdown():
            self.evaluate_pending(errors)
            rospy.sleep(0.1)
        self.evaluate_pending(errors, final=True)
        summary = ('%d samples, max position error %.3f m (t=%.1f at %.2f, %.2f), max yaw error %.2f deg, route '
                   '%.1f m, %d samples without tf (%s)' % (errors['n'], errors['pos'][0], errors['pos'][1],
                                                           errors['pos'][2], errors['pos'][3],
                                                           math.degrees(errors['yaw']), self.route,
                                                           errors['missing'], errors['last_missing']))
        rospy.loginfo('check_slam_scene1: ' + summary)
        self.assertGreaterEqual(self.route, self.min_route, summary)
        self.assertGreater(errors['n'], 50, summary)
        self.assertLessEqual(errors['missing'], max(3, errors['n'] // 50), summary)
        self.assertLessEqual(errors['pos'][0], self.max_pos, summary)
        self.assertLessEqual(errors['yaw'], self.max_yaw, summary)

        rospy.wait_for_service('dynamic_map', timeout=10.0)
        grid = rospy.ServiceProxy('dynamic_map', GetMap)().map
        tr = self.buf.lookup_transform('world', grid.header.frame_id, rospy.Time(0), rospy.Duration(2.0))
        data = np.array(grid.data, dtype=np.int16).reshape(grid.info.height, grid.info.width)
        iy, ix = np.nonzero(data >= 50)
        self.assertGreater(len(ix), 100, 'map has only %d occupied cells' % len(ix))
        res = grid.info.resolution
        mx = grid.info.origin.position.x + (ix + 0.5) * res
        my = grid.info.origin.position.y + (iy + 0.5) * res
        c, s = math.cos(yaw_of(tr.transform.rotation)), math.sin(yaw_of(tr.transform.rotation))
        wx = tr.transform.translation.x + c * mx - s * my
        wy = tr.transform.translation.y + s * mx + c * my
        d = surface_distance(self.world, wx, wy)
        frac = float(np.mean(d <= self.surface_cells * res))
        msg = ('%d occupied cells, %.1f %% within %.0f cells of a surface (median distance %.3f m, 99th %.3f m)'
               % (len(d), 100 * frac, self.surface_cells, float(np.median(d)), float(np.percentile(d, 99))))
        rospy.loginfo('check_slam_scene1: ' + msg)
        self.assertGreaterEqual(frac, self.min_frac, msg)


if __name__ == '__main__':
    rospy.init_node('check_slam_scene1')
    rostest.rosrun('alandr', 'check_slam_scene1', SlamScene1, sys.argv)
