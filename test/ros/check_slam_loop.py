#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/slam_loop.test (issue 17): the live slam_node closes a loop.

While the route driver drives one lap of worlds/ring.yaml and part of the first corridor again, the SLAM pose
(world -> map -> odom -> base_link) is compared with /ground_truth every ~sample_period s. slam_node logs each loop
closure ("N loop closure(s) at scan ..."); the first one's stamp splits the samples. Must hold: the route done, a
closure logged, every sample within ~max_position_error (a false closure folds the map by metres), the mean error of
the samples from 2 s after the closure on at most ~max_error_after_closure and, when the mean over the 20 s before it
exceeds ~min_drift, at most ~max_ratio_after_closure of that (map -> odom corrects the drift), and at least
~min_surface_fraction of the occupied cells of /dynamic_map within ~surface_cells cells of a surface of ~world.
"""
import sys
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log
from std_msgs.msg import Bool

from alandr.sim.world import load_world
from check_slam_common import SlamErrorSampler, map_surface_fraction


class SlamLoop(unittest.TestCase):
    def setUp(self):
        self.world = load_world(rospy.get_param('~world'))
        self.max_pos = float(rospy.get_param('~max_position_error', 0.10))
        self.max_after = float(rospy.get_param('~max_error_after_closure', 0.035))
        self.max_ratio = float(rospy.get_param('~max_ratio_after_closure', 0.6))
        self.min_drift = float(rospy.get_param('~min_drift', 0.03))
        self.min_frac = float(rospy.get_param('~min_surface_fraction', 0.95))
        self.surface_cells = float(rospy.get_param('~surface_cells', 1.0))
        self.timeout = float(rospy.get_param('~timeout', 400.0))
        self.sampler = SlamErrorSampler(float(rospy.get_param('~sample_period', 0.2)))
        self.done = False
        self.closures = []  # stamps (s of sim time) of slam_node's closure lines
        rospy.Subscriber('route_driver/done', Bool, self.on_done, queue_size=1)
        rospy.Subscriber('rosout', Log, self.on_log, queue_size=100)  # what each node logs

    def on_done(self, msg):
        self.done = self.done or msg.data

    def on_log(self, msg):
        if msg.name.endswith('slam_node') and 'loop closure(s)' in msg.msg:
            self.closures.append(msg.header.stamp.to_sec())

    def test_the_live_node_closes_the_loop_and_corrects_the_drift(self):
        s = self.sampler
        s.run_until(lambda: self.done, self.timeout)
        worst = max(s.samples, key=lambda r: r[1], default=(0.0, 0.0, 0.0, 0.0, 0.0))
        summary = ('%d samples, route %.1f m, max position error %.3f m (t=%.1f at %.2f, %.2f), %d samples without '
                   'tf, closures logged at %s' % (len(s.samples), s.route, worst[1], worst[0], worst[3], worst[4],
                                                  s.missing, ['%.1f' % t for t in self.closures]))
        rospy.loginfo('check_slam_loop: ' + summary)
        self.assertGreater(len(s.samples), 200, summary)
        self.assertLessEqual(s.missing, max(3, len(s.samples) // 50), summary)
        self.assertLessEqual(worst[1], self.max_pos, summary)
        self.assertTrue(self.closures, 'slam_node closed no loop: ' + summary)

        first = self.closures[0]
        before = [r[1] for r in s.samples if first - 20.0 <= r[0] < first]
        after = [r[1] for r in s.samples if r[0] >= first + 2.0]
        self.assertTrue(before and len(after) > 20, 'too few samples around the closure: ' + summary)
        mean_before, mean_after = sum(before) / len(before), sum(after) / len(after)
        drift = ('mean error %.3f m over the 20 s before the closure at %.1f s, %.3f m from 2 s after it (%d samples, '
                 'max %.3f m)' % (mean_before, first, mean_after, len(after), max(after)))
        rospy.loginfo('check_slam_loop: ' + drift)
        self.assertLessEqual(mean_after, self.max_after, drift)
        if mean_before > self.min_drift:
            # The front end's drift is random (odometry noise, timing): some runs reach the closure with next to none.
            self.assertLessEqual(mean_after, self.max_ratio * mean_before, drift)

        frac, msg = map_surface_fraction(s.buf, self.world, self.surface_cells)
        rospy.loginfo('check_slam_loop: ' + msg)
        self.assertGreaterEqual(frac, self.min_frac, msg)


if __name__ == '__main__':
    rospy.init_node('check_slam_loop')
    rostest.rosrun('alandr', 'check_slam_loop', SlamLoop, sys.argv)
