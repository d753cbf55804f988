# SPDX-License-Identifier: BSD-3-Clause
"""Shared by the SLAM rostest checkers (check_slam_scene1.py, check_slam_loop.py): the SLAM pose against
/ground_truth, and how much of the SLAM map lies on the world's surfaces."""
import math
import threading

import numpy as np
import rospy
import tf2_ros
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetMap

from alandr.figures.geometry import yaw_from_quaternion
from alandr.mapping.map_files import surface_distance


class SlamErrorSampler:
    """Every ~sample_period s of /ground_truth, the SLAM pose through tf world -> map -> odom -> base_link at the same
    stamp is compared with it. samples: (t, position error m, yaw error rad, true x, true y), in stamp order."""

    def __init__(self, sample_period=0.2):
        self.sample_period = sample_period
        self.buf = tf2_ros.Buffer(rospy.Duration(60.0))
        self.listener = tf2_ros.TransformListener(self.buf)
        self.lock = threading.Lock()
        self.pending = []
        self.last_sample = None
        self.last_xy = None
        self.route = 0.0
        self.samples = []
        self.missing = 0
        self.last_missing = ''
        rospy.Subscriber('ground_truth', Odometry, self.on_truth, queue_size=100)

    def on_truth(self, msg):
        p = msg.pose.pose
        with self.lock:
            if self.last_xy is not None:
                self.route += math.hypot(p.position.x - self.last_xy[0], p.position.y - self.last_xy[1])
            self.last_xy = (p.position.x, p.position.y)
            t = msg.header.stamp
            if self.last_sample is None or (t - self.last_sample).to_sec() >= self.sample_period:
                self.last_sample = t
                self.pending.append((t, p.position.x, p.position.y, yaw_from_quaternion(p.orientation)))

    def evaluate(self, final=False):
        """Compares the pending samples whose stamp tf can answer; others wait up to 2 s (SLAM's map -> odom for
        that stamp may not be out yet), then count as missing."""
        with self.lock:
            batch, self.pending = self.pending, []
        keep = []
        for t, x, y, yaw in batch:
            try:
                tr = self.buf.lookup_transform('world', 'base_link', t)
            except (tf2_ros.ExtrapolationException, tf2_ros.LookupException, tf2_ros.ConnectivityException) as e:
                if not final and (rospy.Time.now() - t).to_sec() < 2.0:
                    keep.append((t, x, y, yaw))
                else:
                    self.missing += 1
                    self.last_missing = str(e)
                continue
            dyaw = yaw_from_quaternion(tr.transform.rotation) - yaw
            self.samples.append((t.to_sec(), math.hypot(tr.transform.translation.x - x, tr.transform.translation.y - y),
                                 abs(math.atan2(math.sin(dyaw), math.cos(dyaw))), x, y))
        with self.lock:
            self.pending = keep + self.pending
        self.samples.sort()

    def run_until(self, done, timeout):
        """Evaluates while the route runs (until done() or timeout s of sim time, which fails), then 1 s more."""
        deadline = rospy.Time.now() + rospy.Duration(timeout)
        rate = rospy.Rate(5.0)
        while not rospy.is_shutdown() and not done():
            if rospy.Time.now() >= deadline:
                raise AssertionError('route not done within %.0f s of sim time (route so far %.1f m)'
                                     % (timeout, self.route))
            self.evaluate()
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                pass
        end = rospy.Time.now() + rospy.Duration(1.0)
        while rospy.Time.now() < end and not rospy.is_shutdown():
            self.evaluate()
            rospy.sleep(0.1)
        self.evaluate(final=True)


def map_surface_fraction(buf, world, surface_cells):
    """The fraction of /dynamic_map's occupied cells (>= 50) within surface_cells cells of a surface of the world,
    and a line describing the distances."""
    rospy.wait_for_service('dynamic_map', timeout=10.0)
    grid = rospy.ServiceProxy('dynamic_map', GetMap)().map
    tr = buf.lookup_transform('world', grid.header.frame_id, rospy.Time(0), rospy.Duration(2.0))
    data = np.array(grid.data, dtype=np.int16).reshape(grid.info.height, grid.info.width)
    iy, ix = np.nonzero(data >= 50)
    if len(ix) <= 100:
        return 0.0, 'map has only %d occupied cells' % len(ix)
    res = grid.info.resolution
    mx = grid.info.origin.position.x + (ix + 0.5) * res
    my = grid.info.origin.position.y + (iy + 0.5) * res
    yaw = yaw_from_quaternion(tr.transform.rotation)
    c, s = math.cos(yaw), math.sin(yaw)
    t = tr.transform.translation
    d = surface_distance(world, t.x + c * mx - s * my, t.y + s * mx + c * my)
    frac = float(np.mean(d <= surface_cells * res + 1e-6))  # a cell next to a wall lies one cell from it, to rounding
    return frac, ('%d occupied cells, %.1f %% within %.0f cells of a surface (median distance %.3f m, 99th %.3f m)'
                  % (len(d), 100 * frac, surface_cells, float(np.median(d)), float(np.percentile(d, 99))))
