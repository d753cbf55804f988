# SPDX-License-Identifier: BSD-3-Clause
"""Deadline waits shared by the rostest checkers (test/ros/check_*.py): wait on a condition, never a fixed sleep."""
import time

import rospy


def wait_for(condition, what, timeout_s, poll_s=0.01):
    """Return once condition() is true; AssertionError naming `what` after timeout_s of wall time or on shutdown."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if rospy.is_shutdown():
            raise AssertionError(f'ROS shut down while waiting for {what}')
        if condition():
            return
        time.sleep(poll_s)
    raise AssertionError(f'timed out after {timeout_s} s of wall time waiting for {what}')
