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
  pub keep_out (geometry_msgs/PolygonStamped, latched, ~world_frame)  during SurveyBlock the block region grown by
                                            ~keep_out_margin_m, for planner_node; an empty polygon afterwards
  srv suction/enable (std_srvs/SetBool, client)  off at the start of every mission (when offered)
tf: ~global_frame (map) <- ~world_frame (world) and <- ~robot_frame (base_link); never /ground_truth.
With ~auto_start the node runs one delivery at start-up, prints the result, judges it from ground truth
(sim/get_block_pose, evaluation only) and exits. Otherwise it serves one goal after another; each starts afresh
(see run_delivery). With ~result_file each delivery also writes a JSON record (see write_result_file); only then
(or with ~auto_start) the evaluation topics sim/collisions, sim/start_pose and sim/get_block_pose are read.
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
import numpy as np
import rospy
import tf2_geometry_msgs  # noqa: F401  (registers PointStamped with tf2)
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Point32, PolygonStamped, PoseStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Bool, String, UInt32
from std_srvs.srv import SetBool
from visualization_msgs.msg import Marker, MarkerArray

from alandr.arm.reach import GraspPlanner
from alandr.arm.ur3 import load_ur3
from alandr.msg import (ArmAction, ArmGoal, DeliverAction, DeliverFeedback, DeliverGoal as DeliverGoalMsg,
                        DeliverResult, NavigateAction,
                        NavigateGoal)
from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.robot import load_robot
from alandr.sim.world import load_world, resolve_world_path
from alandr.task import approach as approach_core
from alandr.task.delivery import BLOCKED, NO_BLOB, UNREACHABLE, DeliveryParams, Result, build_delivery
from alandr.task.machine import Context, StateFailure
from alandr.task.priors import burn_priors
from alandr.task.search import search_points
from alandr.task.survey import SurveyParams, plan_survey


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
    dock_checks: int = 12              # candidates per map pass checked for a docking plan before giving up
    view_before_place: bool = False    # viewpoints also before a drop-off approach over unknown cells
    server_silence_s: float = 60.0     # sim s without server status = gone (a dead one's connection drops at once)
    coverage_margin_m: float = 0.5     # map coverage is measured over the block region grown by this
    footprint_margin_m: float = 0.03   # clearance of approach poses from mapped obstacles
    yaw_tolerance_rad: float = 0.1     # Reorient does nothing when the base is already this close
    search_step_m: float = 0.15        # LOOK grid spacing when the camera sees no blob at the expected point
    search_rings: int = 1
    search_cover_m: float = 0.3        # SearchBlock: spacing of the search centres over the block region
    view_distances_m: tuple = (1.0, 1.25, 1.5)  # viewpoints around a target whose approach lies over unknown cells
    view_attempts: int = 3
    view_tolerance_m: float = 0.5      # navigate tolerance of the viewpoint
    settle_s: float = 1.0              # sim s between the two ground-truth reads of the verdict


class Preempted(StateFailure):
    pass


