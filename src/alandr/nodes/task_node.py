# SPDX-License-Identifier: BSD-3-Clause
"""task_node: the delivery mission (alandr.task.delivery) over ROS, as the actionlib server `deliver`.

  action deliver (alandr/Deliver, server)   goal: world file (empty = ~world); feedback: state, elapsed (sim s)
  action navigate (alandr/Navigate, client) drive to approach poses (docking) and turn in place
  action arm (alandr/Arm, client)           PICK, LOOK, PLACE
  srv blob/locate (alandr/LocateBlob)       search for the block after LOOK goals
  sub map (nav_msgs/OccupancyGrid)          coverage and the footprint check of approach poses
  sub suction/state (std_msgs/Bool)         holding()
  pub task/state (std_msgs/String, latched) the current state ("Done", "Failed: <reason>" at the end)
  pub task/markers (visualization_msgs/MarkerArray) the state as text over the robot, the target and approach pose
tf: ~global_frame (map) <- ~world_frame (world) and <- ~robot_frame (base_link); never /ground_truth.
With ~auto_start the node runs one delivery at start-up, prints the result, judges it from ground truth
(sim/get_block_pose, evaluation only) and exits.
"""
import dataclasses
import math
import sys
import threading
import time

import actionlib
import numpy as np
import rospy
import tf2_geometry_msgs  # noqa: F401  (registers PointStamped with tf2)
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Bool, String
from visualization_msgs.msg import Marker, MarkerArray

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.msg import (ArmAction, ArmGoal, DeliverAction, DeliverFeedback, DeliverGoal as DeliverGoalMsg,
                        DeliverResult, NavigateAction,
                        NavigateGoal)
from alandr.nodes import nav_common
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.planning.docking import footprint_collides, robot_rectangles
from alandr.robot import load_robot
from alandr.sim.world import load_world, resolve_world_path
from alandr.task import approach as approach_core
from alandr.task.delivery import BLOCKED, NO_BLOB, UNREACHABLE, DeliveryParams, Result, build_delivery
from alandr.task.machine import Context, StateFailure
from alandr.task.search import search_points


@dataclasses.dataclass
class TaskNodeParams:
    world: str = 'worlds/scene1.yaml'
    global_frame: str = 'map'
    world_frame: str = 'world'
    robot_frame: str = 'base_link'
    auto_start: bool = False
    server_wait_s: float = 60.0        # wall s for navigate/arm servers at start-up
    min_start_time_s: float = 0.0      # sim s: Initialise waits until the clock reaches this (see config/task.yaml)
    coverage_margin_m: float = 0.5     # map coverage is measured over the block region grown by this
    footprint_margin_m: float = 0.03   # clearance of approach poses from mapped obstacles
    yaw_tolerance_rad: float = 0.1     # Reorient does nothing when the base is already this close
    search_step_m: float = 0.15        # LOOK grid spacing when the camera sees no blob at the expected point
    search_rings: int = 1
    view_distances_m: tuple = (1.0, 1.25, 1.5)  # viewpoints around a target whose approach lies over unknown cells
    view_attempts: int = 3
    view_tolerance_m: float = 0.5      # navigate tolerance of the viewpoint
    settle_s: float = 1.0              # sim s between the two ground-truth reads of the verdict


class Preempted(StateFailure):
    pass


