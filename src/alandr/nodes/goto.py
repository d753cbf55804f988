# SPDX-License-Identifier: BSD-3-Clause
"""goto and deliver: the command-line clients of planner_node's navigate and task_node's deliver actions.

    rosrun alandr goto X Y [YAW] [--frame world] [--docking] [--tolerance M] [--timeout S]

The goal is in --frame (default map; any tf frame, e.g. world); YAW (rad, in that frame), when given, is the final
yaw. X, Y and YAW must be finite numbers. planner_node plans (make_plan, or make_docking_plan with --docking), sends
the plan to follower_node's follow_path action and replans when the map changes. Exit status: 0 reached, 1 the
follower failed or no result within --timeout (ROS time) seconds, 2 a bad goal (refused here or by the planner; the
reason is printed), 3 no planner_node to talk to.

    rosrun alandr deliver [WORLD] [--timeout S] [--block X Y]

sends a deliver goal, prints the feedback and the result. Exit status 0 success, 1 failure or timeout, 3 no
task_node.
"""
import argparse
import math
import sys

import rospy
from geometry_msgs.msg import PoseStamped

from alandr.nodes import nav_common
from alandr.nodes.action_client import GoalClient
from alandr.msg import DeliverAction, DeliverGoal, NavigateAction, NavigateGoal
from alandr.planning.astar import PlanningError
from alandr.task.delivery import format_result


def goto_arguments(argv):
    """goto's arguments (argv without the program name); exits with status 2 and the values as given when X, Y or
    YAW is not finite."""
    parser = argparse.ArgumentParser(prog='goto', description=__doc__.splitlines()[0])
    parser.add_argument('x', type=float, help='m')
    parser.add_argument('y', type=float, help='m')
    parser.add_argument('yaw', type=float, nargs='?', help='final yaw (rad) in --frame')
    parser.add_argument('--frame', default='map', help='frame of the goal (default map)')
    parser.add_argument('--docking', action='store_true', help='footprint-checked final approach')
    parser.add_argument('--tolerance', type=float, default=0.0, help='use the nearest free cell within M metres')
    parser.add_argument('--timeout', type=float, default=300.0, help='seconds (ROS time) to wait for the result')
    args = parser.parse_args(argv)
    values = (args.x, args.y) + (() if args.yaw is None else (args.yaw,))
    if not all(math.isfinite(v) for v in values):
        names = 'x, y' + (', yaw' if args.yaw is not None else '')
        parser.error(f'goal ({", ".join(f"{v:g}" for v in values)}): {names} must be finite numbers')
    return args


def run_goal(prog, ns, action, goal, timeout_s, server_hint, feedback_cb=None, server_wait_s=20.0):
    """Send goal to the action server ns and wait at most timeout_s (ROS time): (result, None), or (None, exit
    status) with the reason printed: 3 no server within server_wait_s (wall), 1 no result (the goal cancelled)."""
    client = GoalClient(ns, action)
    if not client.wait_for_server(rospy.Duration(server_wait_s)):
        print(f'{prog}: no {rospy.resolve_name(ns)} action server ({server_hint})')
        return None, 3
    client.send_goal(goal, feedback_cb=feedback_cb)
    if not client.wait_for_result(rospy.Duration(timeout_s)):
        client.cancel_goal()
        print(f'{prog}: no result within {timeout_s:.0f} s; goal cancelled')
        return None, 1
    result = client.get_result()
    if result is None:
        print(f'{prog}: no result')
        return None, 1
    return result, None


def main(argv=None):
    args = goto_arguments(rospy.myargv(sys.argv if argv is None else argv)[1:])
    rospy.init_node('goto', anonymous=True)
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

    result, status = run_goal('goto', 'navigate', NavigateAction,
                              NavigateGoal(target=target, docking=args.docking, tolerance=args.tolerance),
                              args.timeout, 'is planner_node running?', feedback)
    if result is None:
        return status
    if result.success:
        print(f'goto: reached ({args.x:.2f}, {args.y:.2f}) in {args.frame}')
        return 0
    refused = result.reason.split(':')[0] in PlanningError.REASONS
    print(f'goto: {"refused" if refused else "failed"}: {result.reason}')
    return 2 if refused else 1


def deliver_arguments(argv):
    parser = argparse.ArgumentParser(prog='deliver', description='send a deliver goal, print the feedback and the '
                                                                 'result')
    parser.add_argument('world', nargs='?', default='', help="world file (default: task_node's ~world)")
    parser.add_argument('--timeout', type=float, default=1200.0, help='s (ROS time) to wait for the result')
    parser.add_argument('--block', type=float, nargs=2, metavar=('X', 'Y'),
                        help="where the block is expected (world, m; default: the block region's centre)")
    return parser.parse_args(argv)


def deliver_main(argv=None):
    args = deliver_arguments(rospy.myargv(sys.argv if argv is None else argv)[1:])
    rospy.init_node('deliver', anonymous=True)
    last = [None]

    def feedback(fb):
        if fb.state != last[0]:
            last[0] = fb.state
            print(f'deliver: [{fb.elapsed:7.1f} s] {fb.state}', flush=True)

    goal = DeliverGoal(world=args.world)
    if args.block:
        goal.has_block_xy, (goal.block_x, goal.block_y) = True, args.block
    result, status = run_goal('deliver', 'deliver', DeliverAction, goal, args.timeout,
                              'is task_node running with auto_start:=false?', feedback, server_wait_s=60.0)
    if result is None:
        return status
    print(format_result(result), flush=True)
    return 0 if result.success else 1
