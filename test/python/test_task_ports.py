# SPDX-License-Identifier: BSD-3-Clause
"""task_node's port adapter (alandr.nodes.task_ports) and watchdog (alandr.nodes.liveness) without a ROS master:
fake action clients and subscribers stand for the servers, a tf2 buffer holds the frames."""
import doctest
import math
import types

import pytest
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.msg import ArmGoal, ArmResult, NavigateResult
from alandr.nodes import liveness, nav_common, task_ports
from alandr.nodes.task_node import TaskNodeParams
from alandr.robot import load_robot
from alandr.sim.world import load_world
from alandr.task.approach import ApproachParams
from alandr.task.machine import StateFailure
from alandr.task.survey import SurveyParams, SurveyPlan, SurveyStop


def conn(callerid):
    return types.SimpleNamespace(callerid_pub=callerid, endpoint_id=callerid)


def subscriber(*callerids):
    return types.SimpleNamespace(impl=types.SimpleNamespace(connections=[conn(c) for c in callerids]))


class FakeClient:
    """A GoalClient whose server (node `server`) finishes each goal after `polls` waits."""

    def __init__(self, server, result, polls=3):
        self.server, self.result, self.polls = server, result, polls
        self.goals, self.cancelled, self.left = [], 0, 0
        status = types.SimpleNamespace(_connection_header={'callerid': server},
                                       header=types.SimpleNamespace(stamp=rospy.Time.now()))
        self.status_sub = subscriber(server)
        self.action_client = types.SimpleNamespace(
            last_status_msg=status, status_sub=self.status_sub,
            pub_goal=types.SimpleNamespace(impl=types.SimpleNamespace(has_connection=lambda who: True)))

    def send_goal(self, goal, **_):
        self.goals.append(goal)
        self.left = self.polls

    def wait_for_result(self, timeout):
        self.left -= 1
        return self.left <= 0

    def get_state(self):
        return GoalStatus.SUCCEEDED

    def get_result(self):
        return self.result

    def cancel_goal(self):
        self.cancelled += 1
        self.left = 10 ** 6     # a cancelled goal never finishes here

    def stop_tracking_goal(self):
        pass

    def die(self):
        self.status_sub.impl.connections.clear()    # the kernel closed the dead server's sockets


def transform(parent, child, x, y, yaw, stamp=0.0):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp = rospy.Time.from_sec(stamp)
    t.transform.translation.x, t.transform.translation.y = x, y
    nav_common.set_yaw(t.transform.rotation, yaw)
    return t


@pytest.fixture(scope='module')
def planner():
    return GraspPlanner(load_ur3(), load_robot())


@pytest.fixture
def node(planner):
    rospy.rostime.set_rostime_initialized(True)  # wall-clock rospy time without init_node (no master in pytest)
    buffer = tf2_ros.Buffer(debug=False)
    buffer.set_transform_static(transform('map', 'world', 0.0, 0.0, 0.0), '/slam_node')
    buffer.set_transform_static(transform('map', 'base_link', -1.0, -0.2, 0.0), '/sim_node')
    grid = OccupancyGrid()
    grid.info.resolution, grid.info.width, grid.info.height = 0.05, 200, 160
    grid.info.origin.position.x, grid.info.origin.position.y = -5.0, -4.0
    grid.data = [0] * (200 * 160)
    n = types.SimpleNamespace(
        params=TaskNodeParams(), tf=buffer, tf_listener=types.SimpleNamespace(tf_sub=subscriber('/slam_node')),
        map_msg=grid, grasp_planner=planner, robot=planner.robot, survey_params=SurveyParams(),
        approach_params=ApproachParams(),
        navigate=FakeClient('/planner_node', NavigateResult(success=True)),
        arm=FakeClient('/arm_node', ArmResult(success=True)), suction_sub=subscriber('/sim_node'),
        suction_from='/sim_node', last_block=None, preempt=False, keep_out=[])
    n.preempt_requested = lambda: n.preempt
    n.set_keep_out = n.keep_out.append
    n.show = lambda **_: None
    return n


