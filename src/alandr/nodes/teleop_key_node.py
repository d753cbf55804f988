# SPDX-License-Identifier: BSD-3-Clause
"""teleop_key: drive the robot from the keyboard (as the report's team mapped their scene).

Keys: w/x faster/slower forward, a/d turn left/right, s stop, q quit. Publishes cmd_vel (geometry_msgs/Twist) at
~rate_hz (10) while running. Parameters: ~linear_step (0.05 m/s), ~angular_step (0.2 rad/s), ~max_linear (0.4),
~max_angular (1.0). Needs a terminal (launch it with launch-prefix="xterm -e" or run it in its own shell).
"""
import select
import sys
import termios
import tty

import rospy
from geometry_msgs.msg import Twist

HELP = 'teleop_key: w/x forward faster/slower, a/d turn left/right, s stop, q quit'


def apply_key(key, v, w, lin_step, ang_step, max_lin, max_ang):
    """New (v, w) after a key press; returns None for quit.

    >>> apply_key('w', 0.0, 0.0, 0.05, 0.2, 0.4, 1.0)
    (0.05, 0.0)
    >>> apply_key('s', 0.3, 0.5, 0.05, 0.2, 0.4, 1.0)
    (0.0, 0.0)
    """
    if key == 'q':
        return None
    if key == 'w':
        v = min(max_lin, v + lin_step)
    elif key == 'x':
        v = max(-max_lin, v - lin_step)
    elif key == 'a':
        w = min(max_ang, w + ang_step)
    elif key == 'd':
        w = max(-max_ang, w - ang_step)
    elif key == 's':
        v, w = 0.0, 0.0
    return round(v, 6), round(w, 6)


def main():
    rospy.init_node('teleop_key')
    lin = float(rospy.get_param('~linear_step', 0.05))
    ang = float(rospy.get_param('~angular_step', 0.2))
    max_lin = float(rospy.get_param('~max_linear', 0.4))
    max_ang = float(rospy.get_param('~max_angular', 1.0))
    rate_hz = float(rospy.get_param('~rate_hz', 10.0))
    pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
    if not sys.stdin.isatty():
        rospy.logfatal('teleop_key: stdin is not a terminal; run it in a shell or with launch-prefix="xterm -e"')
        raise SystemExit(1)
    print(HELP)
    old = termios.tcgetattr(sys.stdin)
    v = w = 0.0
    try:
        tty.setcbreak(sys.stdin.fileno())
        period = 1.0 / rate_hz
        while not rospy.is_shutdown():
            if select.select([sys.stdin], [], [], period)[0]:
                res = apply_key(sys.stdin.read(1), v, w, lin, ang, max_lin, max_ang)
                if res is None:
                    break
                v, w = res
                print('\rv %.2f m/s  w %.2f rad/s   ' % (v, w), end='', flush=True)
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = v, w
            pub.publish(cmd)
    finally:
        termios.tcsetattr(sys.stdin, termios.TCSADRAIN, old)
        pub.publish(Twist())
