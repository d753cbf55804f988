# SPDX-License-Identifier: BSD-3-Clause
"""arm_node: the actionlib server ``arm`` (alandr/Arm.action) around alandr.arm.sequence.ArmSequencer.

Goals JOINTS, POSE, LOOK, SURVEY, PICK, PLACE and RELEASE; the result's ``reason`` says why a goal failed, and an
unreachable block or place point is refused before any motion. Its topics, services, tf and parameters:
docs/ros_api.md#arm_node; what the goals do: docs/arm.md.
"""
import dataclasses
import threading
import time

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Transform
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from alandr.arm.reach import GraspPlanner
from alandr.arm.sequence import INVALID, PREEMPTED, ArmSequencer, Outcome, SequenceParams
from alandr.arm.ur3 import load_ur3
from alandr.msg import ArmAction, ArmFeedback, ArmGoal, ArmResult
from alandr.nodes.blob_detector_node import _matrix
from alandr.robot import load_robot
from alandr.srv import LocateBlob

BASE_FRAME, UR3_FRAME = 'base_link', 'ur3_base_link'
SURVEY = getattr(ArmGoal, 'SURVEY', 6)     # Arm.action's SURVEY (messages generated before it lack the constant)
# ~param name -> SequenceParams field
SEQUENCE_PARAMS = {'dt': 'dt_s', 'speed_scale': 'speed_scale', 'descend_speed_scale': 'descend_speed_scale',
                   'press': 'press_m', 'suction_timeout': 'suction_timeout_s', 'place_clearance': 'place_clearance_m',
                   'place_approach': 'place_approach_m', 'lift': 'lift_m', 'survey_radius': 'survey_radius_m',
                   'survey_height': 'survey_height_m'}


@dataclasses.dataclass
class ArmNodeParams:
    timeout: float = 60.0             # s of sim time per goal (a goal's own timeout > 0 overrides it)
    settle_timeout: float = 2.0       # s after a trajectory's end for the joints to settle
    settle_tolerance: float = 0.002   # rad
    locate_timeout: float = 5.0       # s (wall) for blob/locate


class RosArmPort:
    """The ArmSequencer port over ROS topics and services."""

    def __init__(self, node):
        self.node = node
        self.deadline = None

    def joints(self):
        return self.node.joint_positions()

    def execute(self, traj):
        node, p = self.node, self.node.params
        msg = JointTrajectory()
        msg.joint_names = list(node.model.joint_names)
        for t, q, v in zip(traj.times_s, traj.positions, traj.velocities):
            point = JointTrajectoryPoint()
            point.positions, point.velocities = q.tolist(), v.tolist()
            point.time_from_start = rospy.Duration.from_sec(float(t))
            msg.points.append(point)
        start = rospy.get_rostime()
        node.command_pub.publish(msg)
        node.commands_sent += 1
        end = start + rospy.Duration.from_sec(traj.duration_s)
        give_up = end + rospy.Duration.from_sec(p.settle_timeout)
        goal = traj.positions[-1]
        rate = rospy.Rate(100)
        while not rospy.is_shutdown():
            if node.server.is_preempt_requested():
                return False, 'preempted'
            now = rospy.get_rostime()
            if now >= end:
                q, v = node.joint_state()
                if np.max(np.abs(q - goal)) < p.settle_tolerance and np.max(np.abs(v)) < 0.05:
                    return True, 'ok'
            if now > give_up:
                q, _ = node.joint_state()
                return False, f'timeout: joints {np.max(np.abs(q - goal)):.4f} rad from the goal ' \
                              f'{p.settle_timeout} s after the trajectory'
            if self.deadline is not None and now > self.deadline:
                return False, 'timeout: goal deadline passed during a motion'
            rate.sleep()
        return False, 'preempted: shutdown'

    def locate(self, n, d):
        try:
            reply = self.node.locate(plane=list(n) + [float(d)], timeout=self.node.params.locate_timeout)
        except (rospy.ServiceException, rospy.ROSException) as err:
            return False, None, f'blob/locate: {err}'
        if not reply.found:
            return False, None, reply.reason
        pt = reply.point.point
        return True, np.array([pt.x, pt.y, pt.z]), 'found'

    def set_suction(self, on):
        self.node.suction_changed = rospy.get_rostime()
        try:
            self.node.suction_srv(bool(on))
        except (rospy.ServiceException, rospy.ROSException) as err:
            rospy.logerr('arm: suction/enable: %s', err)

    def wait_suction(self, expected, timeout_s):
        node = self.node
        end = rospy.get_rostime() + rospy.Duration.from_sec(timeout_s)
        rate = rospy.Rate(100)
        while not rospy.is_shutdown():
            stamp, value = node.suction
            if value == expected and stamp > node.suction_changed:
                return True
            if rospy.get_rostime() >= end:
                return False
            rate.sleep()
        return False

    def expired(self):
        if self.node.server.is_preempt_requested():
            return True
        return self.deadline is not None and rospy.get_rostime() > self.deadline

    def phase(self, name):
        self.node.server.publish_feedback(ArmFeedback(phase=name))