@pytest.fixture
def ports(node):
    return task_ports.RosPorts(node, load_world('worlds/scene1.yaml'), 0.0)


def test_a_preempted_survey_still_takes_the_arm_back_to_transit(ports, node, monkeypatch):
    # the finally of survey_block waited with preemption on: the transit goal was cancelled at once and Preempted
    # raised inside the finally, leaving the arm in its survey pose
    stop = SurveyStop(pose=(-0.5, -0.2, 0.0), aims=[(0.3, -0.2)], covers=1)
    monkeypatch.setattr(task_ports, 'plan_survey', lambda *a, **k: SurveyPlan([stop], 0, 1))
    node.preempt = True
    with pytest.raises(task_ports.Preempted):
        ports.survey_block(60.0)
    transit = node.arm.goals[-1]
    assert transit.type == ArmGoal.JOINTS and list(transit.joints) == pytest.approx(
        list(node.grasp_planner.model.transit))
    assert node.arm.cancelled == 0 and node.arm.left <= 0, 'the transit goal must run to its end'
    assert node.keep_out[0] and node.keep_out[-1] == [], 'the keep-out area is set, then cleared'


def test_the_drive_to_a_seen_block_keeps_out_of_its_square_and_clears_it(ports, node):
    node.last_block = (0.6, -0.2)
    choice = ports.choose_approach(node.last_block, 'pick')
    assert choice.ok, choice.reason
    assert ports.drive_to(choice.value, 60.0).ok
    assert len(node.keep_out) == 2 and node.keep_out[-1] == [], 'set for the drive, then cleared'
    square = node.keep_out[0]
    half = ports.world.block.size / 2
    assert [min(v[0] for v in square), max(v[0] for v in square)] == pytest.approx([0.6 - half, 0.6 + half])
    assert [min(v[1] for v in square), max(v[1] for v in square)] == pytest.approx([-0.2 - half, -0.2 + half])
    for target, purpose in (((0.9, -0.2), 'pick'), (ports.dropoff_point(), 'place')):    # a search centre
        node.keep_out.clear()
        choice = ports.choose_approach(target, purpose)
        assert choice.ok, choice.reason
        assert ports.drive_to(choice.value, 60.0).ok
        assert node.keep_out == []


def test_a_lost_arm_server_ends_a_navigate_wait_naming_it(ports, node):
    node.navigate.polls = 10 ** 6           # a long drive
    calls = [0]
    wait = node.navigate.wait_for_result

    def wait_and_kill(timeout):
        calls[0] += 1
        if calls[0] == 3:
            node.arm.die()                  # arm_node killed while the block is carried
        return wait(timeout)
    node.navigate.wait_for_result = wait_and_kill
    with pytest.raises(StateFailure, match=r'^arm: action server /arm went away \(/arm_node disconnected\)$'):
        ports.turn_to(math.pi / 2, 300.0)
    assert calls[0] == 3, 'noticed at the first poll after the loss'
    assert node.navigate.cancelled == 1, 'the drive is cancelled'


def test_a_lost_suction_signal_and_a_stale_tf_link_are_faults(ports, node):
    node.params.tf_stale_timeout_s = 3.0
    assert ports.fault() == ''
    node.suction_sub.impl.connections.clear()
    assert ports.fault() == '/suction/state: its publisher /sim_node went away (no suction signal)'
    node.suction_sub.impl.connections.append(conn('/sim_node'))
    now = rospy.get_time()
    node.tf.set_transform(transform('map', 'odom', 0.0, 0.0, 0.0, now - 4.0), '/slam_node')
    node.tf.set_transform(transform('odom', 'base_link', 0.0, 0.0, 0.0, now), '/sim_node')
    node.tf_listener.tf_sub.impl.connections.append(conn('/sim_node'))
    fault = ports.fault()
    assert fault.startswith('tf map -> odom: no update for 4.0 s (last from /slam_node'), fault
    with pytest.raises(StateFailure, match='tf map -> odom'):
        ports.wait_ready(5.0)