class RosPorts:
    """The ports of alandr.task.delivery over actionlib, tf, /map and suction/state."""

    def __init__(self, node, world):
        self.node, self.world, self.p = node, world, node.params
        self.failed_approaches = []
        self.over_unknown, self.last_choice = False, None

    # --- helpers
    def _check(self):
        if rospy.is_shutdown():
            raise StateFailure('shutdown')
        if self.node.preempt_requested():
            raise Preempted('preempted')

    def _wait(self, client, goal, timeout_s, what):
        """Send goal and wait (sim time) at most timeout_s; cancel on timeout or preemption."""
        client.send_goal(goal)
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown():
            if client.wait_for_result(rospy.Duration(0.2)):
                return client.get_state(), client.get_result()
            if rospy.get_time() > deadline or self.node.preempt_requested():
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(2.0))
                self._check()
                return None, f'{what}: timeout after {timeout_s:.1f} s'
        raise StateFailure('shutdown')

    def robot_pose_world(self):
        return nav_common.robot_pose(self.node.tf, self.p.world_frame, self.p.robot_frame, 1.0)

    # --- ports
    def wait_ready(self, timeout_s):
        deadline = time.monotonic() + timeout_s  # the clock itself may not run yet
        why = 'no clock'
        while time.monotonic() < deadline and not rospy.is_shutdown():
            self._check()
            try:
                if rospy.get_time() <= 0:
                    why = 'no clock'
                elif rospy.get_time() < self.p.min_start_time_s:
                    why = f'sim time below ~min_start_time_s = {self.p.min_start_time_s:.1f} s'
                elif self.node.map_msg is None:
                    why = 'no map'
                else:
                    nav_common.robot_pose(self.node.tf, self.p.global_frame, self.p.robot_frame, 0.5)
                    nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 0.5)
                    return Result(True)
            except nav_common.PoseUnavailable as err:
                why = str(err)
            time.sleep(0.1)
        return Result(False, f'not ready within {timeout_s:.0f} s: {why}')

    def map_coverage(self):
        msg = self.node.map_msg
        region = self.world.block_region
        m = self.p.coverage_margin_m
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        xs = np.arange(region.x[0] - m, region.x[1] + m, 0.05)
        ys = np.arange(region.y[0] - m, region.y[1] + m, 0.05)
        known = total = 0
        for x in xs:
            for y in ys:
                mx, my, _ = nav_common.compose(frame, x, y, 0.0)
                c = int((mx - msg.info.origin.position.x) / msg.info.resolution)
                r = int((my - msg.info.origin.position.y) / msg.info.resolution)
                total += 1
                if 0 <= r < msg.info.height and 0 <= c < msg.info.width and grid[r, c] >= 0:
                    known += 1
        return known / max(total, 1)

    def mapping_pass(self, timeout_s):
        """A turn on the spot: the lidar sees all around the start (the planner plans through unknown cells and
        replans when the map reveals obstacles, so this only gives the first plan a better map)."""
        x, y, yaw = self.robot_pose_world()
        for k in (1, 2, 3, 0):
            r = self.turn_to(yaw + k * math.pi / 2, timeout_s / 4)
            if not r.ok:
                return r
        return Result(True)

    def block_search_point(self):
        r = self.world.block_region
        return (0.5 * (r.x[0] + r.x[1]), 0.5 * (r.y[0] + r.y[1]))

    def dropoff_point(self):
        return (self.world.dropoff.x, self.world.dropoff.y)

    def _is_free(self, costmap, frame):
        rects = robot_rectangles(self.node.robot)

        def free(pose):
            mx, my, myaw = nav_common.compose(frame, *pose)
            return not footprint_collides(costmap, (mx, my, myaw), rects, margin=self.p.footprint_margin_m)
        return free

    def choose_approach(self, target_xy, purpose):
        self._check()
        msg = self.node.map_msg
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        robot = self.robot_pose_world()
        surface = self.world.table.top if purpose == 'place' else 0.0
        # first a pose whose footprint lies on known free cells; only if there is none, one over unknown cells
        for allow_unknown in (False, True):
            costmap = Costmap(grid, msg.info.resolution, (msg.info.origin.position.x, msg.info.origin.position.y),
                              CostmapParams(allow_unknown=allow_unknown))
            best = approach_core.choose_approach(self.node.grasp_planner, target_xy, purpose, robot_xy=robot[:2],
                                                 is_free=self._is_free(costmap, frame), surface_z=surface,
                                                 exclude=self.failed_approaches, params=self.node.approach_params)
            if best.ok:
                break
        self.over_unknown = allow_unknown and best.ok
        self.last_choice = (tuple(target_xy), purpose)
        self.node.show(target=target_xy, pose=best.pose)
        if not best.ok:
            return Result(False, best.reason)
        rospy.loginfo(f'task_node: {purpose} approach ({best.pose[0]:.2f}, {best.pose[1]:.2f}, '
                      f'{best.pose[2]:.2f}) in {self.p.world_frame} for ({target_xy[0]:.2f}, {target_xy[1]:.2f})')
        return Result(True, '', best.pose)

    def _navigate(self, x, y, yaw, docking, timeout_s):
        target = PoseStamped()
        target.header.frame_id = self.p.world_frame
        target.pose.position.x, target.pose.position.y = x, y
        nav_common.set_yaw(target.pose.orientation, yaw)
        state, result = self._wait(self.node.navigate, NavigateGoal(target=target, docking=docking, tolerance=0.0),
                                   timeout_s, 'navigate')
        if state is None:
            return Result(False, result)
        if state == GoalStatus.SUCCEEDED and result is not None and result.success:
            return Result(True)
        return Result(False, (result.reason if result is not None else '') or f'navigate: goal status {state}')

    def _viewpoints(self, target_xy):
        """Points view_distances_m from the target on known free cells off the inflated obstacles (else on unknown
        ones), nearest the robot first, each facing the target."""
        msg = self.node.map_msg
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        costmap = Costmap(grid, msg.info.resolution, (msg.info.origin.position.x, msg.info.origin.position.y),
                          CostmapParams(allow_unknown=True))
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        robot = self.robot_pose_world()
        found = []
        for radius in self.p.view_distances_m:
            for k in range(24):
                x = target_xy[0] + radius * math.cos(k * math.pi / 12)
                y = target_xy[1] + radius * math.sin(k * math.pi / 12)
                mx, my, _ = nav_common.compose(frame, x, y, 0.0)
                c, r = costmap.world_to_cell(mx, my)
                if not (0 <= r < costmap.height and 0 <= c < costmap.width) or costmap.lethal[r, c]:
                    continue
                unknown = bool(costmap.unknown[r, c])
                found.append((unknown, math.hypot(x - robot[0], y - robot[1]), x, y,
                              math.atan2(target_xy[1] - y, target_xy[0] - x)))
        found.sort()
        return [v[2:] for v in found]

    def drive_to(self, pose, timeout_s):
        deadline = rospy.get_time() + timeout_s
        refined = None
        if self.over_unknown:
            # the approach lies over cells the map does not know yet: look at the target from nearby, choose again
            target_xy, purpose = self.last_choice
            for view in self._viewpoints(target_xy)[:self.p.view_attempts]:
                rospy.loginfo(f'task_node: the approach lies over unknown cells; viewpoint ({view[0]:.2f}, '
                              f'{view[1]:.2f}) first')
                if not self._navigate_tolerant(view, deadline - rospy.get_time()):
                    continue
                again = self.choose_approach(target_xy, purpose)
                if again.ok:
                    pose = refined = again.value
                if not self.over_unknown:
                    break
        r = self._navigate(pose[0], pose[1], pose[2], True, deadline - rospy.get_time())
        if r.ok:
            return Result(True, '', refined)
        rospy.logwarn(f'task_node: drive to ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) failed: {r.reason}')
        if r.reason.startswith('navigate: timeout'):
            return r
        # a refused goal, a blocked docking stretch, no progress, a replan that failed: try another approach pose
        self.failed_approaches.append(tuple(pose))
        return Result(False, f'{BLOCKED}: {r.reason}')

    def _navigate_tolerant(self, view, timeout_s):
        target = PoseStamped()
        target.header.frame_id = self.p.world_frame
        target.pose.position.x, target.pose.position.y = view[0], view[1]
        nav_common.set_yaw(target.pose.orientation, view[2])
        state, result = self._wait(self.node.navigate, NavigateGoal(target=target, docking=False,
                                                                    tolerance=self.p.view_tolerance_m),
                                   timeout_s, 'navigate')
        if state != GoalStatus.SUCCEEDED:
            rospy.logwarn(f'task_node: viewpoint not reached ({getattr(result, "reason", result)})')
        return state == GoalStatus.SUCCEEDED

    def turn_to(self, yaw, timeout_s):
        x, y, now = self.robot_pose_world()
        if abs(math.remainder(yaw - now, 2 * math.pi)) <= self.p.yaw_tolerance_rad:
            return Result(True)
        return self._navigate(x, y, yaw, False, timeout_s)

    def _arm(self, goal_type, xyz, timeout_s):
        goal = ArmGoal(type=goal_type, timeout=max(1.0, timeout_s))
        goal.point.header.frame_id = self.p.world_frame
        goal.point.point.x, goal.point.point.y, goal.point.point.z = xyz
        state, result = self._wait(self.node.arm, goal, timeout_s + 5.0, 'arm')
        if state is None:
            return None, result
        if result is None:
            return None, f'arm: goal status {state}'
        return result, ''

    def _located_world(self, point_stamped):
        if not point_stamped.header.frame_id:
            return None
        point_stamped.header.stamp = rospy.Time(0)    # latest: the base stands still while the arm works
        try:
            p = self.node.tf.transform(point_stamped, self.p.world_frame, rospy.Duration(1.0))
        except (tf2_ros.TransformException, tf2_ros.LookupException) as err:
            rospy.logwarn(f'task_node: cannot transform the located block: {err}')
            return None
        return (p.point.x, p.point.y)

    def pick(self, target_xy, timeout_s):
        deadline = rospy.get_time() + timeout_s
        result, why = self._arm(ArmGoal.PICK, (target_xy[0], target_xy[1], 0.0), timeout_s)
        if result is None:
            return Result(False, why)
        located = self._located_world(result.block)
        if result.success:
            return Result(True, '', located or tuple(target_xy))
        reason = result.reason + (f': {result.message}' if result.message else '')
        rospy.logwarn(f'task_node: pick at ({target_xy[0]:.2f}, {target_xy[1]:.2f}) failed: {reason}')
        if result.reason.startswith(NO_BLOB):
            found = self.locate_block(deadline - rospy.get_time(), around=target_xy)
            return Result(False, reason, found.value if found.ok else None)
        if result.reason.startswith(UNREACHABLE) and located is None and \
                tuple(target_xy) != self.block_search_point():
            located = tuple(target_xy)      # a block we located before, out of reach from here: move the base
        return Result(False, reason, located)

    def holding(self):
        return bool(self.node.suction)

    def locate_block(self, timeout_s, around=None):
        """LOOK at the expected point and a grid around it; the first blob seen, in world."""
        deadline = rospy.get_time() + timeout_s
        centre = around or self.node.last_block or self.block_search_point()
        robot = self.robot_pose_world()
        for point in search_points(centre, self.p.search_step_m, self.p.search_rings):
            left = deadline - rospy.get_time()
            if left <= 1.0:
                break
            if not self.node.grasp_planner.check_block(point, robot).graspable:
                continue            # the camera pose over it is out of reach from here
            result, _ = self._arm(ArmGoal.LOOK, (point[0], point[1], 0.0), left)
            if result is None or not result.success:
                continue
            try:
                answer = self.node.locate(timeout=2.0)
            except rospy.ServiceException as err:
                rospy.logwarn(f'task_node: blob/locate: {err}')
                continue
            if answer.found:
                found = self._located_world(answer.point)
                if found is not None:
                    rospy.loginfo(f'task_node: block seen at ({found[0]:.3f}, {found[1]:.3f})')
                    self.node.last_block = found
                    return Result(True, '', found)
        return Result(False, f'{NO_BLOB}: not seen around ({centre[0]:.2f}, {centre[1]:.2f})')

    def place(self, target_xy, timeout_s):
        result, why = self._arm(ArmGoal.PLACE, (target_xy[0], target_xy[1], self.world.table.top), timeout_s)
        if result is None:
            return Result(False, why)
        if result.success:
            return Result(True)
        return Result(False, result.reason + (f': {result.message}' if result.message else ''))


