#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/localization_*.test: localizer_node on a saved map of scene1, against ground truth.

Parameters (private, set with <param> in the .test file):
  ~mode: tracking | global | kidnap
  ~start_x, ~start_y, ~start_yaw: the robot's start pose in world (= the map frame of test/data/scene1_world_map)
  tracking: ~duration_s (60) of driving; every /amcl_pose within ~max_error_m (0.05) and ~max_yaw_error_deg (2);
            ~report_file: when set, one line per estimate (t, estimate x y yaw, truth x y yaw, errors m deg)
  global:   ~trials (10) calls of /global_localization, each followed by ~trial_s (30) s of driving; at least
            ~min_converged (9) end within ~converged_m (0.10) of ground truth. With ~from_start (true) every trial
            starts at ~start_x/_y/_yaw (the robot is teleported back there first), like runs with ten seeds;
            false chains the trials along the loop, each starting where the last one ended
  kidnap:   after ~kidnap_after_s (10) s the robot is teleported (sim/set_robot_pose) to ~kidnap_x/_y/_yaw; the
            estimate must be back within ~converged_m within ~recover_s (60) s of driving
  stale_scans: a second publisher on scan sends every ~stale_every (3)-th simulated scan again stamped ~stale_s (2)
            s earlier, for ~duration_s (20) of driving: the localiser drops them (it logs the throttled "stale"
            warning), never clears its tf buffer (no "clear" in its /rosout), and every /amcl_pose stays within
            ~max_error_m (0.05); at least ~min_estimates (20) of them