def test_a_tf_publisher_gone_is_a_fault_at_once(node):
    now = rospy.get_time()
    node.tf.set_transform(transform('map', 'odom', 0.0, 0.0, 0.0, now), '/slam_node')
    node.tf.set_transform(transform('odom', 'base_link', 0.0, 0.0, 0.0, now), '/sim_node')
    listener = types.SimpleNamespace(tf_sub=subscriber('/slam_node', '/sim_node'))
    assert liveness.tf_fault(node.tf, listener, 'map', 'base_link', 3.0) == ''
    listener.tf_sub.impl.connections.pop(0)             # slam_node killed
    fault = liveness.tf_fault(node.tf, listener, 'map', 'base_link', 3.0)
    assert fault.startswith('tf map -> odom: its publisher /slam_node went away (no /tf connection'), fault
    assert liveness.tf_fault(node.tf, listener, 'map', 'world', 3.0) == '', 'static links never go stale'


def test_the_tf_watch_parses_the_frames_only_when_the_chain_may_be_lost(node, monkeypatch):
    def chain(map_odom_age):
        now, buffer = rospy.get_time(), tf2_ros.Buffer(debug=False)
        buffer.set_transform(transform('map', 'odom', 0.0, 0.0, 0.0, now - map_odom_age), '/slam_node')
        buffer.set_transform(transform('odom', 'base_link', 0.0, 0.0, 0.0, now), '/sim_node')
        return buffer
    listener = types.SimpleNamespace(tf_sub=subscriber('/slam_node', '/sim_node'))
    parsed = []
    monkeypatch.setattr(liveness, 'tf_links', lambda buffer: parsed.append(1) or liveness.yaml.safe_load(
        buffer.all_frames_as_yaml()))
    fresh = chain(0.0)
    watch = liveness.TfWatch(fresh, listener, 'map', 'base_link')
    assert [watch.fault(3.0) for _ in range(5)] == [''] * 5 and not parsed, 'fresh and connected: no parse'
    assert liveness.TfWatch(fresh, listener, 'map', 'nowhere').fault(3.0) == '', 'not published yet'
    listener.tf_sub.impl.connections.pop(0)             # slam_node killed
    assert watch.fault(3.0).startswith('tf map -> odom: its publisher /slam_node went away'), 'at once'
    listener.tf_sub.impl.connections.append(conn('/slam_node'))
    stale = chain(4.0)
    watch = liveness.TfWatch(stale, listener, 'map', 'base_link')
    parsed.clear()
    assert watch.fault(10.0) == '' and not parsed
    fault = watch.fault(3.0)
    assert fault.startswith('tf map -> odom: no update for 4.0 s') and parsed, fault


def test_stale_links_on_both_sides_of_the_chain():
    frames = {'odom': {'parent': 'map', 'broadcaster': '/slam_node', 'most_recent_transform': 14.0},
              'base_link': {'parent': 'odom', 'broadcaster': '/sim_node', 'most_recent_transform': 10.0},
              'world': {'parent': 'map', 'broadcaster': '/x', 'most_recent_transform': 9.0}}
    assert liveness.stale_tf_link(frames, 'map', 'base_link', 15.0, 3.0).startswith(
        'tf odom -> base_link: no update for 5.0 s')
    assert liveness.stale_tf_link(frames, 'world', 'base_link', 15.0, 3.0).startswith('tf odom -> base_link'), \
        'the source side first'
    assert liveness.stale_tf_link(frames, 'odom', 'world', 15.0, 3.0).startswith(
        'tf map -> world: no update for 6.0 s (last from /x')
    assert liveness.stale_tf_link(frames, 'map', 'base_link', 15.0, 0.0) == '', 'timeout 0: publisher loss only'
    assert liveness.stale_tf_link(frames, 'map', 'nowhere', 15.0, 3.0) == ''


def test_docstring_examples():
    failures, tried = doctest.testmod(liveness)
    assert tried > 0 and failures == 0
