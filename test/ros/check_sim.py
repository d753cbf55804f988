#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checks of launch/sim.launch (see test/ros/sim.test). Every wait has a wall-clock deadline."""
import math
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import UInt32

from alandr.robot import load_robot
from alandr.srv import GetBlockPose, ResetSim, SetRobotPose
from waiting import wait_for as wait_until

WALL_TIMEOUT = 30.0


def wait_for(condition, what, timeout=WALL_TIMEOUT):
    wait_until(condition, what, timeout)


class Latest:
    """Keeps the last message (and all stamps) of a topic."""

    def __init__(self, topic, msg_type):
        self.msg = None
        self.count = 0
        self.stamps = []
        self.lock = threading.Lock()
        rospy.Subscriber(topic, msg_type, self._cb, queue_size=50)

    def _cb(self, msg):
        with self.lock:
            self.msg = msg
            self.count += 1
            if hasattr(msg, 'header'):
                self.stamps.append(msg.header.stamp.to_sec())


class SimCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_sim')
        cls.clock = Latest('/clock', Clock)
        cls.scan = Latest('scan', LaserScan)
        cls.odom = Latest('odom', Odometry)
        cls.truth = Latest('ground_truth', Odometry)
        cls.joints = Latest('joint_states', JointState)
        cls.collisions = Latest('sim/collisions', UInt32)
        cls.cmd = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        wait_for(lambda: cls.scan.count > 0 and cls.truth.count > 0 and cls.odom.count > 0, 'scan, odom, ground truth')
        wait_for(lambda: cls.cmd.get_num_connections() > 0, 'sim_node subscribing to cmd_vel')

    def sim_now(self):
        return self.clock.msg.clock.to_sec()

    def drive(self, v, w, seconds):
        """Publish (v, w) every 0.05 s of sim time for `seconds` of sim time."""
        end = self.sim_now() + seconds
        msg = Twist()
        msg.linear.x, msg.angular.z = v, w
        while self.sim_now() < end:
            self.cmd.publish(msg)
            t = self.sim_now()
            wait_for(lambda: self.sim_now() >= t + 0.05, 'sim time to advance')

    def settle(self, seconds):
        t = self.sim_now()
        wait_for(lambda: self.sim_now() >= t + seconds, f'{seconds} s of sim time')

    def test_1_scan_has_the_report_geometry_and_stamps_0_1_s_apart(self):
        msg = self.scan.msg
        self.assertEqual(len(msg.ranges), 683)
        self.assertEqual(msg.header.frame_id, 'laser')
        self.assertAlmostEqual(msg.angle_min, -1.39626336098, places=9)
        self.assertAlmostEqual(msg.angle_max, 1.39626336098, places=9)
        self.assertAlmostEqual(msg.angle_increment, 0.00409061554819, places=12)
        self.assertAlmostEqual(msg.range_min, 0.05, places=6)
        self.assertAlmostEqual(msg.range_max, 5.0, places=6)
        self.assertTrue(all(math.isinf(r) or 0.05 <= r <= 5.0 for r in msg.ranges))
        self.assertGreater(sum(math.isfinite(r) for r in msg.ranges), 300)
        n = self.scan.count
        wait_for(lambda: self.scan.count >= n + 10, '10 more scans')
        with self.scan.lock:
            stamps = list(self.scan.stamps[-10:])
        gaps = [b - a for a, b in zip(stamps, stamps[1:])]
        for gap in gaps:
            self.assertAlmostEqual(gap, 0.1, delta=1e-6, msg=f'scan stamps {stamps}')
        # Not stamped in the future: the checker's /clock may arrive after the scan (another topic), so wait up to 1 s
        # of wall time (4 s of sim time at rate 4) for it to catch up with the stamp.
        wait_for(lambda: self.sim_now() >= stamps[-1] - 1e-9, f'/clock to reach the last scan stamp {stamps[-1]}',
                 timeout=1.0)

    def test_1_scan_rate_is_10_hz_of_sim_time(self):
        """Scans received over 20 s of sim time: 10 +- 1 Hz (the hztest measure, by receipt, in sim time)."""
        n0, t0 = self.scan.count, self.sim_now()
        wait_for(lambda: self.sim_now() >= t0 + 20.0, '20 s of sim time', timeout=60.0)
        n1, t1 = self.scan.count, self.sim_now()
        rate = (n1 - n0) / (t1 - t0)
        self.assertAlmostEqual(rate, 10.0, delta=1.0, msg=f'{n1 - n0} scans in {t1 - t0:.2f} s of sim time')

    def test_2_clock_advances(self):
        t0 = self.sim_now()
        wait_for(lambda: self.sim_now() >= t0 + 1.0, '/clock to advance by 1 s')
        self.assertGreater(self.sim_now(), t0)

    def test_3_tf_odom_base_link_laser(self):
        deadline = time.time() + WALL_TIMEOUT
        while True:
            try:
                laser = self.tf_buffer.lookup_transform('base_link', 'laser', rospy.Time(0))
                chain = self.tf_buffer.lookup_transform('odom', 'laser', rospy.Time(0))
                break
            except tf2_ros.TransformException as err:
                if time.time() > deadline:
                    self.fail(f'tf odom -> base_link -> laser not available: {err}')
                time.sleep(0.05)
        lx, ly, lz, _ = load_robot().laser_pose
        t = laser.transform.translation
        self.assertAlmostEqual(t.x, lx, places=6)
        self.assertAlmostEqual(t.y, ly, places=6)
        self.assertAlmostEqual(t.z, lz, places=6)
        self.assertEqual(chain.header.frame_id, 'odom')
        odom = self.odom.msg
        self.assertEqual((odom.header.frame_id, odom.child_frame_id), ('odom', 'base_link'))
        self.assertEqual((self.truth.msg.header.frame_id, self.truth.msg.child_frame_id), ('world', 'base_link'))
        with self.assertRaises(tf2_ros.TransformException):
            self.tf_buffer.lookup_transform('world', 'base_link', rospy.Time(0))

    def test_4_joint_states(self):
        names = list(self.joints.msg.name)
        self.assertEqual(names, ['left_wheel_joint', 'right_wheel_joint', 'shoulder_pan_joint', 'shoulder_lift_joint',
                                 'elbow_joint', 'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint'])
        self.assertEqual(list(self.joints.msg.position[2:]), [0.0] * 6)

    def test_5_cmd_vel_moves_the_robot_and_nan_does_not(self):
        p0 = self.truth.msg.pose.pose.position
        x0, y0 = p0.x, p0.y
        self.drive(0.25, 0.0, 2.0)
        p1 = self.truth.msg.pose.pose.position
        moved = math.hypot(p1.x - x0, p1.y - y0)
        self.assertGreater(moved, 0.35, f'moved only {moved} m in 2 s at 0.25 m/s')
        self.assertGreater(self.odom.msg.pose.pose.position.x, 0.35)   # odom x = forward from the start pose
        self.settle(1.0)                                                  # cmd timeout stops it
        p2 = self.truth.msg.pose.pose.position
        self.drive(float('nan'), 0.0, 1.5)
        self.drive(0.2, float('inf'), 1.0)
        p3 = self.truth.msg.pose.pose.position
        self.assertLess(math.hypot(p3.x - p2.x, p3.y - p2.y), 0.005, 'a NaN/inf command moved the robot')
        self.assertEqual(self.collisions.msg.data, 0)

    def test_6_services_reset_teleport_block_pose(self):
        rospy.wait_for_service('sim/reset', timeout=WALL_TIMEOUT)
        reset = rospy.ServiceProxy('sim/reset', ResetSim)
        reply = reset(seed=17)
        self.assertTrue(reply.success, reply.message)
        again = reset(seed=17)
        self.assertEqual((reply.robot_x, reply.robot_y, reply.block_x, reply.block_y),
                         (again.robot_x, again.robot_y, again.block_x, again.block_y))
        self.assertTrue(-3.2 <= reply.robot_x <= -2.2 and -2.4 <= reply.robot_y <= -1.6)
        self.assertTrue(0.0 <= reply.block_x <= 1.2 and -0.6 <= reply.block_y <= 0.2)
        start = rospy.wait_for_message('sim/start_pose', PoseStamped, timeout=WALL_TIMEOUT)   # latched
        self.assertEqual(start.header.frame_id, 'world')
        self.assertAlmostEqual(start.pose.position.x, reply.robot_x, places=9)
        self.assertAlmostEqual(start.pose.position.y, reply.robot_y, places=9)
        self.assertAlmostEqual(2 * math.atan2(start.pose.orientation.z, start.pose.orientation.w), reply.robot_yaw,
                               places=9)
        self.settle(0.2)
        p = self.truth.msg.pose.pose.position
        self.assertAlmostEqual(p.x, reply.robot_x, delta=0.01)
        self.assertAlmostEqual(p.y, reply.robot_y, delta=0.01)
        block = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)()
        self.assertAlmostEqual(block.x, reply.block_x, delta=0.005)
        self.assertAlmostEqual(block.y, reply.block_y, delta=0.005)
        self.assertAlmostEqual(block.z, 0.025, delta=0.005)
        teleport = rospy.ServiceProxy('sim/set_robot_pose', SetRobotPose)
        self.assertTrue(teleport(x=-2.0, y=1.5, yaw=-1.0).success)
        self.assertFalse(teleport(x=float('nan'), y=0.0, yaw=0.0).success)
        self.settle(0.2)
        p = self.truth.msg.pose.pose.position
        self.assertAlmostEqual(p.x, -2.0, delta=0.01)
        self.assertAlmostEqual(p.y, 1.5, delta=0.01)
        # a teleport into the sofa, the west wall or out of the room is refused with what is wrong; the node runs on
        for (x, y, yaw), text in (((-1.3, -1.85, 0.0), 'into sofa'), ((-3.9, 0.0, 0.0), 'into wall_west'),
                                  ((10.0, 0.0, 0.0), 'outside the room')):
            reply = teleport(x=x, y=y, yaw=yaw)
            self.assertFalse(reply.success, (x, y, yaw))
            self.assertIn(text, reply.message)
            self.assertIn(f'({x:.3f}, {y:.3f}, {yaw:.3f})', reply.message)
        self.settle(0.2)
        p = self.truth.msg.pose.pose.position
        self.assertAlmostEqual(p.x, -2.0, delta=0.01)
        self.assertAlmostEqual(p.y, 1.5, delta=0.01)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_sim', SimCheck)
