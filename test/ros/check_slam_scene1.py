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
import unittest

import rospy
import rostest
from std_msgs.msg import Bool

from alandr.sim.world import load_world
from check_slam_common import SlamErrorSampler, map_surface_fraction


class SlamScene1(unittest.TestCase):
    def setUp(self):
        self.world = load_world(rospy.get_param('~world'))
        self.max_pos = float(rospy.get_param('~max_position_error', 0.05))
        self.max_yaw = math.radians(float(rospy.get_param('~max_yaw_error_deg', 2.0)))
        self.min_route = float(rospy.get_param('~min_route_m', 15.0))
        self.min_frac = float(rospy.get_param('~min_surface_fraction', 0.95))
        self.surface_cells = float(rospy.get_param('~surface_cells', 2.0))
        self.timeout = float(rospy.get_param('~timeout', 150.0))
        self.sampler = SlamErrorSampler(float(rospy.get_param('~sample_period', 0.2)))
        self.done = False
        rospy.Subscriber('route_driver/done', Bool, self.on_done, queue_size=1)

    def on_done(self, msg):
        self.done = self.done or msg.data

    def test_slam_tracks_ground_truth_and_maps_real_surfaces(self):
        s = self.sampler
        s.run_until(lambda: self.done, self.timeout)
        worst = max(s.samples, key=lambda r: r[1], default=(0.0, 0.0, 0.0, 0.0, 0.0))
        max_yaw = max((r[2] for r in s.samples), default=0.0)
        summary = ('%d samples, max position error %.3f m (t=%.1f at %.2f, %.2f), max yaw error %.2f deg, route '
                   '%.1f m, %d samples without tf (%s)' % (len(s.samples), worst[1], worst[0], worst[3], worst[4],
                                                           math.degrees(max_yaw), s.route, s.missing, s.last_missing))
        rospy.loginfo('check_slam_scene1: ' + summary)
        self.assertGreaterEqual(s.route, self.min_route, summary)
        self.assertGreater(len(s.samples), 50, summary)
        self.assertLessEqual(s.missing, max(3, len(s.samples) // 50), summary)
        self.assertLessEqual(worst[1], self.max_pos, summary)
        self.assertLessEqual(max_yaw, self.max_yaw, summary)

        frac, msg = map_surface_fraction(s.buf, self.world, self.surface_cells)
        rospy.loginfo('check_slam_scene1: ' + msg)
        self.assertGreaterEqual(frac, self.min_frac, msg)


if __name__ == '__main__':
    rospy.init_node('check_slam_scene1')
    rostest.rosrun('alandr', 'check_slam_scene1', SlamScene1, sys.argv)
