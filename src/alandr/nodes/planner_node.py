# SPDX-License-Identifier: BSD-3-Clause
"""planner_node: the global planner (alandr.planning: inflated costmap, A*, docking) on the SLAM map, with the
make_plan / make_docking_plan services and the navigate action (plan, follow with follow_path, replan when the map
puts new obstacles on the path). Its topics, services, actions, tf and parameters: docs/ros_api.md#planner_node;
docs/navigation.md.
"""
import dataclasses
import math
import threading

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PolygonStamped, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan, GetPlanResponse
from rospy.numpy_msg import numpy_msg

from alandr.figures.geometry import yaw_from_quaternion
from alandr.msg import FollowPathAction, FollowPathGoal, NavigateAction, NavigateFeedback, NavigateResult
from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.planning import astar, docking, polyline
from alandr.planning.costmap import Costmap, CostmapParams
from alandr.robot import load_robot


@dataclasses.dataclass
class PlannerNodeParams:
    global_frame: str = 'map'
    robot_frame: str = 'base_link'
    follow: bool = True  # send move_base_simple/goal plans to follow_path
    replan: bool = True  # replan when newly occupied cells block the executing path
    replan_brake_m: float = 1.0  # ... and while it replans, the robot stops when the blockage is this + the lead ahead:
    replan_stop_m: float = 0.15  # within this far along the plan (or before the blockage)
    replan_lead_m: float = 0.5  # a replan whose blockage lies farther ahead than replan_brake_m + this starts this far
    # along the plan (or 1.25 x as far as the robot drove during the last such replan); 0: at the robot
    publish_costmap: bool = True
    tf_timeout_s: float = 1.0


def costmap_from_message(msg, params, keep_out=()):
    """Costmap of a nav_msgs/OccupancyGrid (and keep-out polygons in its frame); ValueError for a rotated origin or
    a size mismatch."""
    info = msg.info
    q = info.origin.orientation
    if nav_common.quaternion_is_valid(q) and abs(yaw_from_quaternion(q)) > 1e-6:
        raise ValueError(f'map origin is rotated by {yaw_from_quaternion(q):.3f} rad; only unrotated '
                         f'maps are supported')
    if len(msg.data) != info.width * info.height:
        raise ValueError(f'map has {len(msg.data)} cells, expected {info.width} x {info.height}')
    grid = np.asarray(msg.data, dtype=np.int8).reshape(info.height, info.width)
    return Costmap(grid, info.resolution, (info.origin.position.x, info.origin.position.y), params, keep_out)


def path_clearance(costmap, points):
    """Per waypoint, m from it to the nearest obstacle beyond the robot's radius (FollowPath's clearance)."""
    return [costmap.clearance_world(x, y) - costmap.robot_radius for x, y in points]


def continued_plan(lead, plan):
    """(points, headings) of `plan`, which starts at lead's last point, with the stretch `lead` ((N, 2), N >= 2)
    in front of it; the lead's headings point along it."""
    points, headings = plan
    joined = np.vstack([lead[:-1], points])
    if headings is None:
        return joined, None
    steps = np.diff(lead, axis=0)
    return joined, [math.atan2(dy, dx) for dx, dy in steps] + list(headings)


def plan_keeping_out(plan_fn, costmap):
    """plan_fn(costmap), or, when it refuses a start inside the keep-out area (start_in_obstacle),
    plan_fn(costmap.without_keep_out()): (result, True when the keep-out was dropped)."""
    try:
        return plan_fn(costmap), False
    except astar.PlanningError as err:
        if err.reason != 'start_in_obstacle' or not costmap.keep_out_polygons:
            raise
    return plan_fn(costmap.without_keep_out()), True


