#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/deliver_unreachable.test: a block no approach pose reaches ends in Failed.

The block is put (sim/set_block_pose) in the 0.1 m gap between the sofa and the south wall, and the deliver goal
says where it is (has_block_xy): no base pose from which the arm reaches it is free. The goal must end Failed with
a reason containing "unreachable" within ~sim_time_limit_s of sim time, with the arm never asked to pick and zero
collisions.

Parameters (private): ~world; ~block_x, ~block_y; ~sim_time_limit_s (240).
"""
import sys
import unittest

import rospy
import rostest

from alandr.msg import DeliverGoal
from check_task_common import TaskHarness


class UnreachableTest(unittest.TestCase):
    def test_unreachable_block_fails_naming_it(self):
        rospy.init_node('check_task_unreachable')
        world_path = rospy.get_param('~world')
        x, y = rospy.get_param('~block_x'), rospy.get_param('~block_y')
        limit = rospy.get_param('~sim_time_limit_s', 240.0)
        harness = TaskHarness()
        harness.place_block(x, y, 0.0)
        states = []
        harness.client.send_goal(DeliverGoal(world=world_path, has_block_xy=True, block_x=x, block_y=y),
                                 feedback_cb=lambda fb: states.append(fb.state))
        start = rospy.get_time()
        finished = harness.client.wait_for_result(rospy.Duration(limit))
        if not finished:
            harness.client.cancel_goal()
        self.assertTrue(finished, f'no result within {limit:.0f} s of sim time (states {states})')
        result = harness.client.get_result()
        rospy.loginfo(f'check_task_unreachable: success={result.success} reason={result.reason!r} after '
                      f'{rospy.get_time() - start:.1f} s of sim time')
        self.assertFalse(result.success)
        self.assertIn('unreachable', result.reason)
        self.assertTrue(harness.state_seen('Failed'), 'task/state never said Failed')
        self.assertNotIn('Grasp', states, 'the task tried to grasp an unreachable block')
        with harness.lock:
            self.assertEqual(harness.collisions, 0)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_task_unreachable', UnreachableTest, sys.argv)