class RosPorts:
    """The ports of alandr.task.delivery over actionlib, tf, /map and suction/state."""

    def __init__(self, node, world, started, block_xy=None):
        self.node, self.world, self.p = node, world, node.params
        self.block_xy = block_xy            # where the goal says the block is (world), else the region's centre
        self.started = started              # sim s when the goal started: older maps belong to the last mission
        self.failed_approaches = []
        self.over_unknown, self.last_choice = False, None
        self.looked = []                    # points LOOKed at in this mission (world)

    # --- helpers
    def _check(self):
        if rospy.is_shutdown():
            raise StateFailure('shutdown')
        if self.node.preempt_requested():
            raise Preempted('preempted')

    def _server_gone(self, client, what):
        """Why the action server behind client is gone ('' while it is there): our goal publisher lost its
        connection to the server's node (the process died), or its status stayed silent for ~server_silence_s."""
        ac = client.action_client
        status = ac.last_status_msg
        if status is None:
            return f'{what}: no action server status received'
        server = status._connection_header['callerid']
        if not ac.pub_goal.impl.has_connection(server):
            return f'{what}: action server {rospy.resolve_name(what)} went away ({server} disconnected)'
        silent = rospy.get_time() - status.header.stamp.to_sec()
        if silent > self.p.server_silence_s:
            return f'{what}: action server {rospy.resolve_name(what)} went away (no status for {silent:.1f} s)'
        return ''

    def _wait(self, client, goal, timeout_s, what):
        """Send goal and wait (sim time) at most timeout_s; cancel on timeout or preemption; give up at once when
        the server dies (its connection drops)."""
        client.send_goal(goal)
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown():
            if client.wait_for_result(rospy.Duration(0.2)):
                return client.get_state(), client.get_result()
            gone = self._server_gone(client, what)
            if gone:
                client.stop_tracking_goal()
                rospy.logerr(f'task_node: {gone}')
                return None, gone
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
                elif not self.p.static_map and \
                        self.node.map_msg.header.stamp.to_sec() < self.started + self.p.fresh_map_s:
                    why = f'no map made since the goal started (at {self.started:.1f} s)'
                else:
                    nav_common.robot_pose(self.node.tf, self.p.global_frame, self.p.robot_frame, 0.5)
                    nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 0.5)
                    return Result(True)
            except nav_common.PoseUnavailable as err:
                why = str(err)
            time.sleep(0.1)
        return Result(False, f'not ready within {timeout_s:.0f} s: {why}')

    def reset_arm(self, timeout_s):
        """The arm to its transit configuration and the suction off, whatever the last mission left."""
        try:
            rospy.ServiceProxy('suction/enable', SetBool)(False)
        except (rospy.ServiceException, rospy.ROSException) as err:
            rospy.logwarn(f'task_node: suction/enable: {err}')
        goal = ArmGoal(type=ArmGoal.JOINTS, joints=[float(q) for q in self.node.grasp_planner.model.transit],
                       timeout=max(1.0, timeout_s))
        state, result = self._wait(self.node.arm, goal, timeout_s, 'arm')
        if state is None:
            return Result(False, result)
        if result is None or not result.success:
            why = f'{result.reason}: {result.message}' if result is not None else f'goal status {state}'
            return Result(False, f'arm: transit configuration not reached: {why}')
        return Result(True)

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
        if self.block_xy is not None:
            return tuple(self.block_xy)
        r = self.world.block_region
        return (0.5 * (r.x[0] + r.x[1]), 0.5 * (r.y[0] + r.y[1]))

    def dropoff_point(self):
        """Where the block is put: the drop-off point moved ~place_shift_m towards the table's nearest edge."""
        return approach_core.place_target((self.world.dropoff.x, self.world.dropoff.y), self.world.table,
                                          self.p.place_shift_m, self.p.place_inset_m)

    def _grid(self):
        """(grid, resolution, origin, T_map_world) of the latest map, with the world's walls and table burnt in."""
        msg = self.node.map_msg
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        origin = (msg.info.origin.position.x, msg.info.origin.position.y)
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        if self.p.world_priors:
            grid = burn_priors(grid, msg.info.resolution, origin, frame, self.world,
                               table_grow_m=self.p.table_grow_m)
        return grid, msg.info.resolution, origin, frame

    def choose_approach(self, target_xy, purpose):
        self._check()
        grid, resolution, origin, frame = self._grid()
        t = self.world.table
        choice = approach_core.choose_on_map(
            self.node.grasp_planner, grid, resolution, origin, frame, target_xy, purpose, self.robot_pose_world(),
            margin_m=self.p.footprint_margin_m, surface_z=t.top if purpose == 'place' else 0.0,
            exclude=self.failed_approaches, params=self.node.approach_params, dock_checks=self.p.dock_checks,
            robot=self.node.robot, keep_out=[(t.x, t.y, t.yaw, t.size[0], t.size[1])] if self.p.world_priors else (),
            keep_out_margin_m=self.p.table_margin_m, straight_in=purpose == 'place')
        best = choice.approach
        self.over_unknown = choice.over_unknown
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
        deadline = rospy.get_time() + timeout_s
        while True:
            state, result = self._wait(self.node.navigate, NavigateGoal(target=target, docking=docking,
                                                                        tolerance=0.0),
                                       deadline - rospy.get_time(), 'navigate')
            # the planner has not received its first map (yet): ask again until the deadline
            if result is None or not getattr(result, 'reason', '').startswith('no_map') or \
                    rospy.get_time() + 0.5 > deadline:
                break
            self._check()
            rospy.sleep(0.5)
        if state is None:
            return Result(False, result)
        if state == GoalStatus.SUCCEEDED and result is not None and result.success:
            return Result(True)
        return Result(False, (result.reason if result is not None else '') or f'navigate: goal status {state}')

    def _viewpoints(self, target_xy):
        """Points view_distances_m from the target on known free cells off the inflated obstacles (else on unknown
        ones), nearest the robot first, each facing the target."""
        grid, resolution, origin, frame = self._grid()
        costmap = Costmap(grid, resolution, origin, CostmapParams(allow_unknown=True))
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
        view = self.p.view_before_place or self.last_choice[1] != 'place'   # the table is known from the world
        if self.over_unknown and view:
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
            self.looked.append(tuple(point))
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

    def search_centres(self):
        """Centres ~search_cover_m apart over the block region, nearest the robot first, minus those already
        looked at (within half a LOOK grid step)."""
        r, step = self.world.block_region, self.p.search_cover_m
        xs = np.arange(r.x[0] + step / 2, r.x[1], step)
        ys = np.arange(r.y[0] + step / 2, r.y[1], step)
        robot = self.robot_pose_world()
        centres = [(float(x), float(y)) for x in xs for y in ys
                   if not any(math.hypot(x - a, y - b) < self.p.search_step_m / 2 for a, b in self.looked)]
        return sorted(centres, key=lambda c: math.hypot(c[0] - robot[0], c[1] - robot[1]))

    def search_block(self, timeout_s):
        """Approach each search centre in turn (as for a pick) and LOOK around it; the first block seen."""
        deadline = rospy.get_time() + timeout_s
        centres = self.search_centres()
        rospy.loginfo(f'task_node: searching the block region from {len(centres)} more base poses')
        for centre in centres:
            self._check()
            if deadline - rospy.get_time() < 10.0:
                break
            choice = self.choose_approach(centre, 'pick')
            if not choice.ok:
                continue
            drive = self.drive_to(choice.value, deadline - rospy.get_time())
            if not drive.ok:
                if drive.reason.startswith('navigate: timeout'):
                    break
                continue
            pose = drive.value or choice.value
            if not self.turn_to(pose[2], min(30.0, deadline - rospy.get_time())).ok:
                continue
            found = self.locate_block(deadline - rospy.get_time(), around=centre)
            if found.ok:
                return found
        return Result(False, f'{NO_BLOB}: the block was not seen anywhere in the block region '
                             f'({len(self.looked)} looks)')

    def place(self, target_xy, timeout_s):
        """PLACE at the world's drop-off point itself if the arm reaches it from where the base stands, else at the
        first reachable point on the way to target_xy (the shifted place point the approach was chosen for)."""
        deadline = rospy.get_time() + timeout_s
        d = (self.world.dropoff.x, self.world.dropoff.y)
        n = max(0, int(self.p.place_steps))
        points = [(d[0] + k / max(n, 1) * (target_xy[0] - d[0]), d[1] + k / max(n, 1) * (target_xy[1] - d[1]))
                  for k in range(n + 1)] if n else [tuple(target_xy)]
        reason = 'no place point'
        for point in points:
            result, why = self._arm(ArmGoal.PLACE, (point[0], point[1], self.world.table.top),
                                    max(1.0, deadline - rospy.get_time()))
            if result is None:
                return Result(False, why)
            if result.success:
                rospy.loginfo(f'task_node: placed at ({point[0]:.3f}, {point[1]:.3f}), '
                              f'{math.hypot(point[0] - d[0], point[1] - d[1]):.3f} m from the drop-off point')
                return Result(True)
            reason = result.reason + (f': {result.message}' if result.message else '')
            if not result.reason.startswith(UNREACHABLE):
                break
        if reason.startswith(UNREACHABLE):
            # the base stopped where no place point is in reach: a new approach must keep away from this pose
            self.failed_approaches.append(tuple(self.robot_pose_world()))
        return Result(False, reason)

    def _survey_look(self, aim, timeout_s):
        """The oblique survey look at the floor point aim (world) from where the base stands: the tool pose of
        GraspPlanner.survey_camera_pose as an Arm POSE goal in ur3_base_link (the same look as Arm SURVEY)."""
        from alandr.sim.simulator import rotation_to_quaternion
        planner, sp = self.node.grasp_planner, self.node.survey_params
        aim_ur3 = planner.world_to_ur3((aim[0], aim[1], planner.params.block_size_m), self.robot_pose_world())
        try:
            T_tool, _ = planner.survey_camera_pose(aim_ur3, sp.camera_radius_m, sp.camera_height_m)
        except ValueError as err:
            rospy.logwarn(f'task_node: {err}')
            return None
        goal = ArmGoal(type=ArmGoal.POSE, timeout=max(1.0, timeout_s))
        goal.pose.header.frame_id = 'ur3_base_link'
        p, o = goal.pose.pose.position, goal.pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in T_tool[:3, 3])
        o.x, o.y, o.z, o.w = (float(v) for v in rotation_to_quaternion(T_tool[:3, :3]))
        state, result = self._wait(self.node.arm, goal, timeout_s + 5.0, 'arm')
        return result if state is not None else None

    def survey_block(self, timeout_s):
        """SurveyBlock: drive to survey stops outside the block region (alandr.task.survey, nearest first), SURVEY
        looks from each, blob/locate after each look; the first block seen inside the region (grown by 0.1 m).
        The arm goes back to its transit configuration before the base drives on."""
        if self.block_xy is not None:
            return Result(False, 'skipped: the goal gives the block position')
        if not self.p.survey:
            return Result(False, 'skipped: ~survey is false')
        deadline = rospy.get_time() + timeout_s
        from alandr.planning.docking import footprint_collides, robot_rectangles
        r = self.world.block_region
        region = ((r.x[0], r.x[1]), (r.y[0], r.y[1]))
        grid, resolution, origin, frame = self._grid()
        costmap = Costmap(grid, resolution, origin, CostmapParams(allow_unknown=True))
        rects = robot_rectangles(self.node.robot)

        def free(pose):
            return not footprint_collides(costmap, nav_common.compose(frame, pose[0], pose[1], pose[2]), rects,
                                          margin=self.p.footprint_margin_m)

        robot = self.robot_pose_world()
        plan = plan_survey(self.node.grasp_planner, region, robot[:2], free, self.node.survey_params)
        rospy.loginfo(f'task_node: survey of the block region from {len(plan.stops)} stops '
                      f'({plan.uncovered} of {plan.grid} grid points unseen)')
        grow = 0.1
        if self.p.keep_out_margin_m >= 0.0:
            # The drives between stops must not cross the block they look for: the planner keeps the robot's
            # circumscribed circle, which holds the footprint in every heading, off the region grown by the margin.
            m = self.p.keep_out_margin_m
            self.node.set_keep_out([(r.x[0] - m, r.y[0] - m), (r.x[1] + m, r.y[0] - m), (r.x[1] + m, r.y[1] + m),
                                    (r.x[0] - m, r.y[1] + m)])
        try:
            for stop in plan.stops:
                self._check()
                if deadline - rospy.get_time() < 10.0:
                    break
                x, y, yaw = stop.pose
                self.node.show(target=stop.aims[0], pose=stop.pose)
                drive = self._navigate(x, y, yaw, False, deadline - rospy.get_time() - 5.0)
                if not drive.ok:
                    rospy.logwarn(f'task_node: survey stop ({x:.2f}, {y:.2f}) not reached: {drive.reason}')
                    if drive.reason.startswith('navigate: timeout'):
                        break
                    continue
                for aim in stop.aims:
                    left = deadline - rospy.get_time()
                    if left <= 5.0:
                        break
                    result = self._survey_look(aim, left - 2.0)
                    if result is None or not result.success:
                        rospy.logwarn(f'task_node: survey look at ({aim[0]:.2f}, {aim[1]:.2f}) failed: '
                                      f'{getattr(result, "reason", "")} {getattr(result, "message", "")}')
                        continue
                    try:
                        answer = self.node.locate(timeout=2.0)
                    except rospy.ServiceException as err:
                        rospy.logwarn(f'task_node: blob/locate: {err}')
                        continue
                    if not answer.found:
                        continue
                    found = self._located_world(answer.point)
                    if found is None or not (r.x[0] - grow <= found[0] <= r.x[1] + grow
                                             and r.y[0] - grow <= found[1] <= r.y[1] + grow):
                        rospy.logwarn(f'task_node: survey blob outside the block region: {found}')
                        continue
                    rospy.loginfo(f'task_node: survey saw the block at ({found[0]:.3f}, {found[1]:.3f})')
                    self.node.last_block = found
                    return Result(True, '', found)
            return Result(False, f'{NO_BLOB}: the survey ({len(plan.stops)} stops) did not see the block')
        finally:
            self.node.set_keep_out([])
            goal = ArmGoal(type=ArmGoal.JOINTS, joints=[float(q) for q in self.node.grasp_planner.model.transit],
                           timeout=30.0)
            self._wait(self.node.arm, goal, 35.0, 'arm')


