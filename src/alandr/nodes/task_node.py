# SPDX-License-Identifier: BSD-3-Clause
"""task_node: the delivery mission (alandr.task.delivery) over ROS, as the actionlib server `deliver`; the ports
the mission calls are alandr.nodes.task_ports.RosPorts, whose watchdog ends a delivery in Failed, with a reason
naming it, when an action server, the suction publisher or a tf link of map <- base_link is lost.
With ~auto_start the node runs one delivery at start-up, prints the result, judges it from ground truth
(sim/get_block_pose, evaluation only) and exits. Otherwise it serves one goal after another; each starts afresh
(see run_delivery). With ~result_file each delivery also writes a JSON record (see write_result_file); only then
(or with ~auto_start) the evaluation topics sim/collisions, sim/start_pose and sim/get_block_pose are read.
Its topics, actions, services, tf and parameters: docs/ros_api.md#task_node; the mission: docs/task.md.
"""
import dataclasses
import json
import math
import os
import sys
import threading
import time
import traceback

import actionlib
import rospy
import tf2_ros
from geometry_msgs.msg import Point32, PolygonStamped, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg
from std_msgs.msg import Bool, String, UInt32
from visualization_msgs.msg import Marker, MarkerArray

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.figures.geometry import yaw_from_quaternion
from alandr.msg import ArmAction, DeliverAction, DeliverFeedback, DeliverResult, NavigateAction
from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.nodes.task_ports import RosPorts
from alandr.robot import load_robot
from alandr.sim.world import load_world, resolve_world_path
from alandr.task import approach as approach_core
from alandr.task.delivery import DeliveryParams, build_delivery, format_result
from alandr.task.machine import Context
from alandr.task.survey import SurveyParams


@dataclasses.dataclass
class TaskNodeParams:
    world: str = 'worlds/scene1.yaml'
    global_frame: str = 'map'
    world_frame: str = 'world'
    robot_frame: str = 'base_link'
    auto_start: bool = False
    server_wait_s: float = 60.0        # wall s for navigate/arm servers at start-up
    min_start_time_s: float = 0.0      # sim s: Initialise waits until the clock reaches this (see config/task.yaml)
    fresh_map_s: float = 0.5           # sim s: Initialise waits for a map stamped this long after the goal started
    static_map: bool = False           # the map never changes (map_server, amcl mode): accept it whatever its stamp
    result_file: str = ''              # JSON record of each delivery ('' = none)
    world_priors: bool = True          # the room's walls and the table (world file) are obstacles for the task
    table_margin_m: float = 0.12       # approach poses keep this from the table (exact; the follower stops at 0.02 m)
    table_grow_m: float = 0.05         # the table prior is this much larger than the world file's box
    place_shift_m: float = 0.08        # the block is put this much nearer the table's edge than the drop-off point
    place_inset_m: float = 0.07        # ... but its centre at least this far inside the edge
    place_steps: int = 4               # Release tries the drop-off point first, then points on the way to the
    # shifted one in place_steps steps (the arm refuses an unreachable place point before any motion)
    survey: bool = True                # SurveyBlock: oblique looks from outside the block region first
    keep_out_margin_m: float = 0.05    # SurveyBlock: plans keep the robot's circle off the block region grown by
    # this (< 0: no keep-out area)
    block_keep_out_m: float = 0.0      # TravelToBlock: plans keep the robot's circle off the seen block's square
    # grown by this, and the docking stretch its footprint (< 0: no keep-out area)
    dock_checks: int = 12              # candidates per map pass checked for a docking plan before giving up
    view_before_place: bool = False    # viewpoints also before a drop-off approach over unknown cells
    server_silence_s: float = 60.0     # sim s without server status = gone (a dead one's connection drops at once)
    tf_stale_timeout_s: float = 10.0   # sim s without an update of a tf link map <- base_link = lost (<= 0: only a
    # publisher whose /tf connection dropped counts)
    coverage_margin_m: float = 0.5     # map coverage is measured over the block region grown by this
    mapping_views: int = 3             # Initialise's mapping pass looks from this many headings 360 deg / n apart
    # (the start's included): 3 see all around with the 160 deg lidar
    footprint_margin_m: float = 0.03   # clearance of approach poses from mapped obstacles
    yaw_tolerance_rad: float = 0.1     # Reorient does nothing when the base is already this close
    search_step_m: float = 0.15        # LOOK grid spacing when the camera sees no blob at the expected point
    search_rings: int = 1
    search_cover_m: float = 0.3        # SearchBlock: spacing of the search centres over the block region
    view_distances_m: tuple = (1.0, 1.25, 1.5)  # viewpoints around a target whose approach lies over unknown cells
    view_attempts: int = 3
    view_tolerance_m: float = 0.5      # navigate tolerance of the viewpoint
    settle_s: float = 1.0              # sim s between the two ground-truth reads of the verdict


