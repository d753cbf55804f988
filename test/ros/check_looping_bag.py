#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/localization_looping_bag.test: localizer_node fed by `rosbag play -l`, whose clock
jumps back to the bag's start at every loop, against the bag's own /ground_truth.

Parameters (private):
  ~passes (2): bag passes to watch; the test ends when the last one reaches ~end_stamp_s (70) of bag time
  ~max_error_m (0.10): every /amcl_pose of every pass, ~settle_s (5) s of bag time after the pass's start on, lies
            within this of the ground truth at its stamp
  ~min_estimates (20): estimates each pass must give after settle_s
  ~timeout_s (240): wall-clock limit of the whole watch

The bag's /tf comes in on tf_bag (remapped in the .test) and is passed on to /tf without the recorded SLAM's map ->
odom, which the localiser under test publishes itself. The localiser must say in /rosout that the clock went back
(it clears its tf buffer then) once per new pass. Waits use wall time: the bag's clock runs backwards here.
"""
import bisect
import math
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from tf2_msgs.msg import TFMessage

from waiting import wait_for


class Watch:
    """Estimates and ground truth of each bag pass (a pass starts where a stamp goes back)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.truth = [[]]  # per pass: (stamp, x, y), in stamp order
        self.estimates = [[]]  # per pass: (stamp, x, y)
        self.clock_back_logs = 0
        self.tf_pub = rospy.Publisher('/tf', TFMessage, queue_size=100)
        rospy.Subscriber('tf_bag', TFMessage, self.relay, queue_size=100)
        rospy.Subscriber('ground_truth', Odometry, self.on_truth, queue_size=100)
        rospy.Subscriber('amcl_pose', PoseWithCovarianceStamped, self.on_estimate, queue_size=100)
        rospy.Subscriber('/rosout', Log, self.on_log, queue_size=100)

    def relay(self, msg):
        kept = [t for t in msg.transforms if t.child_frame_id.lstrip('/') != 'odom']
        if kept:
            self.tf_pub.publish(TFMessage(transforms=kept))

    @staticmethod
    def append(passes, stamp, x, y):
        if passes[-1] and stamp < passes[-1][-1][0] - 1.0:
            passes.append([])
        passes[-1].append((stamp, x, y))

    def on_truth(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.append(self.truth, msg.header.stamp.to_sec(), p.x, p.y)

    def on_estimate(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.append(self.estimates, msg.header.stamp.to_sec(), p.x, p.y)

    def on_log(self, msg):
        if msg.name == '/localizer_node' and 'clock went back' in msg.msg:
            with self.lock:
                self.clock_back_logs += 1

    def truth_at(self, stamp):
        """Ground truth of the first pass at stamp (every pass plays the same messages), or None."""
        track = self.truth[0]
        i = bisect.bisect_left(track, (stamp, -math.inf, -math.inf))
        near = [track[j] for j in (i - 1, i) if 0 <= j < len(track)]
        best = min(near, key=lambda r: abs(r[0] - stamp), default=None)
        return best if best is not None and abs(best[0] - stamp) < 0.1 else None


class LoopingBag(unittest.TestCase):
    def test_every_pass_is_localised(self):
        passes = rospy.get_param('~passes', 2)
        end_stamp = rospy.get_param('~end_stamp_s', 70.0)
        max_error = rospy.get_param('~max_error_m', 0.10)
        settle = rospy.get_param('~settle_s', 5.0)
        min_estimates = rospy.get_param('~min_estimates', 20)
        watch = Watch()

        def done():
            with watch.lock:
                return len(watch.estimates) > passes or (
                    len(watch.estimates) == passes and watch.estimates[-1][-1][0] >= end_stamp)

        wait_for(done, f'{passes} passes of the bag to reach {end_stamp} s of bag time in /amcl_pose',
                 rospy.get_param('~timeout_s', 240.0), poll_s=0.1)
        with watch.lock:
            for k, pass_estimates in enumerate(watch.estimates[:passes]):
                start = pass_estimates[0][0]
                errors = []
                for stamp, x, y in pass_estimates:
                    truth = watch.truth_at(stamp)
                    if stamp >= start + settle and truth is not None:
                        errors.append((math.hypot(x - truth[1], y - truth[2]), stamp))
                rospy.loginfo('pass %d: %d estimates after %.0f s, largest error %.3f m at %.1f s', k, len(errors),
                              settle, max(errors)[0] if errors else math.nan, max(errors)[1] if errors else math.nan)
                self.assertGreaterEqual(len(errors), min_estimates, f'pass {k}: estimates with ground truth')
                worst = max(errors)
                self.assertLessEqual(worst[0], max_error, f'pass {k}: error {worst[0]:.3f} m at {worst[1]:.1f} s')
            self.assertGreaterEqual(watch.clock_back_logs, passes - 1, 'the localiser saw the clock go back')


if __name__ == '__main__':
    rospy.init_node('check_looping_bag')
    rostest.rosrun('alandr', 'check_looping_bag', LoopingBag)