class TaskNode:
    def __init__(self):
        self.params = nav_common.read_params(TaskNodeParams())
        self.delivery_params = nav_common.read_params(DeliveryParams())
        self.approach_params = nav_common.read_params(approach_core.ApproachParams())
        self.survey_params = nav_common.read_params(SurveyParams(), prefix='survey_')
        self.robot = load_robot()
        self.grasp_planner = GraspPlanner(load_ur3(), self.robot)
        self.map_msg, self.suction, self.last_block = None, False, None
        self.state, self.started = 'Idle', None
        self.lock = threading.Lock()
        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        self.state_pub = rospy.Publisher('task/state', String, queue_size=5, latch=True)
        self.marker_pub = rospy.Publisher('task/markers', MarkerArray, queue_size=2, latch=True)
        self.keep_out_pub = rospy.Publisher('keep_out', PolygonStamped, queue_size=2, latch=True)
        rospy.Subscriber('map', OccupancyGrid, self._on_map, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('suction/state', Bool, self._on_suction, queue_size=5)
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
        q = msg.pose.orientation
        self.start_pose = (msg.pose.position.x, msg.pose.position.y,
                           math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))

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
            block = (b.x, b.y, math.atan2(2.0 * (b.qw * b.qz + b.qx * b.qy), 1.0 - 2.0 * (b.qy ** 2 + b.qz ** 2)))
        except (rospy.ROSException, rospy.ServiceException) as err:
            rospy.logwarn(f'task_node: sim/get_block_pose: {err}')
        return {'collisions': self.collisions, 'start_pose': self.start_pose, 'block': block}

    def write_result_file(self, result, verdict, wall_s, before, world_path=''):
        """The JSON record of one delivery at ~result_file (keys documented in the README), written atomically."""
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