class TaskNode:
    def __init__(self):
        self.params = nav_common.read_params(TaskNodeParams())
        self.delivery_params = nav_common.read_params(DeliveryParams())
        self.approach_params = nav_common.read_params(approach_core.ApproachParams())
        self.survey_params = nav_common.read_params(SurveyParams(), prefix='survey_')
        self.robot = load_robot()
        self.grasp_planner = GraspPlanner(load_ur3(), self.robot)
        self.map_msg, self.suction, self.suction_from, self.last_block = None, False, None, None
        self.state, self.started = 'Idle', None
        self.lock = threading.Lock()
        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        self.state_pub = rospy.Publisher('task/state', String, queue_size=5, latch=True)
        self.marker_pub = rospy.Publisher('task/markers', MarkerArray, queue_size=2, latch=True)
        self.keep_out_pub = rospy.Publisher('keep_out', PolygonStamped, queue_size=2, latch=True)
        rospy.Subscriber('map', numpy_msg(OccupancyGrid), self._on_map, queue_size=1, buff_size=2 ** 24)
        self.suction_sub = rospy.Subscriber('suction/state', Bool, self._on_suction, queue_size=5)
        self.navigate = GoalClient('navigate', NavigateAction)
        self.arm = GoalClient('arm', ArmAction)
        from alandr.srv import LocateBlob
        self.locate = rospy.ServiceProxy('blob/locate', LocateBlob)
        self.server = actionlib.SimpleActionServer('deliver', DeliverAction, self._execute, auto_start=False)
        self._target = self._pose = None
        self.collisions, self.start_pose = None, None     # evaluation only (the result file)
        if self.params.result_file or self.params.auto_start:
            rospy.Subscriber('sim/collisions', UInt32, self._on_collisions, queue_size=5)
            rospy.Subscriber('sim/start_pose', PoseStamped, self._on_start_pose, queue_size=2)
        self.publish_state('Idle')
        self.set_keep_out([])   # none left over from a task_node that died during a survey

    def set_keep_out(self, vertices):
        """The area (x, y) vertices in ~world_frame, for planner_node's plans to keep clear of; [] clears it."""
        msg = PolygonStamped()
        msg.header.frame_id, msg.header.stamp = self.params.world_frame, rospy.Time.now()
        msg.polygon.points = [Point32(x=x, y=y, z=0.0) for x, y in vertices]
        self.keep_out_pub.publish(msg)

    def _on_collisions(self, msg):
        self.collisions = int(msg.data)

    def _on_start_pose(self, msg):
        p = msg.pose
        self.start_pose = (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))

    def _on_map(self, msg):
        self.map_msg = msg

    def _on_suction(self, msg):
        self.suction, self.suction_from = msg.data, getattr(msg, '_connection_header', {}).get('callerid')

    def preempt_requested(self):
        return self.server.is_active() and self.server.is_preempt_requested()

    def wait_servers(self):
        for name, client in (('navigate', self.navigate), ('arm', self.arm)):
            if not client.wait_for_server(rospy.Duration(self.params.server_wait_s)):
                raise RuntimeError(f'task_node: no {rospy.resolve_name(name)} action server within '
                                   f'{self.params.server_wait_s:.0f} s')

    def publish_state(self, state):
        self.state = state
        self.state_pub.publish(String(data=state))
        self.show()

    def show(self, target=None, pose=None):
        if target is not None:
            self._target, self._pose = target, pose
        markers = MarkerArray()
        text = Marker(ns='task', id=0, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
        text.header.frame_id = self.params.robot_frame
        text.pose.position.z, text.pose.orientation.w = 1.2, 1.0
        text.scale.z = 0.2
        text.color.r = text.color.g = text.color.b = text.color.a = 1.0
        text.text = self.state
        markers.markers.append(text)
        if self._target is not None:
            m = Marker(ns='task', id=1, type=Marker.SPHERE, action=Marker.ADD)
            m.header.frame_id = self.params.world_frame
            m.pose.position.x, m.pose.position.y, m.pose.orientation.w = self._target[0], self._target[1], 1.0
            m.scale.x = m.scale.y = m.scale.z = 0.08
            m.color.g = m.color.a = 1.0
            markers.markers.append(m)
        if self._pose is not None:
            a = Marker(ns='task', id=2, type=Marker.ARROW, action=Marker.ADD)
            a.header.frame_id = self.params.world_frame
            a.pose.position.x, a.pose.position.y = self._pose[0], self._pose[1]
            a.pose.orientation.z, a.pose.orientation.w = math.sin(self._pose[2] / 2), math.cos(self._pose[2] / 2)
            a.scale.x, a.scale.y, a.scale.z = 0.4, 0.05, 0.05
            a.color.b = a.color.a = 1.0
            markers.markers.append(a)
        self.marker_pub.publish(markers)

    def run_delivery(self, world_path='', block_xy=None):
        """One mission; returns DeliverResult.

        Nothing of an earlier mission is reused: new ports (failed approaches, viewpoint state), a new state
        machine context (blackboard, durations), no remembered block position or markers, a map stamped after
        this goal started (Initialise), the arm back in its transit configuration with the suction off."""
        world = load_world(resolve_world_path(world_path or self.params.world))
        start = rospy.get_time()
        self.last_block, self._target, self._pose = None, None, None
        ports = RosPorts(self, world, start, block_xy)

        def on_transition(state, reason, elapsed):
            label = state if state != 'Failed' else f'Failed: {reason}'
            rospy.loginfo(f'task_node: [{elapsed:7.1f} s] {label}')
            self.publish_state(label)
            if self.server.is_active():
                self.server.publish_feedback(DeliverFeedback(state=state, elapsed=elapsed))

        machine = build_delivery(ports, self.delivery_params, on_transition)
        run = machine.run(Context(clock=rospy.get_time))
        names = list(run.durations)
        return DeliverResult(success=run.success, reason=run.reason, state_names=names,
                             state_durations=[run.durations[n] for n in names], elapsed=rospy.get_time() - start)

    def deliver(self, world_path='', block_xy=None):
        """run_delivery, then (with ~result_file) the ground-truth verdict and the JSON record; (result, verdict)."""
        record = self.params.result_file or self.params.auto_start
        wall_start = time.monotonic()
        before = self.evaluation_snapshot() if record else None
        try:
            result = self.run_delivery(world_path, block_xy)
        except Exception as err:  # bad world file etc.: the goal fails, the node keeps serving
            rospy.logerr(f'task_node: delivery failed to start: {err}')
            result = DeliverResult(success=False, reason=f'Initialise: {err}')
        wall_s = time.monotonic() - wall_start
        verdict = None
        if record:
            try:
                verdict = self.judge(world_path)
            except (rospy.ROSException, rospy.ServiceException, ValueError) as err:
                rospy.logerr(f'task_node: no ground-truth verdict: {err}')
        if self.params.result_file:
            self.write_result_file(result, verdict, wall_s, before, world_path)
        return result, verdict

    def evaluation_snapshot(self):
        """Ground truth at the start of a delivery (evaluation only): collision count, start and block poses."""
        from alandr.srv import GetBlockPose
        block = None
        try:
            rospy.wait_for_service('sim/get_block_pose', 5.0)
            b = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)()
            block = (b.x, b.y, yaw_from_quaternion(Quaternion(x=b.qx, y=b.qy, z=b.qz, w=b.qw)))
        except (rospy.ROSException, rospy.ServiceException) as err:
            rospy.logwarn(f'task_node: sim/get_block_pose: {err}')
        if self.start_pose is None:
            # latched, but our connection to sim_node may not stand yet when the first goal comes soon after start-up
            try:
                self._on_start_pose(rospy.wait_for_message('sim/start_pose', PoseStamped, timeout=5.0))
            except rospy.ROSException as err:
                rospy.logwarn(f'task_node: sim/start_pose: {err}')
        return {'collisions': self.collisions, 'start_pose': self.start_pose, 'block': block}

    def write_result_file(self, result, verdict, wall_s, before, world_path=''):
        """The JSON record of one delivery at ~result_file (keys: docs/task.md), written atomically."""
        def pose(p):
            return None if p is None else {'x': p[0], 'y': p[1], 'yaw': p[2]}
        collisions = self.collisions
        if collisions is not None and before['collisions'] is not None and collisions >= before['collisions']:
            collisions -= before['collisions']      # counted since the sim's start or last reset
        record = {
            'success': bool(result.success),
            'reason': result.reason,
            'elapsed': result.elapsed,
            'wall_s': wall_s,
            'state_durations': dict(zip(result.state_names, result.state_durations)),
            'verdict': None if verdict is None else {
                'success': verdict.success, 'reason': verdict.reason, 'distance_m': verdict.distance_m,
                'on_table': verdict.on_table, 'at_rest': verdict.at_rest},
            'collisions': collisions,
            'start_pose': pose(before['start_pose']),
            'block_start_pose': pose(before['block']),
            'world': str(resolve_world_path(world_path or self.params.world)),
        }
        path = os.path.abspath(os.path.expanduser(self.params.result_file))
        try:
            text = json.dumps(record, indent=2) + '\n'
        except (TypeError, ValueError) as err:      # a value JSON cannot hold: say so, keep serving
            rospy.logerr(f'task_node: cannot encode the result for ~result_file {path}: {err}')
            return
        tmp = f'{path}.tmp{os.getpid()}'
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(tmp, 'w') as f:
                f.write(text)
            os.replace(tmp, path)
            rospy.loginfo(f'task_node: result written to {path}')
        except OSError as err:
            rospy.logerr(f'task_node: cannot write ~result_file {path}: {err}')

    def _execute(self, goal):
        result, _ = self.deliver(goal.world, (goal.block_x, goal.block_y) if goal.has_block_xy else None)
        if self.server.is_preempt_requested():
            self.server.set_preempted(result, result.reason)
        elif result.success:
            self.server.set_succeeded(result)
        else:
            self.server.set_aborted(result, result.reason)

    def judge(self, world_path=''):
        """Ground-truth verdict (evaluation only): alandr.task.evaluation.judge_delivery on sim/get_block_pose."""
        from alandr.srv import GetBlockPose
        from alandr.task.evaluation import judge_delivery
        world = load_world(resolve_world_path(world_path or self.params.world))
        rospy.wait_for_service('sim/get_block_pose', 10.0)
        get = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        a = get()
        rospy.sleep(self.params.settle_s)
        b = get()
        dt = max((b.stamp - a.stamp).to_sec(), 1e-6)
        speed = math.sqrt((b.x - a.x) ** 2 + (b.y - a.y) ** 2 + (b.z - a.z) ** 2) / dt
        return judge_delivery(world, (b.x, b.y, b.z), speed)


def main():
    rospy.init_node('task_node')
    try:
        node = TaskNode()
        node.wait_servers()
    except (ValueError, RuntimeError) as err:
        rospy.logfatal(str(err))
        sys.exit(2)
    if not node.params.auto_start:
        node.server.start()
        rospy.loginfo('task_node: deliver action server ready')
        rospy.spin()
        return
    try:
        result, verdict = node.deliver()
    except Exception:       # a bug must end the (required) node, never leave the launch waiting
        rospy.logfatal(f'task_node: the delivery raised:\n{traceback.format_exc()}')
        rospy.signal_shutdown('delivery raised')
        sys.exit(2)
    print(format_result(result), flush=True)
    if verdict is None:
        rospy.signal_shutdown('delivery finished')
        sys.exit(1)
    print(f'deliver: ground truth: {"SUCCESS" if verdict.success else "FAILURE " + verdict.reason} '
          f'(block {verdict.distance_m:.3f} m from the drop-off point)', flush=True)
    rospy.signal_shutdown('delivery finished')
    sys.exit(0 if verdict.success else 1)
