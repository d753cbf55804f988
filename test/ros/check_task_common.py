# SPDX-License-Identifier: BSD-3-Clause
"""Helpers of the task rostest checkers (test/ros/check_task_*.py): the trial reset contract, goals, ground truth.

The reset contract between deliveries in one running stack (what run_trials does; docs/task.md):
  1. sim/reset(seed): new robot start and block pose (odometry and the collision counter zeroed);
  2. publish initialpose (frame map; map = world under SLAM) at the returned robot pose, once slam_node (or the
     localiser) is subscribed, so it restarts there;
  3. send the next deliver goal (task_node waits for a map made after the goal started).
Ground truth (sim/get_block_pose, sim/collisions) is read for evaluation only.
"""
import json
import math
import os
import threading
import time

import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from std_msgs.msg import String, UInt32

from alandr.msg import DeliverAction, DeliverGoal
from alandr.nodes.action_client import GoalClient
from alandr.srv import GetBlockPose, ResetSim, SetBlockPose
from alandr.task.evaluation import judge_delivery
from waiting import wait_for


class TaskHarness:
    """Subscriptions, the deliver client and the reset contract for one checker."""

    def __init__(self, wall_deadline_s=90.0):
        self.lock = threading.Lock()
        self.collisions, self.states = None, []
        rospy.Subscriber('sim/collisions', UInt32, self._on_collisions)
        rospy.Subscriber('task/state', String, self._on_state)
        self.initialpose = rospy.Publisher('initialpose', PoseWithCovarianceStamped, queue_size=1, latch=True)
        self.client = GoalClient('deliver', DeliverAction)
        if not self.client.wait_for_server(rospy.Duration(wall_deadline_s)):
            raise AssertionError('no deliver action server')
        for name in ('sim/reset', 'sim/set_block_pose', 'sim/get_block_pose'):
            rospy.wait_for_service(name, 30.0)

    def _on_collisions(self, msg):
        with self.lock:
            self.collisions = msg.data

    def _on_state(self, msg):
        with self.lock:
            self.states.append((rospy.get_time(), msg.data))

    def state_seen(self, prefix, since=0.0):
        with self.lock:
            return any(s.startswith(prefix) and t >= since for t, s in self.states)

    def reset_trial(self, seed, wait_s=30.0):
        """sim/reset(seed), then initialpose at the new start; returns the ResetSim response."""
        reply = rospy.ServiceProxy('sim/reset', ResetSim)(seed=seed)
        if not reply.success:
            raise AssertionError(f'sim/reset({seed}): {reply.message}')
        wait_for(lambda: self.initialpose.get_num_connections() > 0, 'a subscriber of initialpose', wait_s)
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = 'map'
        msg.header.stamp = rospy.Time.now()
        msg.pose.pose.position.x, msg.pose.pose.position.y = reply.robot_x, reply.robot_y
        msg.pose.pose.orientation.z = math.sin(reply.robot_yaw / 2)
        msg.pose.pose.orientation.w = math.cos(reply.robot_yaw / 2)
        for i, v in ((0, 0.01), (7, 0.01), (35, 0.01)):
            msg.pose.covariance[i] = v
        self.initialpose.publish(msg)
        rospy.loginfo(f'check_task: trial seed {seed}: robot ({reply.robot_x:.2f}, {reply.robot_y:.2f}, '
                      f'{reply.robot_yaw:.2f}), block ({reply.block_x:.2f}, {reply.block_y:.2f})')
        return reply

    def place_block(self, x, y, yaw):
        placed = rospy.ServiceProxy('sim/set_block_pose', SetBlockPose)(x=x, y=y, z=0.0, yaw=yaw)
        if not placed.success:
            raise AssertionError(f'sim/set_block_pose: {placed.message}')

    def deliver(self, world_path, sim_limit_s, feedback_cb=None):
        """Send a goal and wait; returns (finished, result, sim_s, wall_s)."""
        start_sim, start_wall = rospy.get_time(), time.monotonic()
        self.client.send_goal(DeliverGoal(world=world_path), feedback_cb=feedback_cb)
        finished = self.client.wait_for_result(rospy.Duration(sim_limit_s))
        if not finished:
            self.client.cancel_goal()
        result = self.client.get_result()
        sim_s, wall_s = rospy.get_time() - start_sim, time.monotonic() - start_wall
        if result is not None:
            durations = ', '.join(f'{n} {d:.1f}' for n, d in zip(result.state_names, result.state_durations) if d)
            rospy.loginfo(f'check_task: success={result.success} reason={result.reason!r} in {sim_s:.1f} s sim, '
                          f'{wall_s:.1f} s wall ({durations})')
        return finished, result, sim_s, wall_s

    def verdict(self, world):
        get = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        a = get()
        rospy.sleep(1.0)
        b = get()
        speed = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) / max((b.stamp - a.stamp).to_sec(), 1e-6)
        return judge_delivery(world, (b.x, b.y, b.z), speed)


def read_result_file(path, after_wall):
    """The JSON record task_node wrote at path, which must be newer than after_wall (time.time())."""
    if not os.path.exists(path):
        raise AssertionError(f'no result file {path}')
    if os.path.getmtime(path) < after_wall:
        raise AssertionError(f'result file {path} was not rewritten for this goal')
    with open(path) as f:
        return json.load(f)
