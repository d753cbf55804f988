# SPDX-License-Identifier: BSD-3-Clause
"""The ports of alandr.task.delivery over actionlib, tf, /map and suction/state (task_node's adapter).

Each port translates: it reads the map, tf and the node's state, calls the ROS-free task cores (alandr.task.*) and
the action servers, and returns a Result. Every wait polls the node's watchdog (RosPorts.fault): a lost action
server, suction signal or tf link ends the mission within a poll (0.2 s) in any state, with a reason naming it.
"""
import math
import time

import numpy as np
import rospy
import tf2_geometry_msgs  # noqa: F401  (registers PointStamped with tf2)
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from std_srvs.srv import SetBool

from alandr.msg import ArmGoal, NavigateGoal
from alandr.nodes import liveness, nav_common
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.task import approach as approach_core
from alandr.task.delivery import BLOCKED, NO_BLOB, UNREACHABLE, Result
from alandr.task.machine import StateFailure
from alandr.task.map_view import map_coverage, viewpoints
from alandr.task.priors import burn_priors, crop_to_bounds
from alandr.task.search import search_centres, search_points
from alandr.task.survey import in_region, plan_survey, region_outline


class Preempted(StateFailure):
    pass


def _region(box):
    """world.Region -> ((x0, x1), (y0, y1))."""
    return (tuple(box.x), tuple(box.y))


def _reason(result):
    return result.reason + (f': {result.message}' if result.message else '')


