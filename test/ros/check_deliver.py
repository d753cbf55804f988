#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/deliver.test: one full delivery succeeds, judged from ground truth, no collision, and
during SurveyBlock the base's footprint never overlaps the block region (where the block the lidar cannot see lies);
optionally, how the base moved while it followed a path (alandr.trials.tracking, as run_trials measures it).

Parameters (private):
  ~world: world file; ~block_x, ~block_y, ~block_yaw: where sim/set_block_pose puts the block (world, on the floor)
  ~sim_time_limit_s (600): sim seconds the delivery may take; ~wall_deadline_s (90): wall s for the stack to come up
  ~max_still_fraction, ~max_still_not_turning_fraction, ~min_mean_speed_mps (unset: not checked): bounds of
  still_fraction, still_fraction - turning_fraction (standing without turning in place) and mean_speed_mps over the
  delivery's follow_path goals (paths in map = world: SLAM starts at the known start pose)
Ground truth (sim/get_block_pose, /ground_truth) and sim/collisions are read for evaluation only.
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from std_msgs.msg import String, UInt32

from alandr.figures.geometry import yaw_from_quaternion
from alandr.msg import DeliverAction, DeliverGoal, FollowPathActionGoal, FollowPathActionResult
from alandr.nodes.action_client import GoalClient
from alandr.robot import load_robot
from alandr.sim.world import load_world
from alandr.srv import GetBlockPose, SetBlockPose
from alandr.task.approach import keep_out_violated
from alandr.task.evaluation import judge_delivery
from alandr.task.survey import region_box
from alandr.trials.tracking import TrialTracking


class DeliverTest(unittest.TestCase):
    def test_delivery(self):
        rospy.init_node('check_deliver')
        lock = threading.Lock()
        seen = {'collisions': None, 'states': [], 'survey_poses': 0, 'on_region': [], 'goal': None}
        tracking = TrialTracking()
        world_path = rospy.get_param('~world')
        world = load_world(world_path)
        r = world.block_region
        region = [region_box(((r.x[0], r.x[1]), (r.y[0], r.y[1])))]
        footprint = [tuple(load_robot().footprint)]

        def on_collisions(msg):
            with lock:
                seen['collisions'] = msg.data

        def on_state(msg):
            with lock:
                seen['states'].append(msg.data)

        def on_truth(msg):
            p = msg.pose.pose
            pose = (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))
            with lock:
                tracking.add(msg.header.stamp.to_sec(), pose)
                if seen['states'] and seen['states'][-1] == 'SurveyBlock':
                    seen['survey_poses'] += 1
                    if keep_out_violated(pose, footprint, region, 0.0):
                        seen['on_region'].append(pose)

        def on_follow_goal(msg):
            with lock:
                tracking.start([(p.pose.position.x, p.pose.position.y) for p in msg.goal.path.poses],
                               seen['states'][-1] if seen['states'] else '', msg.header.stamp.to_sec())
                seen['goal'] = msg.goal_id.id

        def on_follow_result(msg):
            with lock:
                if msg.status.goal_id.id == seen['goal']:
                    tracking.stop()

        rospy.Subscriber('follow_path/goal', FollowPathActionGoal, on_follow_goal, queue_size=10)
        rospy.Subscriber('follow_path/result', FollowPathActionResult, on_follow_result, queue_size=10)
        rospy.Subscriber('sim/collisions', UInt32, on_collisions)
        rospy.Subscriber('task/state', String, on_state)
        rospy.Subscriber('ground_truth', Odometry, on_truth, queue_size=20)
        client = GoalClient('deliver', DeliverAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(rospy.get_param('~wall_deadline_s', 90.0))),
                        'no deliver action server')
        rospy.wait_for_service('sim/set_block_pose', 30.0)
        placed = rospy.ServiceProxy('sim/set_block_pose', SetBlockPose)(
            x=rospy.get_param('~block_x'), y=rospy.get_param('~block_y'), z=0.0, yaw=rospy.get_param('~block_yaw'))
        self.assertTrue(placed.success, placed.message)
        start_sim, start_wall = rospy.get_time(), time.monotonic()
        limit = rospy.get_param('~sim_time_limit_s', 600.0)
        client.send_goal(DeliverGoal(world=world_path))
        finished = client.wait_for_result(rospy.Duration(limit))
        if not finished:
            client.cancel_goal()
        result = client.get_result()
        sim_s, wall_s = rospy.get_time() - start_sim, time.monotonic() - start_wall
        self.assertTrue(finished, f'no result within {limit:.0f} s of sim time; states {seen["states"]}')
        self.assertIsNotNone(result)
        durations = ', '.join(f'{n} {d:.1f}' for n, d in zip(result.state_names, result.state_durations) if d > 0)
        rospy.loginfo(f'check_deliver: task says success={result.success} reason={result.reason!r} in {sim_s:.1f} s '
                      f'sim, {wall_s:.1f} s wall ({durations})')
        get = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        a = get()
        rospy.sleep(1.0)
        b = get()
        speed = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) / max((b.stamp - a.stamp).to_sec(), 1e-6)
        verdict = judge_delivery(world, (b.x, b.y, b.z), speed)
        rospy.loginfo(f'check_deliver: ground truth: block at ({b.x:.3f}, {b.y:.3f}, {b.z:.3f}), '
                      f'{verdict.distance_m:.3f} m from the drop-off point: {verdict.success} {verdict.reason}')
        self.assertTrue(result.success, f'task failed: {result.reason}')
        self.assertTrue(verdict.success, verdict.reason)
        with lock:
            collisions = seen['collisions']
        self.assertIsNotNone(collisions, 'no sim/collisions message')
        self.assertEqual(collisions, 0, f'{collisions} collision contacts during the delivery')
        with lock:
            survey_poses, on_region = seen['survey_poses'], list(seen['on_region'])
        self.assertGreater(survey_poses, 0, f'no ground truth during SurveyBlock; states {seen["states"]}')
        self.assertEqual(on_region, [], 'the footprint overlapped the block region during SurveyBlock')
        with lock:
            motion = tracking.motion()
        rospy.loginfo('check_deliver: while following a path (%.1f s): still %.1f %% (turning in place %.1f %%), '
                      'mean speed %.3f m/s', motion['following_s'], 100 * motion['still_fraction'],
                      100 * motion['turning_fraction'], motion['mean_speed_mps'])
        if rospy.has_param('~max_still_fraction'):
            self.assertLessEqual(motion['still_fraction'], rospy.get_param('~max_still_fraction'), motion)
        if rospy.has_param('~max_still_not_turning_fraction'):
            self.assertLessEqual(motion['still_fraction'] - motion['turning_fraction'],
                                 rospy.get_param('~max_still_not_turning_fraction'), motion)
        if rospy.has_param('~min_mean_speed_mps'):
            self.assertGreaterEqual(motion['mean_speed_mps'], rospy.get_param('~min_mean_speed_mps'), motion)


if __name__ == '__main__':
    rostest.rosrun('alandr', 'check_deliver', DeliverTest, sys.argv)
