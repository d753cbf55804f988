# SPDX-License-Identifier: BSD-3-Clause
"""goto: send a goal to planner_node's navigate action, print the progress now and then and the result.

    rosrun alandr goto X Y [YAW] [--frame world] [--docking] [--tolerance M] [--timeout S]

The goal is in --frame (default map; any tf frame, e.g. world); YAW (rad, in that frame), when given, is the final
yaw. planner_node plans (make_plan, or make_docking_plan with --docking), sends the plan to follower_node's
follow_path action and replans when the map changes. Exit status: 0 reached, 1 the follower failed or no result
within --timeout (ROS time) seconds, 2 the goal was refused by the planner (the reason is printed), 3 no
planner_node to talk to.
"""
import argparse
import sys

import rospy
from geometry_msgs.msg import PoseStamped

from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.msg import NavigateAction, NavigateGoal
from alandr.planning.astar import PlanningError


def main(argv=None):
    argv = rospy.myargv(sys.argv if argv is None else argv)[1:]
    parser = argparse.ArgumentParser(prog='goto', description=__doc__.splitlines()[0])
    parser.add_argument('x', type=float, help='m')
    parser.add_argument('y', type=float, help='m')
    parser.add_argument('yaw', type=float, nargs='?', help='final yaw (rad) in --frame')
    parser.add_argument('--frame', default='map', help='frame of the goal (default map)')
    parser.add_argument('--docking', action='store_true', help='footprint-checked final approach')
    parser.add_argument('--tolerance', type=float, default=0.0, help='use the nearest free cell within M metres')
    parser.add_argument('--timeout', type=float, default=300.0, help='seconds (ROS time) to wait for the result')
    args = parser.parse_args(argv)
    rospy.init_node('goto', anonymous=True)
    client = GoalClient('navigate', NavigateAction)
    if not client.wait_for_server(rospy.Duration(20.0)):
        print(f'goto: no {rospy.resolve_name("navigate")} action server (is planner_node running?)')
        return 3
    target = PoseStamped()
    target.header.frame_id = args.frame
    target.pose.position.x, target.pose.position.y = args.x, args.y
    if args.yaw is not None:
        nav_common.set_yaw(target.pose.orientation, args.yaw)
    else:
        target.pose.orientation.w = 0.0  # all zeros: no final yaw

    def feedback(fb):
        rospy.loginfo_throttle(2.0, f'goto: {fb.distance_remaining:.2f} m to go, cross-track error '
                                    f'{fb.cross_track_error:.3f} m')

    client.send_goal(NavigateGoal(target=target, docking=args.docking, tolerance=args.tolerance),
                     feedback_cb=feedback)
    if not client.wait_for_result(rospy.Duration(args.timeout)):
        client.cancel_goal()
        print(f'goto: no result within {args.timeout:.0f} s; goal cancelled')
        return 1
    result = client.get_result()
    if result is None:
        print('goto: no result')
        return 1
    if result.success:
        print(f'goto: reached ({args.x:.2f}, {args.y:.2f}) in {args.frame}')
        return 0
    refused = result.reason.split(':')[0] in PlanningError.REASONS
    print(f'goto: {"refused" if refused else "failed"}: {result.reason}')
    return 2 if refused else 1
