# SPDX-License-Identifier: BSD-3-Clause
"""Node-side helpers of the navigation nodes, without a ROS master: action classes, the goal client, map and path
conversions, tf."""
import math

import numpy as np
import pytest
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid

from alandr.figures.geometry import yaw_from_quaternion
from alandr.nodes import nav_common
from alandr.nodes.planner_node import continued_plan, costmap_from_message, path_clearance
from alandr.planning.costmap import CostmapParams


def grid_message(width=20, height=10, yaw=0.0):
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.resolution = 0.1
    msg.info.width, msg.info.height = width, height
    msg.info.origin.position.x, msg.info.origin.position.y = -1.0, 2.0
    nav_common.set_yaw(msg.info.origin.orientation, yaw)
    data = np.zeros((height, width), np.int8)
    data[:, 12] = 100
    data[0, 0] = -1
    msg.data = data.ravel().tolist()
    return msg


def test_costmap_from_an_occupancy_grid_message():
    cm = costmap_from_message(grid_message(), CostmapParams(robot_radius_m=0.2))
    assert (cm.width, cm.height, cm.resolution, cm.origin) == (20, 10, 0.1, (-1.0, 2.0))
    assert cm.occupied[5, 12] and cm.unknown[0, 0]
    assert cm.is_lethal_world(-1.0 + 1.05, 2.5) and not cm.is_lethal_world(-1.0 + 0.55, 2.5)


def test_the_clearance_sent_with_a_path_is_the_distance_to_the_nearest_obstacle_beyond_the_robot_radius():
    cm = costmap_from_message(grid_message(), CostmapParams(robot_radius_m=0.2))    # the wall's cells: x = 0.2 m
    clearance = path_clearance(cm, [(-0.95, 2.5), (-0.35, 2.5), (0.05, 2.5)])       # cells 0, 6, 10
    assert clearance == pytest.approx([1.2 - 0.2, 0.6 - 0.2, 0.2 - 0.2])
    free = grid_message()
    free.data = [0] * len(free.data)
    assert path_clearance(costmap_from_message(free, CostmapParams()), [(0.0, 2.5)]) == [math.inf], 'no obstacle'


def test_rotated_or_inconsistent_maps_are_refused():
    with pytest.raises(ValueError, match='rotated'):
        costmap_from_message(grid_message(yaw=0.3), CostmapParams(robot_radius_m=0.2))
    bad = grid_message()
    bad.data = bad.data[:-1]
    with pytest.raises(ValueError, match='199 cells, expected 20 x 10'):
        costmap_from_message(bad, CostmapParams(robot_radius_m=0.2))


def test_path_message_headings_and_final_yaw():
    msg = nav_common.path_message(np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), 'map', rospy.Time(0), 3.0)
    yaws = [yaw_from_quaternion(p.pose.orientation) for p in msg.poses]
    assert yaws == pytest.approx([math.pi / 2, 0.0, 3.0])
    msg = nav_common.path_message(np.array([[0.0, 0.0], [1.0, 0.0]]), 'map', rospy.Time(0), headings=[0.7, 0.7])
    assert yaw_from_quaternion(msg.poses[0].pose.orientation) == pytest.approx(0.7)


def test_a_replan_from_the_leads_end_is_continued_by_the_lead():
    lead = np.array([(0.1, 0.0), (0.5, 0.0), (0.5, 0.4)])
    docked = np.array([(0.5, 0.4), (1.0, 0.4), (1.5, 0.4)])
    points, headings = continued_plan(lead, (docked, [0.0, 0.1, 0.1]))
    assert points.tolist() == [[0.1, 0.0], [0.5, 0.0], [0.5, 0.4], [1.0, 0.4], [1.5, 0.4]]
    assert headings == pytest.approx([0.0, math.pi / 2, 0.0, 0.1, 0.1])
    points, headings = continued_plan(lead, (docked, None))
    assert len(points) == 5 and headings is None


def test_poses_in_another_frame_are_transformed_with_tf():
    rospy.rostime.set_rostime_initialized(True)  # wall-clock rospy time without init_node (no master in pytest)
    buffer = tf2_ros.Buffer(debug=False)  # no tf2_frames service: no master needed
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = 'map', 'world'
    t.transform.translation.x, t.transform.translation.y = 1.0, 2.0
    nav_common.set_yaw(t.transform.rotation, math.pi / 2)
    buffer.set_transform_static(t, 'test')
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x = 1.0
    nav_common.set_yaw(goal.pose.orientation, 0.25)
    x, y, yaw = nav_common.pose_in(buffer, goal, 'map', 0.1)
    assert (x, y, yaw) == pytest.approx((1.0, 3.0, math.pi / 2 + 0.25))
    goal.pose.orientation.w = 0.0
    goal.pose.orientation.z = 0.0
    assert nav_common.pose_in(buffer, goal, 'map', 0.1)[2] is None, 'all-zero orientation: no yaw'
    goal.header.frame_id = 'nowhere'
    with pytest.raises(nav_common.PoseUnavailable, match='nowhere'):
        nav_common.pose_in(buffer, goal, 'map', 0.0)