def client_main(argv=None):
    """deliver [WORLD] [--timeout S] [--block X Y]: send a deliver goal, print the feedback and the result.
    Exit status 0 success, 1 failure or timeout, 3 no task_node."""
    import argparse
    argv = rospy.myargv(sys.argv if argv is None else argv)[1:]
    parser = argparse.ArgumentParser(prog='deliver', description=client_main.__doc__.splitlines()[0])
    parser.add_argument('world', nargs='?', default='', help="world file (default: task_node's ~world)")
    parser.add_argument('--timeout', type=float, default=1200.0, help='s (ROS time) to wait for the result')
    parser.add_argument('--block', type=float, nargs=2, metavar=('X', 'Y'),
                        help="where the block is expected (world, m; default: the block region's centre)")
    args = parser.parse_args(argv)
    rospy.init_node('deliver', anonymous=True)
    client = GoalClient('deliver', DeliverAction)
    if not client.wait_for_server(rospy.Duration(60.0)):
        print(f'deliver: no {rospy.resolve_name("deliver")} action server (is task_node running with '
              f'auto_start:=false?)')
        return 3
    last = [None]

    def feedback(fb):
        if fb.state != last[0]:
            last[0] = fb.state
            print(f'deliver: [{fb.elapsed:7.1f} s] {fb.state}', flush=True)

    goal = DeliverGoalMsg(world=args.world)
    if args.block:
        goal.has_block_xy, (goal.block_x, goal.block_y) = True, args.block
    client.send_goal(goal, feedback_cb=feedback)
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