class TaskNode:
    def __init__(self):
        self.params = nav_common.read_params(TaskNodeParams())
        self.delivery_params = nav_common.read_params(DeliveryParams())
        self.approach_params = nav_common.read_params(approach_core.ApproachParams())
        self.robot = load_robot()
        self.grasp_planner = GraspPlanner(load_ur3(), self.robot)
        self.map_msg, self.suction, self.last_block = None, False, None
        self.state, self.started = 'Idle', None
        self.lock = threading.Lock()
        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        self.state_pub = rospy.Publisher('task/state', String, queue_size=5, latch=True)
        self.marker_pub = rospy.Publisher('task/markers', MarkerArray, queue_size=2, latch=True)
        rospy.Subscriber('map', OccupancyGrid, self._on_map, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('suction/state', Bool, self._on_suction, queue_size=5)
        self.navigate = actionlib.SimpleActionClient('navigate', NavigateAction)
        self.arm = actionlib.SimpleActionClient('arm', ArmAction)
        from alandr.srv import LocateBlob
        self.locate = rospy.ServiceProxy('blob/locate', LocateBlob)
        self.server = actionlib.SimpleActionServer('deliver', DeliverAction, self._execute, auto_start=False)
        self._target = self._pose = None
        self.publish_state('Idle')

    def _on_map(self, msg):
        self.map_msg = msg

    def _on_suction(self, msg):
        self.suction = msg.data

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

    def run_delivery(self, world_path=''):
        """One mission; returns DeliverResult."""
        world = load_world(resolve_world_path(world_path or self.params.world))
        ports = RosPorts(self, world)
        start = rospy.get_time()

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

    def _execute(self, goal):
        try:
            result = self.run_delivery(goal.world)
        except Exception as err:  # bad world file etc.: the goal fails, the node keeps serving
            rospy.logerr(f'task_node: delivery failed to start: {err}')
            result = DeliverResult(success=False, reason=f'Initialise: {err}')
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


def format_result(result):
    lines = [f'deliver: {"success" if result.success else "failed: " + result.reason} in {result.elapsed:.1f} s']
    lines += [f'  {n:18s} {d:7.1f} s' for n, d in zip(result.state_names, result.state_durations) if d > 0]
    return '\n'.join(lines)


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
    result = node.run_delivery()
    print(format_result(result), flush=True)
    verdict = node.judge()
    print(f'deliver: ground truth: {"SUCCESS" if verdict.success else "FAILURE " + verdict.reason} '
          f'(block {verdict.distance_m:.3f} m from the drop-off point)', flush=True)
    rospy.signal_shutdown('delivery finished')
    sys.exit(0 if verdict.success else 1)


def client_main(argv=None):
    """deliver [WORLD] [--timeout S]: send a deliver goal, print the feedback as it changes and the result.
    Exit status 0 success, 1 failure or timeout, 3 no task_node."""
    import argparse
    argv = rospy.myargv(sys.argv if argv is None else argv)[1:]
    parser = argparse.ArgumentParser(prog='deliver', description=client_main.__doc__.splitlines()[0])
    parser.add_argument('world', nargs='?', default='', help="world file (default: task_node's ~world)")
    parser.add_argument('--timeout', type=float, default=1200.0, help='s (ROS time) to wait for the result')
    args = parser.parse_args(argv)
    rospy.init_node('deliver', anonymous=True)
    client = actionlib.SimpleActionClient('deliver', DeliverAction)
    if not client.wait_for_server(rospy.Duration(60.0)):
        print(f'deliver: no {rospy.resolve_name("deliver")} action server (is task_node running with '
              f'auto_start:=false?)')
        return 3
    last = [None]

    def feedback(fb):
        if fb.state != last[0]:
            last[0] = fb.state
            print(f'deliver: [{fb.elapsed:7.1f} s] {fb.state}', flush=True)

    client.send_goal(DeliverGoalMsg(world=args.world), feedback_cb=feedback)
    if not client.wait_for_result(rospy.Duration(args.timeout)):
        client.cancel_goal()
        print(f'deliver: no result within {args.timeout:.0f} s; goal cancelled')
        return 1
    result = client.get_result()
    if result is None:
        print('deliver: no result')
        return 1
    print(format_result(result), flush=True)
    return 0 if result.success else 1