class PlannerNode:
    def __init__(self):
        self.costmap_params = nav_common.read_params(CostmapParams())
        self.planner_params = nav_common.read_params(astar.PlannerParams())
        self.docking_params = nav_common.read_params(docking.DockingParams(), prefix='docking_')
        self.p = nav_common.read_params(PlannerNodeParams())
        self.costmap_params.validate()
        self.planner_params.validate()
        self.docking_params.validate()
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.lock = threading.Lock()
        self.costmap = None
        self.map_msg = None
        self.keep_out = []  # polygons ((N, 2) arrays) in ~global_frame
        self.costmap_lock = threading.Lock()  # one costmap rebuild at a time (map and keep_out callbacks)
        # One replan check at a time: the map/keep_out callbacks and execute() (for a costmap that arrived while a
        # plan was being made) both call check_replan; re-entrant because a replan's execute() checks again.
        self.replan_lock = threading.RLock()
        self.active = None  # the executing goal: dict(goal, final_yaw, path, costmap, docking, owner, params)
        self.generation = 0  # counts follow_path goals sent; callbacks of older ones are ignored
        self.replan_drift_m = 0.0  # how far the robot drove during the last replan it did not brake for
        self.owners = 0  # counts goals (navigate or move_base_simple); replans keep the owner
        self.outcome = None  # (owner, succeeded, reason) of the last finished goal
        self.plan_pub = rospy.Publisher('plan', Path, queue_size=1, latch=True)
        self.costmap_pub = (rospy.Publisher('~costmap', OccupancyGrid, queue_size=1, latch=True)
                            if self.p.publish_costmap else None)
        self.follow_client = GoalClient('follow_path', FollowPathAction) if self.p.follow else None
        rospy.Subscriber('map', numpy_msg(OccupancyGrid), self.on_map, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('move_base_simple/goal', PoseStamped, self.on_goal, queue_size=1)
        rospy.Subscriber('keep_out', PolygonStamped, self.on_keep_out, queue_size=1)
        rospy.Service('make_plan', GetPlan, self.on_make_plan)
        rospy.Service('make_docking_plan', GetPlan, self.on_make_docking_plan)
        self.navigate_server = actionlib.SimpleActionServer('navigate', NavigateAction, execute_cb=self.on_navigate,
                                                            auto_start=False)
        self.navigate_server.start()
        radius = self.costmap_params.robot_radius_m
        rospy.loginfo('planner_node: robot radius %.3f m, planning in %s',
                      radius if radius is not None else load_robot().circumscribed_radius, self.p.global_frame)

    # Map ---------------------------------------------------------------------------------------------------------
    def on_map(self, msg):
        if msg.header.frame_id.lstrip('/') not in ('', self.p.global_frame):
            rospy.logwarn_throttle(10.0, 'planner_node: map is in frame %s, expected ~global_frame %s',
                                   msg.header.frame_id, self.p.global_frame)
            return
        with self.lock:
            self.map_msg = msg
        self.update_costmap()

    def on_keep_out(self, msg):
        points = msg.polygon.points
        polygons = []
        if len(points) >= 3:
            try:
                frame = nav_common.planar_transform(self.buffer, self.p.global_frame,
                                                    msg.header.frame_id or self.p.global_frame, self.p.tf_timeout_s)
            except nav_common.PoseUnavailable as err:
                rospy.logwarn('planner_node: keep_out on %s ignored: %s', rospy.resolve_name('keep_out'), err)
                return
            polygon = np.array([nav_common.compose(frame, p.x, p.y, 0.0)[:2] for p in points])
            if not np.isfinite(polygon).all():
                rospy.logwarn('planner_node: keep_out on %s ignored: a vertex is not finite',
                              rospy.resolve_name('keep_out'))
                return
            polygons.append(polygon)
            lo, hi = polygon.min(axis=0), polygon.max(axis=0)
            rospy.loginfo('planner_node: keep-out area of %d vertices set, (%.2f, %.2f) .. (%.2f, %.2f) in %s',
                          len(polygon), lo[0], lo[1], hi[0], hi[1], self.p.global_frame)
        else:
            rospy.loginfo('planner_node: keep-out area cleared')
        with self.lock:
            self.keep_out = polygons
        self.update_costmap()

    def update_costmap(self):
        """Rebuild the costmap from the last map and the keep-out area; publish it; replan when it blocks the plan."""
        with self.costmap_lock:
            with self.lock:
                msg, keep_out = self.map_msg, self.keep_out
            if msg is None:
                return
            try:
                costmap = costmap_from_message(msg, self.costmap_params, keep_out)
            except ValueError as err:
                rospy.logerr_throttle(10.0, 'planner_node: map on %s refused: %s', rospy.resolve_name('map'), err)
                return
            with self.lock:
                self.costmap = costmap
        if self.costmap_pub is not None and self.costmap_pub.get_num_connections() > 0:
            grid = OccupancyGrid()
            grid.header, grid.info = msg.header, msg.info
            grid.data = costmap.to_occupancy_values().ravel().tolist()
            self.costmap_pub.publish(grid)
        if self.p.replan:
            self.check_replan()

    def check_replan(self):
        """Replan the active goal when the newest costmap blocks its path (serialised by replan_lock: the newest
        costmap is checked against the plan active now, never a replaced one)."""
        with self.replan_lock:
            with self.lock:
                costmap, active = self.costmap, self.active
            if active is not None and costmap is not active['costmap']:
                self.replan_if_blocked(costmap, active)

    def replan_if_blocked(self, costmap, active):
        try:
            x, y, _ = nav_common.robot_pose(self.buffer, self.p.global_frame, self.p.robot_frame,
                                            self.p.tf_timeout_s)
        except nav_common.PoseUnavailable:
            return
        path = active['path']
        first = int(np.argmin(np.hypot(path[:, 0] - x, path[:, 1] - y)))
        blocked = astar.path_blocked(costmap, path, first, old_costmap=active['costmap'])
        if blocked is None:
            return
        rospy.loginfo('planner_node: the map now blocks the plan at waypoint %d (%.2f, %.2f): replanning', blocked,
                      path[blocked, 0], path[blocked, 1])
        # The replan starts where the robot will be when it arrives: the braking stretch's end, or the lead's end
        lead_m = max(self.p.replan_lead_m, 1.25 * self.replan_drift_m) if self.p.replan_lead_m > 0.0 else 0.0
        braked = self.brake(costmap, path, (x, y), blocked, self.p.replan_brake_m + lead_m)
        lead = braked
        if braked is None and lead_m > 0.0:
            lead = astar.lead_path(path, (x, y), blocked, lead_m, self.p.replan_brake_m)
        if lead is not None and len(lead) < 2:
            lead = None     # stopped at once, or no lead left: from the robot itself
        result = failure = None
        for start in ((tuple(lead[-1]), (x, y)) if lead is not None else ((x, y),)):
            try:
                result = self.plan_from(start, active['goal'], costmap, active['params'], active['docking'],
                                        active['final_yaw'])
                break
            except astar.PlanningError as err:
                failure, lead = err, None   # from the lead's end: try again from the robot itself
        if result is None:
            rospy.logwarn('planner_node: replanning failed (%s); cancelling the goal', failure)
            with self.lock:
                if self.active is not None:
                    self.outcome = (self.active['owner'], False, f'replanning failed: {failure}')
                self.active = None
            if self.follow_client is not None:
                self.follow_client.cancel_all_goals()
            return
        with self.lock:
            if self.active is not active:
                return  # a new goal (or the follower's result) came while this replan was planned
        if lead is not None:
            result = continued_plan(lead, result)
            try:
                now = nav_common.robot_pose(self.buffer, self.p.global_frame, self.p.robot_frame, self.p.tf_timeout_s)
                drift = math.hypot(now[0] - x, now[1] - y)
            except nav_common.PoseUnavailable:
                drift = math.nan
            if braked is None and math.isfinite(drift):
                self.replan_drift_m = drift     # what the robot drives while a replan is made, when it does not brake
            rospy.loginfo('planner_node: the replan starts %.2f m along the plan%s; the robot drove %.2f m meanwhile',
                          float(polyline.path_length(lead)), ' (braked)' if braked is not None else '', drift)
        self.execute(result, active['goal'], active['final_yaw'], costmap, active['docking'], active['owner'],
                     active['params'])

    def brake(self, costmap, path, robot_xy, blocked, brake_m):
        """A replan takes a second or more, in which the robot would drive on towards the blockage at full speed:
        when the blockage lies within brake_m ahead (~replan_brake_m plus the lead, so that a replan that does not
        brake has all of its lead), the follower gets the plan cut ~replan_stop_m on (or before the blockage) and
        brakes to its end along the speed profile, or is stopped when none of it is left (astar.brake_path). Neither
        goal is the active plan: the callbacks of both (and of the goal they replace) are ignored. Returns the cut
        (empty when stopped at once), or None when it did not brake."""
        if self.follow_client is None:
            return None
        cut = astar.brake_path(path, robot_xy, blocked, brake_m, self.p.replan_stop_m)
        if cut is None:
            return None
        with self.lock:
            self.generation += 1
        rospy.loginfo('planner_node: stopping while replanning (%.2f m of the plan left)',
                      float(polyline.path_length(cut)) if len(cut) else 0.0)
        if len(cut) == 0:
            self.follow_client.cancel_all_goals()
            return cut
        msg = nav_common.path_message(cut, self.p.global_frame, rospy.Time.now())
        self.follow_client.send_goal(FollowPathGoal(path=msg, has_final_yaw=False,
                                                    clearance=path_clearance(costmap, cut)))
        return cut

    # Planning ----------------------------------------------------------------------------------------------------
    def plan_from(self, start, goal, costmap, params, use_docking, final_yaw):
        """(points (N, 2), headings or None) or PlanningError; a start inside the keep-out area plans without it."""
        plan, dropped = plan_keeping_out(
            lambda cm: self.plan_on(cm, start, goal, params, use_docking, final_yaw), costmap)
        if dropped:
            rospy.logwarn('planner_node: the start (%.2f, %.2f) is inside the keep-out area: this plan ignores it',
                          start[0], start[1])
        return plan

    def plan_on(self, costmap, start, goal, params, use_docking, final_yaw):
        if use_docking:
            result = docking.plan_docking(costmap, start, goal, final_yaw=final_yaw, params=self.docking_params,
                                          planner_params=params)
            headings = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(result.path[:-1], result.path[1:])]
            headings.append(result.approach_heading)
            for i in range(result.approach_index, len(result.path)):
                headings[i] = result.approach_heading
            return result.path, headings
        result = astar.plan(costmap, start, goal, params)
        if result.goal_adjusted:
            rospy.loginfo('planner_node: goal (%.2f, %.2f) moved to the nearest reachable free cell (%.2f, %.2f)',
                          goal[0], goal[1], *result.goal)
        return result.path, None

    def request_plan(self, start_msg, goal_msg, tolerance, use_docking):
        """Plan for a GetPlan-style request; returns (points, headings, goal, final_yaw, costmap, planner params with
        the request's tolerance)."""
        with self.lock:
            costmap = self.costmap
        if costmap is None:
            raise astar.PlanningError('no_map', f'no map received on {rospy.resolve_name("map")} yet')
        try:
            if start_msg is None or not start_msg.header.frame_id:
                sx, sy, _ = nav_common.robot_pose(self.buffer, self.p.global_frame, self.p.robot_frame,
                                                  self.p.tf_timeout_s)
            else:
                sx, sy, _ = nav_common.pose_in(self.buffer, start_msg, self.p.global_frame, self.p.tf_timeout_s)
            gx, gy, gyaw = nav_common.pose_in(self.buffer, goal_msg, self.p.global_frame, self.p.tf_timeout_s)
        except nav_common.PoseUnavailable as err:
            raise astar.PlanningError('invalid_request', str(err)) from err
        params = self.planner_params
        if tolerance > 0.0:
            params = dataclasses.replace(params, goal_tolerance_m=float(tolerance))
        points, headings = self.plan_from((sx, sy), (gx, gy), costmap, params, use_docking, gyaw)
        return points, headings, (gx, gy), gyaw, costmap, params

    def respond(self, req, use_docking):
        try:
            points, headings, _, gyaw, _, _ = self.request_plan(req.start, req.goal, req.tolerance, use_docking)
        except astar.PlanningError as err:
            rospy.logwarn('planner_node: plan refused: %s', err)
            raise rospy.ServiceException(str(err))
        msg = nav_common.path_message(points, self.p.global_frame, rospy.Time.now(), gyaw, headings)
        self.plan_pub.publish(msg)
        rospy.loginfo('planner_node: plan of %d waypoints, %.2f m%s', len(points),
                      float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0,
                      ' (docking)' if use_docking else '')
        return GetPlanResponse(plan=msg)

    def on_make_plan(self, req):
        return self.respond(req, False)

    def on_make_docking_plan(self, req):
        return self.respond(req, True)

    # rviz goals --------------------------------------------------------------------------------------------------
    def on_goal(self, msg):
        try:
            points, headings, goal, gyaw, costmap, params = self.request_plan(None, msg, 0.0, False)
        except astar.PlanningError as err:
            rospy.logwarn('planner_node: goal refused: %s', err)
            return
        self.execute((points, headings), goal, gyaw, costmap, False, self.new_owner(), params)

    def new_owner(self):
        with self.lock:
            self.owners += 1
            return self.owners

    def execute(self, plan, goal, final_yaw, costmap, use_docking, owner, params):
        """Publish the plan and send it to follow_path on behalf of `owner`; False when there is no follower.
        Replans use the same planner params (the goal's tolerance)."""
        points, headings = plan
        msg = nav_common.path_message(points, self.p.global_frame, rospy.Time.now(), final_yaw, headings)
        self.plan_pub.publish(msg)
        if self.follow_client is None:
            return False
        if not self.follow_client.wait_for_server(rospy.Duration(self.p.tf_timeout_s)):
            rospy.logwarn('planner_node: no follow_path action server; the plan is only published')
            return False
        action_goal = FollowPathGoal(path=msg, has_final_yaw=final_yaw is not None,
                                     final_yaw=final_yaw if final_yaw is not None else 0.0,
                                     clearance=path_clearance(costmap, points))
        with self.lock:
            self.generation += 1
            generation = self.generation
            self.active = {'goal': goal, 'final_yaw': final_yaw, 'path': np.asarray(points), 'costmap': costmap,
                           'docking': use_docking, 'owner': owner, 'params': params}
        self.follow_client.send_goal(
            action_goal, done_cb=lambda state, result: self.on_follow_done(generation, owner, state, result),
            feedback_cb=self.on_follow_feedback)
        if self.p.replan:
            # A keep-out area or map that arrived while this plan was being made: its check found no active goal.
            self.check_replan()
        return True

    def on_follow_feedback(self, feedback):
        if self.navigate_server.is_active():
            self.navigate_server.publish_feedback(NavigateFeedback(
                distance_remaining=feedback.distance_remaining, cross_track_error=feedback.cross_track_error))

    def on_follow_done(self, generation, owner, state, result):
        reason = result.reason if result is not None and result.reason else f'follow_path ended in state {state}'
        with self.lock:
            if generation != self.generation:
                return  # replaced by a replan or a new goal
            rospy.loginfo('planner_node: follow_path finished: %s', reason)
            self.active = None
            success = state == actionlib.GoalStatus.SUCCEEDED and result is not None and result.success
            self.outcome = (owner, success, reason)

    def on_navigate(self, goal):
        """navigate action: plan, follow, replan (in on_map), until the follower's result."""
        owner = self.new_owner()
        try:
            points, headings, target, gyaw, costmap, params = self.request_plan(None, goal.target,
                                                                                goal.tolerance, goal.docking)
        except astar.PlanningError as err:
            rospy.logwarn('planner_node: navigate goal refused: %s', err)
            self.navigate_server.set_aborted(NavigateResult(success=False, reason=str(err)), str(err))
            return
        if not self.execute((points, headings), target, gyaw, costmap, goal.docking, owner, params):
            reason = 'no follow_path action server'
            self.navigate_server.set_aborted(NavigateResult(success=False, reason=reason), reason)
            return
        rate = rospy.Rate(10.0)
        while not rospy.is_shutdown():
            with self.lock:
                outcome = self.outcome if self.outcome is not None and self.outcome[0] == owner else None
                replaced = self.active is not None and self.active['owner'] != owner
                running = self.active is not None and self.active['owner'] == owner
            if self.navigate_server.is_preempt_requested():
                if running:
                    with self.lock:
                        self.active = None
                    self.follow_client.cancel_all_goals()
                self.navigate_server.set_preempted(NavigateResult(success=False, reason='preempted'), 'preempted')
                return
            if outcome is not None:
                _, success, reason = outcome
                result = NavigateResult(success=success, reason='reached' if success else reason)
                if success:
                    self.navigate_server.set_succeeded(result, result.reason)
                else:
                    self.navigate_server.set_aborted(result, result.reason)
                return
            if replaced:
                reason = 'replaced by a new goal'
                self.navigate_server.set_aborted(NavigateResult(success=False, reason=reason), reason)
                return
            rate.sleep()


def main():
    rospy.init_node('planner_node')
    try:
        PlannerNode()
    except ValueError as err:
        rospy.logfatal('planner_node: %s', err)
        raise SystemExit(1)
    rospy.spin()
