#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/deliver_repeat.test: two deliveries, one after the other, in one running stack.

Before each goal the trial reset contract (check_task_common): sim/reset(seed), initialpose at the new start; then
the block is moved (sim/set_block_pose) to ~blocks[k], near the block region's centre, which is as far as the
task's LOOK search reaches from one approach (the task is not told where the block is). Each delivery must succeed
(task result and ground truth), with zero collisions, and its ~result_file record must agree with the ground truth
and the reset (start pose, block start pose, verdict, durations summing to the elapsed time).

Parameters (private): ~world; ~seeds (list); ~blocks (list of [x, y, yaw], one per seed); ~result_file (task_node's
~result_file); ~sim_time_limit_s (500, per delivery).
"""
import math
import sys
import time
import unittest

import rospy
import rostest

from alandr.sim.world import load_world
from check_task_common import TaskHarness, read_result_file


class RepeatTest(unittest.TestCase):
    def test_two_deliveries_in_one_stack(self):
        rospy.init_node('check_task_repeat')
        world_path = rospy.get_param('~world')
        world = load_world(world_path)
        seeds = rospy.get_param('~seeds')
        blocks = rospy.get_param('~blocks')
        result_file = rospy.get_param('~result_file')
        limit = rospy.get_param('~sim_time_limit_s', 500.0)
        harness = TaskHarness()
        for k, seed in enumerate(seeds):
            reset = harness.reset_trial(seed)
            harness.place_block(*blocks[k])
            sent_wall = time.time()
            finished, result, sim_s, wall_s = harness.deliver(world_path, limit)
            label = f'delivery {k + 1} (seed {seed})'
            self.assertTrue(finished, f'{label}: no result within {limit:.0f} s of sim time')
            self.assertIsNotNone(result, f'{label}: no result')
            verdict = harness.verdict(world)
            rospy.loginfo(f'check_task_repeat: {label}: ground truth {verdict}')
            self.assertTrue(result.success, f'{label}: task failed: {result.reason}')
            self.assertTrue(verdict.success, f'{label}: {verdict.reason}')
            with harness.lock:
                collisions = harness.collisions
            self.assertEqual(collisions, 0, f'{label}: {collisions} collision contacts')
            record = read_result_file(result_file, sent_wall)
            self.assertTrue(record['success'], f'{label}: result file {record}')
            self.assertEqual(record['reason'], '')
            self.assertTrue(record['verdict']['success'] and record['verdict']['on_table']
                            and record['verdict']['at_rest'], f'{label}: result file verdict {record["verdict"]}')
            self.assertLessEqual(record['verdict']['distance_m'], world.dropoff.tolerance)
            self.assertAlmostEqual(record['verdict']['distance_m'], verdict.distance_m, delta=0.01)
            self.assertEqual(record['collisions'], 0)
            self.assertAlmostEqual(record['elapsed'], result.elapsed, delta=1e-6)
            self.assertAlmostEqual(sum(record['state_durations'].values()), record['elapsed'], delta=2.0)
            self.assertGreater(record['wall_s'], 0.0)
            start = record['start_pose']
            self.assertAlmostEqual(start['x'], reset.robot_x, delta=1e-3)
            self.assertAlmostEqual(start['y'], reset.robot_y, delta=1e-3)
            self.assertAlmostEqual(math.remainder(start['yaw'] - reset.robot_yaw, 2 * math.pi), 0.0, delta=1e-3)
            block = record['block_start_pose']
            self.assertAlmostEqual(block['x'], blocks[k][0], delta=0.01)
            self.assertAlmostEqual(block['y'], blocks[k][1], delta=0.01)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_task_repeat', RepeatTest, sys.argv)
