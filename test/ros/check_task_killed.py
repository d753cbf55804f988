#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/deliver_arm_killed.test and deliver_slam_killed.test: a node the delivery needs
dies mid-delivery (SIGKILL: it never unregisters, only its sockets close); task_node notices within a few seconds of
sim time, in whatever state, and fails with a reason naming what was lost.

A normal delivery (block put at ~block_x, ~block_y); ~kill_delay_s of sim time after task/state says ~kill_state,
~node is killed with ~signal (its pid from its XML-RPC getPid). Asserted: the result comes at most ~detect_limit_s
of sim time after the kill, task/state says Failed, the result's reason starts with ~kill_state and contains every
string of ~reason_contains; task_node is still alive and serving.

Parameters (private): ~world; ~block_x, ~block_y, ~block_yaw; ~node (arm_node); ~kill_state (TravelToDropoff);
~kill_delay_s (3.0); ~signal (KILL or TERM); ~detect_limit_s (5.0); ~reason_contains (list of str);
~state_deadline_s (500, sim s from the goal to ~kill_state).
"""
import os
import signal
import sys
import unittest
import xmlrpc.client

import rosgraph
import rosnode
import rospy
import rostest

from alandr.msg import DeliverGoal
from check_task_common import TaskHarness
from waiting import wait_for


def node_pid(name):
    api = rosnode.get_api_uri(rosgraph.Master('/check_task_killed'), name)
    code, message, pid = xmlrpc.client.ServerProxy(api).getPid('/check_task_killed')
    if code != 1:
        raise AssertionError(f'getPid of {name}: {message}')
    return pid


class NodeKilledTest(unittest.TestCase):
    def test_node_killed_mid_delivery_is_noticed_at_once(self):
        rospy.init_node('check_task_killed')
        world_path = rospy.get_param('~world')
        victim = rospy.resolve_name(rospy.get_param('~node', 'arm_node'))
        kill_state = rospy.get_param('~kill_state', 'TravelToDropoff')
        delay = rospy.get_param('~kill_delay_s', 3.0)
        sig = getattr(signal, 'SIG' + rospy.get_param('~signal', 'KILL'))
        limit = rospy.get_param('~detect_limit_s', 5.0)
        wanted = rospy.get_param('~reason_contains', [])
        harness = TaskHarness()
        harness.place_block(rospy.get_param('~block_x'), rospy.get_param('~block_y'), rospy.get_param('~block_yaw'))
        states = []
        entered = []
        start = rospy.get_time()

        def feedback(fb):
            if fb.state == kill_state and not entered:
                entered.append(rospy.get_time())
            states.append(fb.state)
        harness.client.send_goal(DeliverGoal(world=world_path), feedback_cb=feedback)
        state_deadline = rospy.get_param('~state_deadline_s', 500.0)

        def ready():
            if rospy.get_time() - start > state_deadline or harness.state_seen('Failed'):
                raise AssertionError(f'no {kill_state} within {state_deadline:.0f} s of sim time (states {states})')
            return entered and rospy.get_time() >= entered[0] + delay
        wait_for(ready, f'{delay:.0f} s of sim time in {kill_state}', timeout_s=300.0)
        pid = node_pid(victim)
        kill_time = rospy.get_time()
        os.kill(pid, sig)
        rospy.loginfo(f'check_task_killed: {victim} (pid {pid}) killed with {sig.name} at {kill_time - start:.1f} s, '
                      f'{kill_time - entered[0]:.1f} s into {kill_state}')
        finished = harness.client.wait_for_result(rospy.Duration(60.0))
        detected = rospy.get_time() - kill_time     # the result comes after task/state says Failed
        self.assertTrue(finished, f'no result within 60 s of sim time after killing {victim} (states {states})')
        result = harness.client.get_result()
        rospy.loginfo(f'check_task_killed: success={result.success} reason={result.reason!r}; the result '
                      f'{detected:.2f} s of sim time after the kill')
        self.assertFalse(result.success)
        self.assertLessEqual(detected, limit, f'the result {detected:.1f} s of sim time after the kill (limit '
                                              f'{limit:.1f} s): {result.reason}')
        wait_for(lambda: harness.state_seen('Failed', kill_time), 'task/state Failed', timeout_s=10.0)
        self.assertTrue(result.reason.startswith(kill_state), result.reason)
        for text in wanted:
            self.assertIn(text, result.reason)
        self.assertIn(rospy.resolve_name('task_node'), rosnode.get_node_names(), 'task_node died')


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_task_killed', NodeKilledTest, sys.argv)
