#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/deliver_arm_killed.test: the arm server dies mid-grasp, the task fails cleanly.

A normal delivery (block put at ~block_x, ~block_y); once task/state says Grasp, `rosnode kill /arm_node` (the
rosnode module's kill_nodes, in process: the command line tool takes seconds to start under load). The goal
must end (no hang) Failed with a reason naming the arm within ~sim_time_limit_s of sim time after the kill, and
task_node must still be alive and serving.

Parameters (private): ~world; ~block_x, ~block_y, ~block_yaw; ~sim_time_limit_s (60, after the kill);
~grasp_deadline_s (400, sim s from the goal to Grasp).
"""
import sys
import unittest

import rospy
import rosnode
import rostest

from alandr.msg import DeliverGoal
from check_task_common import TaskHarness
from waiting import wait_for


class ArmKilledTest(unittest.TestCase):
    def test_arm_killed_mid_grasp_fails_cleanly(self):
        rospy.init_node('check_task_arm_killed')
        world_path = rospy.get_param('~world')
        limit = rospy.get_param('~sim_time_limit_s', 60.0)
        harness = TaskHarness()
        harness.place_block(rospy.get_param('~block_x'), rospy.get_param('~block_y'), rospy.get_param('~block_yaw'))
        states = []
        harness.client.send_goal(DeliverGoal(world=world_path), feedback_cb=lambda fb: states.append(fb.state))
        start = rospy.get_time()
        grasp_deadline = rospy.get_param('~grasp_deadline_s', 400.0)

        def in_grasp():
            if rospy.get_time() - start > grasp_deadline or harness.state_seen('Failed'):
                raise AssertionError(f'no Grasp within {grasp_deadline:.0f} s of sim time (states {states})')
            return 'Grasp' in states
        wait_for(in_grasp, 'task/state Grasp', timeout_s=300.0)
        arm = rospy.resolve_name('arm_node')
        kill_time = rospy.get_time()
        success, fail = rosnode.kill_nodes([arm])
        rospy.loginfo(f'check_task_arm_killed: rosnode kill {arm} at {kill_time - start:.1f} s: killed {success}, '
                      f'failed {fail}')
        self.assertEqual(success, [arm], f'rosnode kill {arm} failed: {fail}')
        finished = harness.client.wait_for_result(rospy.Duration(limit))
        self.assertTrue(finished, f'no result within {limit:.0f} s of sim time after killing {arm} (states {states})')
        result = harness.client.get_result()
        rospy.loginfo(f'check_task_arm_killed: success={result.success} reason={result.reason!r} '
                      f'{rospy.get_time() - kill_time:.1f} s of sim time after the kill')
        self.assertFalse(result.success)
        self.assertIn('arm', result.reason)
        self.assertTrue(result.reason.startswith('Grasp'), result.reason)
        self.assertTrue(harness.state_seen('Failed', kill_time), 'task/state never said Failed')
        self.assertIn(rospy.resolve_name('task_node'), rosnode.get_node_names(), 'task_node died')


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_task_arm_killed', ArmKilledTest, sys.argv)
