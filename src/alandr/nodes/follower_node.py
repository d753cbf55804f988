# SPDX-License-Identifier: BSD-3-Clause
"""follower_node: the path follower (alandr.control: the report's PD law or pure pursuit) as the action server
follow_path. The robot pose is the latest map -> odom composed with the latest odom -> base_link (never ground
truth); a goal aborts when a link of that chain is lost (alandr.nodes.liveness). Its topics, action, tf and
parameters: docs/ros_api.md#follower_node; the laws: docs/navigation.md.
"""
import dataclasses
import math
import os
import threading

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import Path
from sensor_msgs.msg import LaserScan

from alandr.control import safety
from alandr.control.driven_path import DrivenPath
from alandr.control.controllers import make_controller
from alandr.control.path_controller import FollowerParams
from alandr.control.progress import ProgressMonitor
from alandr.control.tracking_log import TrackingLog
from alandr.nodes import liveness, nav_common
from alandr.msg import FollowPathAction, FollowPathFeedback, FollowPathResult
from alandr.robot import load_robot


@dataclasses.dataclass
class FollowerNodeParams:
    global_frame: str = 'map'
    robot_frame: str = 'base_link'
    control_rate_hz: float = 25.0
    log_dir: str = ''
    tf_timeout_s: float = 0.5
    scan_timeout_s: float = 1.0
    odom_frame: str = 'odom'
    driven_path_rate_hz: float = 2.0   # 0 = no driven_path
    tf_stale_timeout_s: float = 10.0   # s (ROS time) without an update of a tf link = lost (<= 0: publisher loss only)