def test_a_start_inside_the_keep_out_area_plans_without_it():
    from alandr.nodes.planner_node import plan_keeping_out
    from alandr.planning import astar
    from alandr.planning.costmap import Costmap
    grid = np.zeros((40, 60), np.int8)  # 3 m x 2 m, free; keep-out 0.8 m wide across the middle up to y = 1.5
    area = [(1.1, -0.1), (1.9, -0.1), (1.9, 1.5), (1.1, 1.5)]
    cm = Costmap(grid, 0.05, params=CostmapParams(robot_radius_m=0.2), keep_out=[area])

    def plan(start):
        return plan_keeping_out(lambda c: astar.plan(c, start, (2.8, 0.3)), cm)

    result, dropped = plan((0.3, 0.3))
    assert not dropped and result.path[:, 1].max() > 1.5, 'around the keep-out area'
    assert not any(cm.keep_out[cm.world_to_cell(x, y)[::-1]] for x, y in result.path)
    result, dropped = plan((1.5, 0.3))
    assert dropped and result.path[-1].tolist() == [2.8, 0.3]
    with pytest.raises(astar.PlanningError, match='goal_in_obstacle'):
        plan_keeping_out(lambda c: astar.plan(c, (0.3, 0.3), (1.5, 0.3)), cm)


def test_the_follower_takes_a_goal_that_preempts_its_goal_at_once():
    from alandr.nodes.follower_node import serve_goals

    class Server:
        """SimpleActionServer's goal queue: a goal sent while one runs waits until accepted."""
        def __init__(self):
            self.waiting = []

        def is_new_goal_available(self):
            return bool(self.waiting)

        def accept_new_goal(self):
            return self.waiting.pop(0)

    server, ran = Server(), []

    def run(goal):          # the first goal is preempted by 'replan', which is preempted by 'brake'
        ran.append(goal)
        server.waiting.extend({'first': ['replan'], 'replan': ['brake']}.get(goal, []))

    serve_goals(server, 'first', run)
    assert ran == ['first', 'replan', 'brake'] and not server.waiting
    serve_goals(server, 'alone', run)
    assert ran[-1] == 'alone' and len(ran) == 4


def goal_client(monkeypatch, action_client):
    """A GoalClient on a stand-in ActionClient (no master); the stock callbacks record what reaches them."""
    import threading

    import actionlib
    from alandr.nodes.action_client import GoalClient

    forwarded, errors = [], []
    monkeypatch.setattr(actionlib.SimpleActionClient, '_handle_transition', lambda self, gh: forwarded.append(gh))
    monkeypatch.setattr(actionlib.SimpleActionClient, '_handle_feedback',
                        lambda self, gh, fb: forwarded.append((gh, fb)))
    monkeypatch.setattr(rospy, 'logerr', lambda *a, **k: errors.append(a))
    client = GoalClient.__new__(GoalClient)
    client._handle_lock = threading.RLock()
    client.action_client = action_client
    client.gh = None
    return client, forwarded, errors


def test_goal_client_drops_late_callbacks_of_a_replaced_goal(monkeypatch):
    """The status and feedback of a replaced goal are dropped without an ERROR; those of the tracked goal reach the
    stock SimpleActionClient."""
    import types

    client, forwarded, errors = goal_client(monkeypatch, types.SimpleNamespace(ns='navigate'))
    tracked, replaced = object(), object()
    client.gh = tracked
    client._handle_transition(replaced)
    client._handle_feedback(replaced, 'old feedback')
    assert forwarded == [] and errors == []
    client._handle_transition(tracked)
    client._handle_feedback(tracked, 'feedback')
    assert forwarded == [tracked, (tracked, 'feedback')]
    client.gh = None  # stop_tracking_goal()
    client._handle_transition(tracked)
    assert len(forwarded) == 2 and errors == []


def test_goal_client_keeps_a_result_that_arrives_while_the_goal_is_sent(monkeypatch):
    """actionlib issue #206: the server's answer can arrive before send_goal has recorded the goal's handle (a goal
    finished at once). The stock client drops it and its wait never ends; GoalClient's callback waits for the handle
    and passes the answer on."""
    import threading

    class InstantServer:
        ns = 'arm'

        def send_goal(self, goal, transition_cb, feedback_cb):
            self.handle = object()
            self.thread = threading.Thread(target=transition_cb, args=(self.handle,))
            self.thread.start()  # the DONE transition, on the subscriber's thread, before this returns
            self.thread.join(0.2)
            return self.handle

    server = InstantServer()
    client, forwarded, errors = goal_client(monkeypatch, server)
    client.send_goal('goal')
    server.thread.join(5.0)
    assert not server.thread.is_alive()
    assert forwarded == [server.handle] and errors == []