The test drives the robot with a waypoint follower on /ground_truth, so that the drive does not depend on the
localiser under test; the localiser itself sees only /scan, tf and its map. Every wait has a wall-clock deadline.
"""
import bisect
import math
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty

from alandr.figures.geometry import yaw_from_quaternion
from alandr.srv import SetRobotPose
from waiting import wait_for

WALL_STARTUP_S = 60.0
# A loop in the free west part of scene1 (world frame), clear of the sofa, plant, desk and walls by >= 0.45 m.
LOOP = [(-2.5, -0.6), (-2.7, 1.2), (-3.4, 0.4), (-3.4, -1.9), (-2.5, -2.3)]


def angle_diff(a, b):
    return math.atan2(math.sin(a - b), math.cos(a - b))


class GroundTruth:
    """Ground-truth poses by sim time, interpolated."""

    def __init__(self):
        self.lock = threading.Lock()
        self.stamps, self.poses = [], []
        rospy.Subscriber('ground_truth', Odometry, self.callback, queue_size=100)

    def callback(self, msg):
        p = msg.pose.pose
        with self.lock:
            t = msg.header.stamp.to_sec()
            if self.stamps and t < self.stamps[-1]:
                return
            self.stamps.append(t)
            self.poses.append((p.position.x, p.position.y, yaw_from_quaternion(p.orientation)))

    def latest(self):
        with self.lock:
            return self.poses[-1] if self.poses else None

    def at(self, t):
        with self.lock:
            i = bisect.bisect_left(self.stamps, t)
            if i == 0 or i >= len(self.stamps):
                return None
            t0, t1 = self.stamps[i - 1], self.stamps[i]
            if t1 - t0 > 0.1:
                return None
            a, b = self.poses[i - 1], self.poses[i]
            f = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
            return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * angle_diff(b[2], a[2]))


class Driver:
    """Follows LOOP on ground truth at 10 Hz of sim time (test harness only)."""

    def __init__(self, truth):
        self.truth = truth
        self.pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.index = 0
        self.enabled = True
        rospy.Timer(rospy.Duration(0.1), self.step)

    def nearest(self):
        pose = self.truth.latest()
        if pose is not None:
            self.index = min(range(len(LOOP)), key=lambda i: math.hypot(LOOP[i][0] - pose[0], LOOP[i][1] - pose[1]))

    def step(self, _event):
        pose = self.truth.latest()
        if pose is None or not self.enabled:
            return
        goal = LOOP[self.index]
        if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) < 0.15:
            self.index = (self.index + 1) % len(LOOP)
            goal = LOOP[self.index]
        err = angle_diff(math.atan2(goal[1] - pose[1], goal[0] - pose[0]), pose[2])
        cmd = Twist()
        cmd.angular.z = max(-0.8, min(0.8, 1.5 * err))
        cmd.linear.x = 0.3 if abs(err) < 0.4 else 0.0
        self.pub.publish(cmd)


class Estimates:
    def __init__(self):
        self.lock = threading.Lock()
        self.msgs = []
        rospy.Subscriber('amcl_pose', PoseWithCovarianceStamped, self.callback, queue_size=100)

    def callback(self, msg):
        with self.lock:
            p = msg.pose.pose
            self.msgs.append((msg.header.stamp.to_sec(), p.position.x, p.position.y,
                              yaw_from_quaternion(p.orientation)))

    def since(self, t):
        with self.lock:
            return [m for m in self.msgs if m[0] >= t]

    def last(self):
        with self.lock:
            return self.msgs[-1] if self.msgs else None


def error_of(estimate, truth):
    gt = truth.at(estimate[0])
    if gt is None:
        return None
    return math.hypot(estimate[1] - gt[0], estimate[2] - gt[1]), abs(angle_diff(estimate[3], gt[2]))


class LocalizationTest(unittest.TestCase):
    def setUp(self):
        self.mode = rospy.get_param('~mode', 'tracking')
        self.truth = GroundTruth()
        self.estimates = Estimates()
        wait_for(lambda: self.truth.latest() is not None, '/ground_truth', WALL_STARTUP_S, poll_s=0.05)
        wait_for(lambda: self.estimates.last() is not None, 'the first /amcl_pose', WALL_STARTUP_S, poll_s=0.05)
        self.driver = Driver(self.truth)

    def drive_for(self, sim_seconds, wall_timeout):
        end = rospy.get_time() + sim_seconds
        wait_for(lambda: rospy.get_time() >= end, f'{sim_seconds} s of sim time', wall_timeout, poll_s=0.05)

    def test_localization(self):
        getattr(self, 'check_' + self.mode)()

    def check_tracking(self):
        duration = rospy.get_param('~duration_s', 60.0)
        max_error = rospy.get_param('~max_error_m', 0.05)
        max_yaw = math.radians(rospy.get_param('~max_yaw_error_deg', 2.0))
        t0 = rospy.get_time()
        self.drive_for(duration, 150.0)
        pairs = [(m, error_of(m, self.truth)) for m in self.estimates.since(t0)]
        errors = [e for _, e in pairs if e is not None]
        report = rospy.get_param('~report_file', '')
        if report:
            with open(report, 'w') as f:
                for m, e in pairs:
                    if e is not None:
                        gt = self.truth.at(m[0])
                        f.write(f'{m[0]:.3f} {m[1]:.4f} {m[2]:.4f} {m[3]:.4f} {gt[0]:.4f} {gt[1]:.4f} {gt[2]:.4f} '
                                f'{e[0]:.4f} {math.degrees(e[1]):.3f}\n')
        self.assertGreater(len(errors), 50, 'too few /amcl_pose messages while driving')
        worst = max(e[0] for e in errors)
        worst_yaw = max(e[1] for e in errors)
        rospy.loginfo('tracking: %d estimates, max error %.3f m, max yaw error %.2f deg', len(errors), worst,
                      math.degrees(worst_yaw))
        self.assertLessEqual(worst, max_error, f'max position error {worst:.3f} m')
        self.assertLessEqual(worst_yaw, max_yaw, f'max yaw error {math.degrees(worst_yaw):.2f} deg')

    def final_error(self):
        last = self.estimates.last()
        err = error_of(last, self.truth)
        if err is None:
            gt = self.truth.latest()
            err = (math.hypot(last[1] - gt[0], last[2] - gt[1]), abs(angle_diff(last[3], gt[2])))
        return err

    def teleport(self, pose):
        """Puts the robot at `pose` (sim/set_robot_pose) and waits until ground truth shows it there (within 0.1 m: the
        driver may already be moving it on)."""
        rospy.wait_for_service('sim/set_robot_pose', 30.0)
        res = rospy.ServiceProxy('sim/set_robot_pose', SetRobotPose)(*pose)
        self.assertTrue(res.success, res.message)
        wait_for(lambda: math.hypot(self.truth.latest()[0] - pose[0], self.truth.latest()[1] - pose[1]) < 0.1,
                 f'ground truth at the teleport target {pose}', 30.0, poll_s=0.05)

    def check_global(self):
        trials = rospy.get_param('~trials', 10)
        trial_s = rospy.get_param('~trial_s', 30.0)
        converged_m = rospy.get_param('~converged_m', 0.10)
        from_start = rospy.get_param('~from_start', True)
        start = tuple(rospy.get_param('~start_' + k) for k in ('x', 'y', 'yaw')) if from_start else None
        rospy.wait_for_service('global_localization', 30.0)
        global_localization = rospy.ServiceProxy('global_localization', Empty)
        converged = 0
        for k in range(trials):
            if from_start and k > 0:
                # Each trial is a global localisation from the start pose, as a fresh run with another seed would be:
                # the driver stops, the robot is put back and the next scans see it there before the call.
                self.driver.enabled = False
                self.teleport(start)
                self.drive_for(0.5, 30.0)
                self.driver.index = 0
                self.driver.enabled = True
            global_localization()
            self.drive_for(trial_s, 60.0)
            err = self.final_error()
            last, truth = self.estimates.last(), self.truth.latest()
            rospy.loginfo('global localisation trial %d: final error %.3f m (estimate %.2f %.2f %.2f, truth %.2f %.2f '
                          '%.2f)', k, err[0], last[1], last[2], last[3], truth[0], truth[1], truth[2])
            converged += err[0] <= converged_m
        rospy.loginfo('global localisation: %d of %d trials converged (from the start pose: %s)', converged, trials,
                      from_start)
        self.assertGreaterEqual(converged, rospy.get_param('~min_converged', 9),
                                f'{converged} of {trials} global localisations converged')

    def check_kidnap(self):
        converged_m = rospy.get_param('~converged_m', 0.10)
        self.drive_for(rospy.get_param('~kidnap_after_s', 10.0), 60.0)
        self.assertLess(self.final_error()[0], converged_m, 'not localised before the kidnapping')
        self.teleport((rospy.get_param('~kidnap_x', -3.3), rospy.get_param('~kidnap_y', 1.0),
                       rospy.get_param('~kidnap_yaw', -2.0)))
        t_kidnap = rospy.get_time()
        self.driver.nearest()
        recover_s = rospy.get_param('~recover_s', 60.0)
        deadline = time.time() + 150.0
        recovered_at = None
        while rospy.get_time() < t_kidnap + recover_s and time.time() < deadline and not rospy.is_shutdown():
            time.sleep(0.1)
            last = self.estimates.last()
            if last[0] > t_kidnap + 1.0:
                err = error_of(last, self.truth)
                if err is not None and err[0] <= converged_m:
                    if recovered_at is None:
                        recovered_at = last[0]
                        rospy.loginfo('kidnap: recovered %.1f s after the teleport', recovered_at - t_kidnap)
                    if last[0] > recovered_at + 3.0:
                        break
                else:
                    recovered_at = None
        self.assertIsNotNone(recovered_at, f'not recovered within {recover_s} s of the kidnapping')

    def check_stale_scans(self):
        every, stale_s = int(rospy.get_param('~stale_every', 3)), float(rospy.get_param('~stale_s', 2.0))
        logs, sent = [], [0]
        rospy.Subscriber('/rosout', Log, lambda m: logs.append(m.msg) if m.name == '/localizer_node' else None,
                         queue_size=100)
        pub = rospy.Publisher('scan', LaserScan, queue_size=10)

        def republish(msg):
            if msg._connection_header.get('callerid') == rospy.get_name():
                return
            sent[0] += 1
            if sent[0] % every == 0 and msg.header.stamp.to_sec() > stale_s:
                msg.header.stamp -= rospy.Duration.from_sec(stale_s)
                pub.publish(msg)

        sub = rospy.Subscriber('scan', LaserScan, republish, queue_size=10)
        t0 = rospy.get_time()
        self.drive_for(float(rospy.get_param('~duration_s', 20.0)), 120.0)
        sub.unregister()  # a republish after the test raced the publisher's close at shutdown ("bad callback")
        errors = [e for e in (error_of(m, self.truth) for m in self.estimates.since(t0)) if e is not None]
        clears = [m for m in logs if 'clear' in m.lower()]
        stale = [m for m in logs if 'stale' in m]
        rospy.loginfo('stale scans: %d sent, %d estimates, %d tf clears, %d stale warnings: %s', sent[0] // every,
                      len(errors), len(clears), len(stale), stale[:1])
        self.assertEqual(clears, [], f'the localiser cleared its tf buffer {len(clears)} times')
        self.assertTrue(stale, f'no stale-scan warning from the localiser in {logs}')
        self.assertGreaterEqual(len(errors), int(rospy.get_param('~min_estimates', 20)), 'too few /amcl_pose')
        worst = max(e[0] for e in errors)
        self.assertLessEqual(worst, float(rospy.get_param('~max_error_m', 0.05)), f'max position error {worst:.3f} m')


if __name__ == '__main__':
    rospy.init_node('check_localization')
    rostest.rosrun('alandr', 'check_localization', LocalizationTest)