class ArmNode:
    def __init__(self):
        d = ArmNodeParams()
        self.params = ArmNodeParams(**{f.name: float(rospy.get_param('~' + f.name, getattr(d, f.name)))
                                       for f in dataclasses.fields(ArmNodeParams)})
        s = SequenceParams()
        seq = SequenceParams(**{field: float(rospy.get_param('~' + name, getattr(s, field)))
                                for name, field in SEQUENCE_PARAMS.items()})
        self.model = load_ur3()
        self.planner = GraspPlanner(self.model, load_robot())
        self.port = RosArmPort(self)
        self.sequencer = ArmSequencer(self.planner, self.port, seq)
        self._lock = threading.Lock()
        self._q = None
        self._v = np.zeros(6)
        self.suction = (rospy.Time(0), False)
        self.suction_changed = rospy.Time(0)
        self.commands_sent = 0
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.command_pub = rospy.Publisher('arm/command', JointTrajectory, queue_size=5)
        rospy.Subscriber('joint_states', JointState, self._on_joints, queue_size=10)
        rospy.Subscriber('suction/state', Bool, self._on_suction, queue_size=10)
        self.suction_srv = rospy.ServiceProxy('suction/enable', SetBool)
        self.locate_srv = rospy.ServiceProxy('blob/locate', LocateBlob)
        self.server = actionlib.SimpleActionServer('arm', ArmAction, self._execute, auto_start=False)
        if not self._wait_for_joints():
            return      # shut down before the first joint_states: never serve without them
        self.server.start()
        rospy.loginfo('arm: action server "arm" ready')

    def _wait_for_joints(self):
        """Wait (wall time: the sim clock may not run yet) until the arm's joints are known; False on shutdown. A goal
        sent the moment the server appears (task_node does so at start-up) then finds them."""
        started = time.monotonic()
        warned = 0
        while self.joint_positions() is None and not rospy.is_shutdown():
            waited = time.monotonic() - started
            if waited >= 10.0 * (warned + 1):
                warned += 1
                rospy.logwarn('arm: no %s with the joints %s after %.0f s (wall); the action server waits for it',
                              rospy.resolve_name('joint_states'), ', '.join(self.model.joint_names), waited)
            time.sleep(0.02)
        return self.joint_positions() is not None

    def _on_joints(self, msg):
        names = self.model.joint_names
        index = {n: i for i, n in enumerate(msg.name)}
        if not all(n in index for n in names):
            return
        q = np.array([msg.position[index[n]] for n in names])
        v = np.array([msg.velocity[index[n]] for n in names]) if len(msg.velocity) == len(msg.name) else np.zeros(6)
        with self._lock:
            self._q, self._v = q, v

    def _on_suction(self, msg):
        self.suction = (rospy.get_rostime(), bool(msg.data))

    def joint_state(self):
        with self._lock:
            return (None if self._q is None else self._q.copy()), self._v.copy()

    def joint_positions(self):
        return self.joint_state()[0]

    def locate(self, plane, timeout):
        self.locate_srv.wait_for_service(timeout)
        return self.locate_srv(plane=plane, timeout=timeout)

    def _transform(self, target, source):
        tf = self.tf_buffer.lookup_transform(target, source or BASE_FRAME, rospy.Time(0), rospy.Duration(2.0))
        return _matrix(tf.transform)

    def _run(self, goal):
        if goal.type == ArmGoal.JOINTS:
            return self.sequencer.move_joints(goal.joints)
        if goal.type == ArmGoal.RELEASE:
            return self.sequencer.release()
        if goal.type == ArmGoal.POSE:
            p, o = goal.pose.pose.position, goal.pose.pose.orientation
            tr = Transform()
            tr.translation.x, tr.translation.y, tr.translation.z = p.x, p.y, p.z
            tr.rotation = o
            if abs(o.x ** 2 + o.y ** 2 + o.z ** 2 + o.w ** 2 - 1.0) > 1e-3:
                return Outcome(False, INVALID, f'pose orientation is not a unit quaternion: {o}')
            T = self._transform(UR3_FRAME, goal.pose.header.frame_id) @ _matrix(tr)
            return self.sequencer.move_pose(T)
        if goal.type in (ArmGoal.LOOK, ArmGoal.PICK, ArmGoal.PLACE, SURVEY):
            pt = goal.point.point
            point = (self._transform(BASE_FRAME, goal.point.header.frame_id) @ [pt.x, pt.y, pt.z, 1.0])[:3]
            if goal.type == ArmGoal.LOOK:
                return self.sequencer.look(point)
            if goal.type == SURVEY:
                return self.sequencer.survey(point)
            if goal.type == ArmGoal.PICK:
                return self.sequencer.pick(point)
            return self.sequencer.place(point)
        return Outcome(False, INVALID, f'unknown goal type {goal.type}')

    def _execute(self, goal):
        deadline_s = goal.timeout if goal.timeout > 0 else self.params.timeout
        self.port.deadline = rospy.get_rostime() + rospy.Duration.from_sec(deadline_s)
        try:
            outcome = self._run(goal)   # the server runs only once joint_states arrived (_wait_for_joints)
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as err:
            outcome = Outcome(False, INVALID, f'tf: {err}')
        except ValueError as err:
            outcome = Outcome(False, INVALID, str(err))
        if not outcome.success and outcome.reason != PREEMPTED and self.server.is_preempt_requested():
            outcome = Outcome(False, PREEMPTED, outcome.message)
        result = ArmResult(success=outcome.success, reason=outcome.reason, message=outcome.message)
        result.joints = self.joint_positions().tolist()
        if outcome.block_ur3 is not None:
            result.block.header.frame_id = UR3_FRAME
            result.block.header.stamp = rospy.get_rostime()
            result.block.point.x, result.block.point.y, result.block.point.z = (float(v) for v in outcome.block_ur3)
        (rospy.loginfo if outcome.success else rospy.logwarn)('arm: goal type %d: %s %s', goal.type,
                                                              outcome.reason or 'succeeded', outcome.message)
        if outcome.reason == PREEMPTED:
            self.server.set_preempted(result)
        elif outcome.success:
            self.server.set_succeeded(result)
        else:
            self.server.set_aborted(result)


def main():
    rospy.init_node('arm_node')
    ArmNode()
    rospy.spin()