class RosPorts:
    """The ports of alandr.task.delivery (see its module docstring) for one mission of node (a TaskNode)."""

    def __init__(self, node, world, started, block_xy=None):
        self.node, self.world, self.p = node, world, node.params
        self.block_xy = block_xy            # where the goal says the block is (world), else the region's centre
        self.started = started              # sim s when the goal started: older maps belong to the last mission
        self.failed_approaches = []
        self.over_unknown, self.last_choice = False, None
        self.looked = []                    # points LOOKed at in this mission (world)
        self.tf_watch = liveness.TfWatch(node.tf, node.tf_listener, self.p.global_frame, self.p.robot_frame)

    # --- watchdog
    def _server_gone(self, client, what):
        """Why the action server behind client is gone ('' while it is there): our goal publisher or status
        subscriber lost its connection to the server's node (the process died), or its status stayed silent for
        ~server_silence_s."""
        ac = client.action_client
        status = ac.last_status_msg
        if status is None:
            return f'{what}: no action server status received'
        server = status._connection_header['callerid']
        if not ac.pub_goal.impl.has_connection(server) or not liveness.publisher_connected(ac.status_sub, server):
            return f'{what}: action server {rospy.resolve_name(what)} went away ({server} disconnected)'
        silent = rospy.get_time() - status.header.stamp.to_sec()
        if silent > self.p.server_silence_s:
            return f'{what}: action server {rospy.resolve_name(what)} went away (no status for {silent:.1f} s)'
        return ''

    def fault(self):
        """Why the mission cannot go on in any state ('' while nothing is lost): the navigate or arm action server
        gone, the suction/state publisher gone, or the tf chain ~global_frame <- ~robot_frame stale (its
        publisher gone, or no update for ~tf_stale_timeout_s)."""
        for client, what in ((self.node.navigate, 'navigate'), (self.node.arm, 'arm')):
            gone = self._server_gone(client, what)
            if gone:
                return gone
        source = self.node.suction_from
        if source and not liveness.publisher_connected(self.node.suction_sub, source):
            return f'{rospy.resolve_name("suction/state")}: its publisher {source} went away (no suction signal)'
        return self.tf_watch.fault(self.p.tf_stale_timeout_s)

    def _check(self):
        if rospy.is_shutdown():
            raise StateFailure('shutdown')
        if self.node.preempt_requested():
            raise Preempted('preempted')
        fault = self.fault()
        if fault:
            rospy.logerr(f'task_node: {fault}')
            raise StateFailure(fault)

    def _wait(self, client, goal, timeout_s, what, preemptible=True):
        """Send goal and wait (sim time) at most timeout_s; cancel on timeout or (when preemptible) preemption; raise
        StateFailure with the watchdog's reason (the goal cancelled) as soon as it sees a fault."""
        client.send_goal(goal)
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown():
            done = client.wait_for_result(rospy.Duration(0.2))
            fault = self.fault()
            if fault:
                if not done:
                    client.cancel_goal()
                client.stop_tracking_goal()
                rospy.logerr(f'task_node: {fault}')
                raise StateFailure(fault)
            if done:
                return client.get_state(), client.get_result()
            if rospy.get_time() > deadline or (preemptible and self.node.preempt_requested()):
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(2.0))
                if preemptible:
                    self._check()
                return None, f'{what}: timeout after {timeout_s:.1f} s'
        raise StateFailure('shutdown')

    # --- helpers
    def robot_pose_world(self):
        return nav_common.robot_pose(self.node.tf, self.p.world_frame, self.p.robot_frame, 1.0)

    def _grid(self):
        """(grid, resolution, origin, T_map_world) of the latest map, with the world's walls and table burnt in when
        ~world_priors."""
        msg = self.node.map_msg
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        origin = (msg.info.origin.position.x, msg.info.origin.position.y)
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        if self.p.world_priors:
            grid, origin = crop_to_bounds(grid, msg.info.resolution, origin, frame, self.world)
            grid = burn_priors(grid, msg.info.resolution, origin, frame, self.world,
                               table_grow_m=self.p.table_grow_m)
        return grid, msg.info.resolution, origin, frame

    def _transit(self, timeout_s, wait_s, preemptible=True):
        """The arm to its transit configuration: (goal state or None, result or the reason)."""
        goal = ArmGoal(type=ArmGoal.JOINTS, joints=[float(q) for q in self.node.grasp_planner.model.transit],
                       timeout=max(1.0, timeout_s))
        return self._wait(self.node.arm, goal, wait_s, 'arm', preemptible)

    def _arm(self, goal, timeout_s):
        """Send an Arm goal and wait timeout_s + 5 s: (result, '') or (None, why)."""
        goal.timeout = max(1.0, timeout_s)
        state, result = self._wait(self.node.arm, goal, timeout_s + 5.0, 'arm')
        if state is None:
            return None, result
        if result is None:
            return None, f'arm: goal status {state}'
        return result, ''

    def _point_goal(self, goal_type, xyz):
        goal = ArmGoal(type=goal_type)
        goal.point.header.frame_id = self.p.world_frame
        goal.point.point.x, goal.point.point.y, goal.point.point.z = xyz
        return goal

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

    def _look(self, goal, timeout_s):
        """A look (Arm LOOK or POSE goal), then blob/locate: (the arm looked, the block's (x, y) in world or None)."""
        result, why = self._arm(goal, timeout_s)
        if result is None or not result.success:
            rospy.logwarn(f'task_node: look failed: {why or _reason(result)}')
            return False, None
        try:
            answer = self.node.locate(timeout=2.0)
        except rospy.ServiceException as err:
            rospy.logwarn(f'task_node: blob/locate: {err}')
            return True, None
        return True, self._located_world(answer.point) if answer.found else None

    def _found(self, xy, how):
        rospy.loginfo(f'task_node: {how} the block at ({xy[0]:.3f}, {xy[1]:.3f})')
        self.node.last_block = xy
        return Result(True, '', xy)

    def _navigate_once(self, pose, docking, tolerance, timeout_s):
        target = PoseStamped()
        target.header.frame_id = self.p.world_frame
        target.pose.position.x, target.pose.position.y = pose[0], pose[1]
        nav_common.set_yaw(target.pose.orientation, pose[2])
        return self._wait(self.node.navigate, NavigateGoal(target=target, docking=docking, tolerance=tolerance),
                          timeout_s, 'navigate')

    def _navigate(self, x, y, yaw, docking, timeout_s):
        deadline = rospy.get_time() + timeout_s
        while True:
            state, result = self._navigate_once((x, y, yaw), docking, 0.0, deadline - rospy.get_time())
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

    def _navigate_tolerant(self, view, timeout_s):
        state, result = self._navigate_once(view, False, self.p.view_tolerance_m, timeout_s)
        if state != GoalStatus.SUCCEEDED:
            rospy.logwarn(f'task_node: viewpoint not reached ({getattr(result, "reason", result)})')
        return state == GoalStatus.SUCCEEDED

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
        state, result = self._transit(timeout_s, timeout_s)
        if state is None:
            return Result(False, result)
        if result is None or not result.success:
            why = _reason(result) if result is not None else f'goal status {state}'
            return Result(False, f'arm: transit configuration not reached: {why}')
        return Result(True)

    def map_coverage(self):
        msg = self.node.map_msg
        grid = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        frame = nav_common.planar_transform(self.node.tf, self.p.global_frame, self.p.world_frame, 1.0)
        return map_coverage(grid, msg.info.resolution, (msg.info.origin.position.x, msg.info.origin.position.y),
                            frame, _region(self.world.block_region), self.p.coverage_margin_m)

    def mapping_pass(self, timeout_s):
        """Turns on the spot to ~mapping_views headings 360 deg / n apart, the start's included, so the lidar sees
        all around the start (the planner plans through unknown cells and replans when the map reveals obstacles,
        so this only gives the first plan a better map). The pass does not turn back: the next drive turns to its
        path anyway."""
        x, y, yaw = self.robot_pose_world()
        views = max(1, int(self.p.mapping_views))
        for k in range(1, views):
            r = self.turn_to(yaw + 2.0 * math.pi * k / views, timeout_s / max(1, views - 1))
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

    def choose_approach(self, target_xy, purpose):
        self._check()
        grid, resolution, origin, frame = self._grid()
        t = self.world.table
        square = self._block_square(target_xy, purpose)
        choice = approach_core.choose_on_map(
            self.node.grasp_planner, grid, resolution, origin, frame, target_xy, purpose, self.robot_pose_world(),
            margin_m=self.p.footprint_margin_m, surface_z=t.top if purpose == 'place' else 0.0,
            exclude=self.failed_approaches, params=self.node.approach_params, dock_checks=self.p.dock_checks,
            robot=self.node.robot, keep_out=[(t.x, t.y, t.yaw, t.size[0], t.size[1])] if self.p.world_priors else (),
            keep_out_margin_m=self.p.table_margin_m, straight_in=purpose == 'place',
            obstacles=[square] if square else [])
        best = choice.approach
        self.over_unknown = choice.over_unknown
        self.last_choice = (tuple(target_xy), purpose)
        self.node.show(target=target_xy, pose=best.pose)
        if not best.ok:
            return Result(False, best.reason)
        rospy.loginfo(f'task_node: {purpose} approach ({best.pose[0]:.2f}, {best.pose[1]:.2f}, '
                      f'{best.pose[2]:.2f}) in {self.p.world_frame} for ({target_xy[0]:.2f}, {target_xy[1]:.2f})')
        return Result(True, '', best.pose)

    def _block_square(self, target_xy, purpose):
        """The seen block's square grown by ~block_keep_out_m (world vertices) when target_xy is a block seen (or
        given) to pick, else []: it lies below the lidar, and the drive to its approach pose must not push it."""
        if purpose != 'pick' or self.p.block_keep_out_m < 0.0:
            return []
        for xy in (self.node.last_block, self.block_xy):
            if xy is not None and math.hypot(xy[0] - target_xy[0], xy[1] - target_xy[1]) < 1e-6:
                h = 0.5 * self.world.block.size + self.p.block_keep_out_m
                return region_outline(((xy[0] - h, xy[0] + h), (xy[1] - h, xy[1] + h)))
        return []

    def drive_to(self, pose, timeout_s):
        square = self._block_square(*self.last_choice) if self.last_choice else []
        if square:
            self.node.set_keep_out(square)
        try:
            return self._drive_to(pose, timeout_s)
        finally:
            if square:
                self.node.set_keep_out([])

    def _drive_to(self, pose, timeout_s):
        deadline = rospy.get_time() + timeout_s
        refined = None
        view = self.p.view_before_place or self.last_choice[1] != 'place'   # the table is known from the world
        if self.over_unknown and view:
            # the approach lies over cells the map does not know yet: look at the target from nearby, choose again
            target_xy, purpose = self.last_choice
            grid, resolution, origin, frame = self._grid()
            costmap = Costmap(grid, resolution, origin, CostmapParams(allow_unknown=True))
            views = viewpoints(costmap, frame, target_xy, self.robot_pose_world(), self.p.view_distances_m)
            for view in views[:self.p.view_attempts]:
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

    def turn_to(self, yaw, timeout_s):
        x, y, now = self.robot_pose_world()
        if abs(math.remainder(yaw - now, 2 * math.pi)) <= self.p.yaw_tolerance_rad:
            return Result(True)
        return self._navigate(x, y, yaw, False, timeout_s)

    def pick(self, target_xy, timeout_s):
        deadline = rospy.get_time() + timeout_s
        result, why = self._arm(self._point_goal(ArmGoal.PICK, (target_xy[0], target_xy[1], 0.0)), timeout_s)
        if result is None:
            return Result(False, why)
        located = self._located_world(result.block)
        if result.success:
            return Result(True, '', located or tuple(target_xy))
        reason = _reason(result)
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
            looked, found = self._look(self._point_goal(ArmGoal.LOOK, (point[0], point[1], 0.0)), left)
            if looked:
                self.looked.append(tuple(point))
            if found is not None:
                return self._found(found, 'saw')
        return Result(False, f'{NO_BLOB}: not seen around ({centre[0]:.2f}, {centre[1]:.2f})')

    def search_block(self, timeout_s):
        """Approach each search centre (~search_cover_m apart over the block region, nearest first, minus those
        already looked at) in turn as for a pick, and LOOK around it; the first block seen."""
        deadline = rospy.get_time() + timeout_s
        centres = search_centres(_region(self.world.block_region), self.p.search_cover_m, self.robot_pose_world(),
                                 self.looked, self.p.search_step_m / 2)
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
        reason = 'no place point'
        for point in approach_core.place_points(d, target_xy, self.p.place_steps):
            result, why = self._arm(self._point_goal(ArmGoal.PLACE, (point[0], point[1], self.world.table.top)),
                                    max(1.0, deadline - rospy.get_time()))
            if result is None:
                return Result(False, why)
            if result.success:
                rospy.loginfo(f'task_node: placed at ({point[0]:.3f}, {point[1]:.3f}), '
                              f'{math.hypot(point[0] - d[0], point[1] - d[1]):.3f} m from the drop-off point')
                return Result(True)
            reason = _reason(result)
            if not result.reason.startswith(UNREACHABLE):
                break
        if reason.startswith(UNREACHABLE):
            # the base stopped where no place point is in reach: a new approach must keep away from this pose
            self.failed_approaches.append(tuple(self.robot_pose_world()))
        return Result(False, reason)

    def _survey_goal(self, aim):
        """The oblique survey look at the floor point aim (world) from where the base stands: the tool pose of
        GraspPlanner.survey_camera_pose as an Arm POSE goal in ur3_base_link (the same look as Arm SURVEY); None
        when there is none."""
        from alandr.sim.simulator import rotation_to_quaternion
        planner, sp = self.node.grasp_planner, self.node.survey_params
        aim_ur3 = planner.world_to_ur3((aim[0], aim[1], planner.params.block_size_m), self.robot_pose_world())
        try:
            T_tool, _ = planner.survey_camera_pose(aim_ur3, sp.camera_radius_m, sp.camera_height_m)
        except ValueError as err:
            rospy.logwarn(f'task_node: {err}')
            return None
        goal = ArmGoal(type=ArmGoal.POSE)
        goal.pose.header.frame_id = 'ur3_base_link'
        p, o = goal.pose.pose.position, goal.pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in T_tool[:3, 3])
        o.x, o.y, o.z, o.w = (float(v) for v in rotation_to_quaternion(T_tool[:3, :3]))
        return goal

    def survey_block(self, timeout_s):
        """SurveyBlock: drive to survey stops outside the block region (alandr.task.survey, nearest first), SURVEY
        looks from each, blob/locate after each look; the first block seen inside the region (grown by 0.1 m).
        The arm goes back to its transit configuration before the base drives on, even when preempted."""
        if self.block_xy is not None:
            return Result(False, 'skipped: the goal gives the block position')
        if not self.p.survey:
            return Result(False, 'skipped: ~survey is false')
        deadline = rospy.get_time() + timeout_s
        from alandr.planning.docking import footprint_collides, robot_rectangles
        region = _region(self.world.block_region)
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
        if self.p.keep_out_margin_m >= 0.0:
            # The drives between stops must not cross the block they look for: the planner keeps the robot's
            # circumscribed circle, which holds the footprint in every heading, off the region grown by the margin.
            self.node.set_keep_out(region_outline(region, self.p.keep_out_margin_m))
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
                    goal = self._survey_goal(aim)
                    found = self._look(goal, left - 2.0)[1] if goal is not None else None
                    if found is None:
                        continue
                    if not in_region(found, region, 0.1):
                        rospy.logwarn(f'task_node: survey blob outside the block region: {found}')
                        continue
                    return self._found(found, 'survey saw')
            return Result(False, f'{NO_BLOB}: the survey ({len(plan.stops)} stops) did not see the block')
        finally:
            self.node.set_keep_out([])
            try:        # not cancelled by a pending preemption: the arm must not stay in its survey pose
                self._transit(30.0, 35.0, preemptible=False)
            except StateFailure as err:
                rospy.logwarn(f'task_node: arm not back in its transit configuration after the survey: {err}')