class FollowerNode:
    def __init__(self):
        self.params = nav_common.read_params(FollowerParams())
        self.params.validate()
        self.p = nav_common.read_params(FollowerNodeParams())
        if not self.p.control_rate_hz > 0:
            raise ValueError(f'parameter ~control_rate_hz must be > 0, got {self.p.control_rate_hz!r}')
        self.robot = load_robot()
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.tf_watch = liveness.TfWatch(self.buffer, self.listener, self.p.global_frame, self.p.robot_frame)
        self.scan_lock = threading.Lock()
        self.scan = None
        self.laser_pose = None
        self.runs = 0
        self.handover = None  # the motion of a goal preempted by a new one (PathController.handover)
        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        rospy.Subscriber('scan', LaserScan, self.on_scan, queue_size=1)
        self.server = actionlib.SimpleActionServer('follow_path', FollowPathAction, execute_cb=self.execute,
                                                   auto_start=False)
        self.server.start()
        self.driven = DrivenPath()
        self.driven_pub = rospy.Publisher('driven_path', Path, queue_size=1, latch=True)
        if self.p.driven_path_rate_hz > 0:
            rospy.Timer(rospy.Duration(1.0 / self.p.driven_path_rate_hz), self.on_driven_timer)
        rospy.loginfo('follower_node: controller %s, following in %s', self.params.controller, self.p.global_frame)

    def on_scan(self, msg):
        with self.scan_lock:
            self.scan = msg

    def poses(self):
        """(pose in ~global_frame, pose in ~odom_frame), each from the latest transforms (see the module doc)."""
        odom_pose = nav_common.planar_transform(self.buffer, self.p.odom_frame, self.p.robot_frame, 0.05)
        if self.p.odom_frame == self.p.global_frame:
            return odom_pose, odom_pose
        correction = nav_common.planar_transform(self.buffer, self.p.global_frame, self.p.odom_frame, 0.05)
        return nav_common.compose(correction, *odom_pose), odom_pose

    def on_driven_timer(self, _event):
        try:
            pose, _ = self.poses()
        except nav_common.PoseUnavailable:
            return
        if self.driven.add(*pose):
            poses = list(self.driven.poses)
            self.driven_pub.publish(nav_common.path_message([p[:2] for p in poses], self.p.global_frame,
                                                            rospy.Time.now(), headings=[p[2] for p in poses]))

    # Helpers -----------------------------------------------------------------------------------------------------
    def stop(self):
        self.cmd_pub.publish(Twist())

    def safety_check(self, cmd, now):
        """SafetyResult for the command, or a blocked one when no recent scan exists."""
        if abs(cmd.v) < 1e-6:
            return safety.SafetyResult(False, math.inf)
        with self.scan_lock:
            scan = self.scan
        if scan is None or (now - scan.header.stamp).to_sec() > self.p.scan_timeout_s:
            return safety.SafetyResult(True, 0.0, None)
        if self.laser_pose is None:
            try:
                self.laser_pose = nav_common.planar_transform(self.buffer, self.p.robot_frame, scan.header.frame_id,
                                                              self.p.tf_timeout_s)
            except nav_common.PoseUnavailable:
                lp = self.robot.laser_pose
                self.laser_pose = (lp[0], lp[1], lp[3])
        ranges = np.asarray(scan.ranges, dtype=float)
        angles = scan.angle_min + scan.angle_increment * np.arange(len(ranges))
        return safety.obstacle_ahead(ranges, angles, self.laser_pose, self.robot.footprint,
                                     0.0 if cmd.v > 0 else math.pi, self.params.stop_distance_m,
                                     remaining=cmd.straight_ahead_m, min_clearance=self.params.min_clearance_m,
                                     range_min=scan.range_min, range_max=scan.range_max)

    def finish(self, log, success, reason, preempted=False, stop=True):
        if stop:
            self.stop()
        if self.p.log_dir and log.rows:
            try:
                os.makedirs(self.p.log_dir, exist_ok=True)
                path = os.path.join(self.p.log_dir, f'track_{self.params.controller}_{self.runs}.csv')
                log.write_csv(path)
                s = log.summary()
                rospy.loginfo('follower_node: tracking log %s: mean %.3f m, max %.3f m position error', path,
                              s['mean_position_error'], s['max_position_error'])
            except OSError as err:
                rospy.logwarn('follower_node: cannot write the tracking log to %s: %s', self.p.log_dir, err)
        result = FollowPathResult(success=success, reason=reason)
        if preempted:
            self.server.set_preempted(result, reason)
        elif success:
            self.server.set_succeeded(result, reason)
        else:
            rospy.logwarn('follower_node: goal aborted: %s', reason)
            self.server.set_aborted(result, reason)

    # Action ------------------------------------------------------------------------------------------------------
    def execute(self, goal):
        serve_goals(self.server, goal, self.follow)

    def follow(self, goal):
        self.runs += 1
        handover, self.handover = self.handover, None
        log = TrackingLog(np.zeros((1, 2)))
        poses = goal.path.poses
        if not poses:
            return self.finish(log, False, 'empty path')
        frame = goal.path.header.frame_id.lstrip('/') or self.p.global_frame
        try:
            t = (0.0, 0.0, 0.0) if frame == self.p.global_frame else nav_common.planar_transform(
                self.buffer, self.p.global_frame, frame, self.p.tf_timeout_s)
        except nav_common.PoseUnavailable as err:
            return self.finish(log, False, f'path frame: {err}')
        points = np.array([nav_common.compose(t, p.pose.position.x, p.pose.position.y, 0.0)[:2] for p in poses])
        final_yaw = goal.final_yaw + t[2] if goal.has_final_yaw else None
        try:
            controller = make_controller(points, final_yaw, self.params, self.robot, handover=handover,
                                         clearance=goal.clearance)
        except ValueError as err:
            return self.finish(log, False, f'bad goal: {err}')
        log = TrackingLog(points)
        monitor = ProgressMonitor(self.params.progress_timeout_s, self.params.min_progress_m)
        rate = rospy.Rate(self.p.control_rate_hz)
        last_pose_time = rospy.Time.now()
        blocked_reason = ''
        rospy.loginfo('follower_node: following %d waypoints (%s)%s', len(points), self.params.controller,
                      '' if final_yaw is None else f', final yaw {final_yaw:.2f} rad')
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                # replaced by a new plan: hand the motion over and keep the last command until it takes over
                self.handover = controller.handover() if self.server.is_new_goal_available() else None
                return self.finish(log, False, 'preempted', preempted=True, stop=self.handover is None)
            now = rospy.Time.now()
            try:
                pose, odom_pose = self.poses()
                lost = self.tf_watch.fault(self.p.tf_stale_timeout_s)
                if lost:
                    return self.finish(log, False, f'no pose: {lost}')
                last_pose_time = now
            except nav_common.PoseUnavailable as err:
                self.stop()
                if (now - last_pose_time).to_sec() > self.p.tf_timeout_s:
                    return self.finish(log, False, f'no pose: {err}')
                rate.sleep()
                continue
            t_now = now.to_sec()
            cmd = controller.compute(pose, t_now, odom_pose)
            if handover is not None:
                rospy.loginfo('follower_node: the new plan %s', 'continues the motion at %.2f m/s' % handover.v
                              if controller.continued else 'starts afresh (it leaves in another direction)')
                handover = None
            if cmd.state == 'done':
                log.add(t_now, pose, cmd)
                return self.finish(log, True, 'reached')
            check = self.safety_check(cmd, now)
            twist = Twist()
            if check.blocked:
                blocked_reason = ('no recent scan for the safety check' if check.point is None
                                  else check.describe())
                rospy.logwarn_throttle(2.0, 'follower_node: stopped: %s', blocked_reason)
            else:
                blocked_reason = ''
                twist.linear.x, twist.angular.z = cmd.v, cmd.omega
            self.cmd_pub.publish(twist)
            log.add(t_now, pose, cmd, target=tuple(points[min(cmd.target_index, len(points) - 1)]))
            self.server.publish_feedback(FollowPathFeedback(distance_remaining=cmd.distance_remaining,
                                                            cross_track_error=cmd.cross_track_error))
            failure = monitor.update(t_now, cmd.progress)
            if failure is not None:
                return self.finish(log, False, failure + (f'; blocked by {blocked_reason}' if blocked_reason else ''))
            rate.sleep()
        self.stop()


def serve_goals(server, goal, run):
    """run(goal), then at once each goal that preempted it (a replan's plan). SimpleActionServer's loop would take
    the next goal only after a wait of 0.1 s of wall time (0.8 s of sim time at rate 8), in which the robot drives
    on with the last command. run gives each goal its terminal state."""
    while goal is not None:
        run(goal)
        goal = server.accept_new_goal() if server.is_new_goal_available() else None


def main():
    rospy.init_node('follower_node')
    try:
        FollowerNode()
    except ValueError as err:
        rospy.logfatal('follower_node: %s', err)
        raise SystemExit(1)
    rospy.spin()
