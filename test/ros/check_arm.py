#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest of launch/arm.launch (test/ros/arm.test): the base stands still in an empty room; the simulator puts
the block at 20 random points of the report's grasp region (0.2-0.375 m from the UR3 base, bearing within +-130
deg) that are not under the robot's own footprint (the region's rear part lies under our chassis: the UR3 stands
0.10 m ahead of the axle, see docs/arm.md), and each time the arm picks it and places it on a point beside it;
a block outside the reachable set is refused before any motion. Every wait has a wall-clock deadline."""
import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from alandr.arm.reach import GraspPlanner, tool_down_rotation
from alandr.arm.ur3 import load_ur3
from alandr.msg import ArmAction, ArmGoal
from alandr.nodes.action_client import GoalClient
from alandr.robot import load_robot
from alandr.sim.simulator import rotation_to_quaternion
from alandr.srv import GetBlockPose, SetBlockPose
from waiting import wait_for as wait_until

WALL_TIMEOUT = 60.0
TRIALS = 20
PLACE_TOLERANCE_M = 0.02     # block centre (x, y) from the place point once it has settled


def wait_for(condition, what, timeout=WALL_TIMEOUT):
    wait_until(condition, what, timeout)


class ArmCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_arm')
        cls.lock = threading.Lock()
        cls.truth = None
        cls.joints = None
        cls.commands = 0
        rospy.Subscriber('ground_truth', Odometry, cls._on_truth, queue_size=5)
        rospy.Subscriber('joint_states', JointState, cls._on_joints, queue_size=5)
        rospy.Subscriber('arm/command', JointTrajectory, cls._on_command, queue_size=50)
        cls.client = GoalClient('arm', ArmAction)
        if not cls.client.wait_for_server(rospy.Duration(WALL_TIMEOUT)):
            raise AssertionError('no action server "arm"')
        for name in ('sim/set_block_pose', 'sim/get_block_pose'):
            rospy.wait_for_service(name, WALL_TIMEOUT)
        cls.set_block = rospy.ServiceProxy('sim/set_block_pose', SetBlockPose)
        cls.get_block = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        wait_for(lambda: cls.truth is not None and cls.joints is not None, 'ground_truth and joint_states')
        cls.planner = GraspPlanner(load_ur3(), load_robot())
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)

    @classmethod
    def _on_truth(cls, msg):
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        with cls.lock:
            cls.truth = (p.x, p.y, 2.0 * math.atan2(q.z, q.w))

    @classmethod
    def _on_joints(cls, msg):
        with cls.lock:
            cls.joints = np.array(msg.position[2:8])

    @classmethod
    def _on_command(cls, _):
        with cls.lock:
            cls.commands += 1

    # ----------------------------------------------------------------------------------------------- helpers
    def lookup(self, target, source, stamp=rospy.Time(0)):
        """(R, t) of source in target from tf."""
        tf = self.tf_buffer.lookup_transform(target, source, stamp, rospy.Duration(5.0))
        t, q = tf.transform.translation, tf.transform.rotation
        x, y, z, w = q.x, q.y, q.z, q.w
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        return R, np.array([t.x, t.y, t.z])

    def to_world(self, point_base):
        x, y, yaw = self.truth
        c, s = math.cos(yaw), math.sin(yaw)
        return x + c * point_base[0] - s * point_base[1], y + s * point_base[0] + c * point_base[1]

    def put_block(self, point_base, yaw):
        wx, wy = self.to_world(point_base)
        reply = self.set_block(x=wx, y=wy, z=0.0, yaw=yaw)
        self.assertTrue(reply.success, reply.message)

    def block_in_base(self):
        b = self.get_block()
        x, y, yaw = self.truth
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = b.x - x, b.y - y
        return np.array([c * dx + s * dy, -s * dx + c * dy, b.z])

    def goal(self, kind, point_base):
        goal = ArmGoal(type=kind)
        goal.point.header.frame_id = 'base_link'
        goal.point.point.x, goal.point.point.y, goal.point.point.z = (float(v) for v in point_base)
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(WALL_TIMEOUT)), f'goal {kind} took too long')
        return self.client.get_result()

    def graspable(self, point_base, margin_m=0.015):
        """Graspable at point_base and margin_m around it (the goal's expected point is off by up to 1 cm, and a
        pick whose expected point fails the check is refused, rightly, before any motion)."""
        offsets = [(0.0, 0.0), (margin_m, 0.0), (-margin_m, 0.0), (0.0, margin_m), (0.0, -margin_m)]
        return all(self.planner.check_block(np.asarray(point_base) + o, (0.0, 0.0, 0.0)).graspable for o in offsets)

    def sample_points(self, rng):
        """TRIALS (block, place) pairs in base_link: the block in the report's region and graspable (not under
        the footprint), the place point beside it (0.1 m away, also graspable)."""
        ux, uy = self.planner.ur3_to_base((0.0, 0.0, 0.0))[:2]
        pairs = []
        while len(pairs) < TRIALS:
            r, bearing = rng.uniform(0.2, 0.375), rng.uniform(-math.radians(130), math.radians(130))
            block = np.array([ux + r * math.cos(bearing), uy + r * math.sin(bearing)])
            if not self.graspable(block):
                continue
            for angle in rng.permutation([0.0, math.pi / 2, math.pi, -math.pi / 2]):
                place = block + 0.1 * np.array([math.cos(bearing + angle), math.sin(bearing + angle)])
                if self.graspable(place):
                    pairs.append((block, place))
                    break
        return pairs

    # ------------------------------------------------------------------------------------------------- tests
    def test_1_unreachable_block_is_refused_before_any_motion(self):
        far = np.array([0.75, 0.0])      # 0.65 m ahead of the UR3 base: beyond its reach at floor level
        self.put_block(far, 0.0)
        with self.lock:
            q_before, commands_before = self.joints.copy(), self.commands
        result = self.goal(ArmGoal.PICK, (far[0], far[1], 0.0))
        self.assertFalse(result.success)
        self.assertEqual(result.reason, 'unreachable', result.message)
        stamp = rospy.get_rostime()
        wait_for(lambda: rospy.get_rostime() > stamp + rospy.Duration(0.5), '0.5 s of sim time')
        with self.lock:
            self.assertEqual(self.commands, commands_before, 'an arm command was sent for an unreachable block')
            np.testing.assert_allclose(self.joints, q_before, atol=1e-9, err_msg='a joint moved')

    def test_2_look_and_blob_point_through_tf(self):
        """LOOK at a block; blob/point (camera frame, tf plane) transformed by tf to base_link is its top face."""
        block = np.array([0.40, 0.12])
        self.put_block(block, 0.3)
        result = self.goal(ArmGoal.LOOK, (block[0], block[1], 0.0))
        self.assertTrue(result.success, result.message)
        points = []
        stamp = rospy.get_rostime()
        sub = rospy.Subscriber('blob/point', PointStamped, lambda m: m.header.stamp > stamp and points.append(m))
        try:
            wait_for(lambda: points, 'blob/point')
        finally:
            sub.unregister()
        msg = points[0]
        R, t = self.lookup('base_link', msg.header.frame_id, msg.header.stamp)
        p = R @ [msg.point.x, msg.point.y, msg.point.z] + t
        truth = self.block_in_base() + (0.0, 0.0, 0.025)
        np.testing.assert_allclose(p, truth, atol=0.005, err_msg='blob/point through tf vs the true top face')

    def test_3_joint_and_pose_goals_and_the_arm_tf(self):
        """JOINTS: joint_states reach the goal; POSE: tf base_link -> suction_cup (robot_state_publisher on the
        simulated joints) is the goal pose."""
        q_goal = [0.4, -0.3, 0.9, -0.5, -1.2, 0.3]
        result = self.client.send_goal_and_wait(ArmGoal(type=ArmGoal.JOINTS, joints=q_goal),
                                                rospy.Duration(WALL_TIMEOUT))
        result = self.client.get_result()
        self.assertTrue(result.success, result.message)

        def at_goal():
            with self.lock:
                return np.allclose(self.joints, q_goal, rtol=0.0, atol=0.002)
        # joint_states reach this checker a little after the result under load: wait for them, same tolerance.
        wait_for(at_goal, f'joint_states within 0.002 rad of {q_goal}', timeout=5.0)
        goal = ArmGoal(type=ArmGoal.POSE)
        goal.pose.header.frame_id = 'base_link'
        position, R_goal = np.array([0.42, -0.08, 0.12]), tool_down_rotation(0.7)
        goal.pose.pose.position.x, goal.pose.pose.position.y, goal.pose.pose.position.z = position
        q = rotation_to_quaternion(R_goal)
        (goal.pose.pose.orientation.x, goal.pose.pose.orientation.y, goal.pose.pose.orientation.z,
         goal.pose.pose.orientation.w) = q
        self.client.send_goal_and_wait(goal, rospy.Duration(WALL_TIMEOUT))
        result = self.client.get_result()
        self.assertTrue(result.success, result.message)
        # tf (robot_state_publisher on joint_states) lags the result under load, as joint_states do above: wait for
        # it, same tolerance (at rate 10 a fixed 0.2 s of sim time is 20 ms of wall time).
        wait_for(lambda: np.allclose(self.lookup('base_link', 'suction_cup')[1], position, rtol=0.0, atol=0.001),
                 f'tf base_link -> suction_cup within 1 mm of {position.tolist()}', timeout=5.0)
        R, t = self.lookup('base_link', 'suction_cup')
        np.testing.assert_allclose(t, position, atol=0.001)
        angle = math.acos(max(-1.0, min(1.0, (np.trace(R_goal.T @ R) - 1) / 2)))
        self.assertLess(angle, 0.01)

    def test_4_pick_and_place_20_of_20(self):
        rng = np.random.default_rng(7)
        failures = []
        start = time.time()
        for k, (block, place) in enumerate(self.sample_points(rng)):
            self.put_block(block, float(rng.uniform(-0.5, 0.5)))
            expected = block + rng.uniform(-0.01, 0.01, 2)       # the caller knows the block to about 1 cm
            result = self.goal(ArmGoal.PICK, (expected[0], expected[1], 0.0))
            if not result.success:
                failures.append(f'{k}: pick at {block.round(3).tolist()}: {result.reason} {result.message}')
                continue
            result = self.goal(ArmGoal.PLACE, (place[0], place[1], 0.0))
            if not result.success:
                failures.append(f'{k}: place at {place.round(3).tolist()}: {result.reason} {result.message}')
                continue
            stamp = rospy.get_rostime()
            wait_for(lambda: rospy.get_rostime() > stamp + rospy.Duration(0.5), 'the block to settle')
            final = self.block_in_base()
            error = float(np.linalg.norm(final[:2] - place))
            if error > PLACE_TOLERANCE_M or abs(final[2] - 0.025) > 0.005:
                failures.append(f'{k}: block at {final.round(3).tolist()} after placing at '
                                f'{place.round(3).tolist()} ({error:.3f} m off)')
            rospy.loginfo('check_arm: trial %d done (%.0f s wall so far)', k, time.time() - start)
        rospy.loginfo('check_arm: %d of %d picked and placed in %.0f s wall', TRIALS - len(failures), TRIALS,
                      time.time() - start)
        self.assertEqual(failures, [], f'{TRIALS - len(failures)} of {TRIALS} succeeded')


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_arm', ArmCheck)
