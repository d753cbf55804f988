#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest of arm_node's start-up (test/ros/arm_waits.test): no action server before the first joint_states; then
the server and a JOINTS goal that succeeds. The checker plays the arm: it publishes the six joints at rest."""
import sys
import threading
import unittest

import rosgraph
import rospy
import rostest
from sensor_msgs.msg import JointState

from alandr.arm.ur3 import load_ur3
from alandr.msg import ArmAction, ArmGoal
from alandr.nodes.action_client import GoalClient
from waiting import wait_for

JOINTS = [0.1, -1.2, 1.0, -1.4, -1.5, 0.2]


def subscribes(node, topic):
    """Does `node` subscribe to `topic` (the master's view)?"""
    _, subscribers, _ = rosgraph.Master('/check_arm_waits').getSystemState()
    return any(name == topic and node in nodes for name, nodes in subscribers)


class ArmWaits(unittest.TestCase):
    def test_no_server_before_joint_states_then_a_goal_succeeds(self):
        rospy.init_node('check_arm_waits')
        names = list(load_ur3().joint_names)
        wait_for(lambda: subscribes('/arm_node', '/joint_states'), 'arm_node subscribed to /joint_states', 30.0)
        client = GoalClient('arm', ArmAction)
        self.assertFalse(client.wait_for_server(rospy.Duration(3.0)),
                         'arm_node serves "arm" before any joint_states')
        pub = rospy.Publisher('joint_states', JointState, queue_size=5)
        stop = threading.Event()

        def publish():
            while not stop.is_set() and not rospy.is_shutdown():
                pub.publish(JointState(name=names, position=JOINTS, velocity=[0.0] * 6))
                stop.wait(0.05)
        publisher = threading.Thread(target=publish, daemon=True)
        publisher.start()
        try:
            self.assertTrue(client.wait_for_server(rospy.Duration(20.0)), 'no "arm" server after joint_states')
            client.send_goal_and_wait(ArmGoal(type=ArmGoal.JOINTS, joints=JOINTS, timeout=10.0),
                                      rospy.Duration(20.0))
            result = client.get_result()
            self.assertIsNotNone(result, 'no result for the JOINTS goal')
            self.assertTrue(result.success, f'{result.reason}: {result.message}')
        finally:
            stop.set()
            publisher.join()


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_arm_waits', ArmWaits, sys.argv)
