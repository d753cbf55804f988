# SPDX-License-Identifier: BSD-3-Clause
"""route_driver: drives a fixed waypoint route for mapping runs (alandr.mapping.route_driver: turn, then drive) on
the SLAM pose, never ground truth. Its topics, tf and parameters: docs/ros_api.md#route_driver.
"""
import dataclasses

import rospy
import tf2_ros
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from alandr.figures.geometry import yaw_from_quaternion
from alandr.mapping.route_driver import RouteDriver, RouteDriverParams, route_length


def main():
    rospy.init_node('route_driver')
    params = RouteDriverParams()
    for f in dataclasses.fields(params):
        setattr(params, f.name, float(rospy.get_param('~' + f.name, getattr(params, f.name))))
    waypoints = rospy.get_param('~waypoints', None)
    frame = rospy.get_param('~frame', 'map')
    base = rospy.get_param('~base_frame', 'base_link')
    rate_hz = float(rospy.get_param('~rate_hz', 10.0))
    start_delay = float(rospy.get_param('~start_delay', 1.0))
    exit_when_done = bool(rospy.get_param('~exit_when_done', False))
    try:
        driver = RouteDriver(waypoints or [], params)
    except (ValueError, TypeError) as e:
        rospy.logfatal('route_driver: ~waypoints: %s', e)
        raise SystemExit(1)
    buf = tf2_ros.Buffer()
    tf2_ros.TransformListener(buf)
    cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
    done_pub = rospy.Publisher('~done', Bool, queue_size=1, latch=True)
    done_pub.publish(Bool(False))
    rate = rospy.Rate(rate_hz)
    start = None
    announced = False
    while not rospy.is_shutdown():
        try:
            rate.sleep()
        except rospy.ROSTimeMovedBackwardsException:
            continue
        except rospy.ROSInterruptException:
            break
        now = rospy.Time.now()
        if start is None:
            start = now
        if (now - start).to_sec() < start_delay:
            continue
        try:
            t = buf.lookup_transform(frame, base, rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as e:
            rospy.logwarn_throttle(5.0, 'route_driver: no tf %s -> %s (%s): standing still' % (frame, base, e))
            cmd_pub.publish(Twist())
            continue
        x, y = t.transform.translation.x, t.transform.translation.y
        if not announced:
            rospy.loginfo('route_driver: %d waypoints, %.1f m from (%.2f, %.2f)', len(driver.waypoints),
                          route_length((x, y), driver.waypoints), x, y)
            announced = True
        v, w = driver.command(x, y, yaw_from_quaternion(t.transform.rotation))
        cmd = Twist()
        cmd.linear.x, cmd.angular.z = v, w
        cmd_pub.publish(cmd)
        if driver.done:
            cmd_pub.publish(Twist())
            done_pub.publish(Bool(True))
            rospy.loginfo('route_driver: route done at (%.2f, %.2f)', x, y)
            if exit_when_done:
                break
            while not rospy.is_shutdown():
                try:
                    rospy.sleep(1.0)
                except rospy.ROSInterruptException:
                    break
                cmd_pub.publish(Twist())
            break
