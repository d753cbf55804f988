#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""rostest checker for test/ros/record_replay.test (issue 7, rosbag): record a drive, replay it into SLAM, compare maps.

1. Records (rosbag record, started here) /scan /tf /tf_static /clock /ground_truth /sim/start_pose while the route
   driver drives the robot from ~drive_start_s (sim) for ~drive_s seconds of sim time; then stops the driver
   (rosnode kill), waits until the robot stands still (no more map updates: SLAM updates only after motion), keeps
   the live map (dynamic_map) and closes the bag.
2. Replays the bag with `tools/with_free_master.sh roslaunch alandr replay_slam.launch` (its own master on a free
   port) and reads the map it saved.
3. Asserts: the robot drove at least ~min_drive_m; the replayed map agrees with the live one on >= ~min_agreement
   of the cells known in both, and knows >= ~min_known_fraction of the live map's known cells.
Parameters: ~out_dir (bag and maps), ~drive_start_s (15), ~drive_s (30), ~replay_rate (4), ~min_agreement (0.95),
~min_known_fraction (0.9), ~min_drive_m (2.0), ~timeout_s (wall, per wait: 90).
"""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time
import unittest

import numpy as np
import rosnode
import rospkg
import rospy
import rostest
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetMap

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from waiting import wait_for  # noqa: E402

from alandr.figures.grid import compare_maps  # noqa: E402
from alandr.mapping.map_files import OccupancyMap, load_map as load_map_server  # noqa: E402
from alandr.mapping.map_files import save_map as save_map_server  # noqa: E402

TOPICS = ['/scan', '/tf', '/tf_static', '/clock', '/ground_truth', '/sim/start_pose']


def grid_of(msg):
    info = msg.info
    return OccupancyMap(np.asarray(msg.data, dtype=np.int8).reshape(info.height, info.width), info.resolution,
                        (info.origin.position.x, info.origin.position.y))


class RecordReplay(unittest.TestCase):
    def setUp(self):
        self.out = pathlib.Path(rospy.get_param('~out_dir', '/tmp/alandr_record_replay'))
        self.out.mkdir(parents=True, exist_ok=True)
        self.bag = self.out / 'drive.bag'
        for stale in (self.bag, self.out / 'drive.bag.active'):
            if stale.exists():
                stale.unlink()
        self.drive_start = float(rospy.get_param('~drive_start_s', 15.0))
        self.drive_s = float(rospy.get_param('~drive_s', 30.0))
        self.rate = float(rospy.get_param('~replay_rate', 4.0))
        self.min_agreement = float(rospy.get_param('~min_agreement', 0.95))
        self.min_known = float(rospy.get_param('~min_known_fraction', 0.9))
        self.min_drive = float(rospy.get_param('~min_drive_m', 2.0))
        self.timeout = float(rospy.get_param('~timeout_s', 90.0))
        self.truth = []
        rospy.Subscriber('ground_truth', Odometry, self.on_truth, queue_size=100)
        self.recorder = None

    def tearDown(self):
        if self.recorder is not None and self.recorder.poll() is None:
            self.recorder.kill()

    def on_truth(self, msg):
        p = msg.pose.pose.position
        self.truth.append((msg.header.stamp.to_sec(), p.x, p.y, msg.twist.twist.linear.x, msg.twist.twist.angular.z))

    def driven_m(self, since):
        pts = np.array([(x, y) for t, x, y, _, _ in list(self.truth) if t >= since]).reshape(-1, 2)
        return float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else 0.0

    def still(self):
        """The robot has stood still (|v| < 1 mm/s, |w| < 1 mrad/s) over the last 1 s of sim time."""
        rows = list(self.truth)
        if not rows:
            return False
        t_end = rows[-1][0]
        recent = [r for r in rows if r[0] >= t_end - 1.0]
        return rows[-1][0] - rows[0][0] > 1.0 and all(abs(v) < 1e-3 and abs(w) < 1e-3 for _, _, _, v, w in recent)

    def test_replayed_map_agrees_with_live_map(self):
        t_start = time.time()
        rec_name = '/record_replay_recorder'
        self.recorder = subprocess.Popen(['rosbag', 'record', '-O', str(self.bag), '--lz4',
                                          f'__name:={rec_name[1:]}'] + TOPICS,
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for(lambda: rosnode.rosnode_ping(rec_name, max_count=1), 'rosbag record to start', self.timeout, 0.2)
        wait_for(lambda: rospy.get_time() >= self.drive_start + self.drive_s,
                 f'sim time {self.drive_start + self.drive_s:.0f} s (the drive)', self.timeout, 0.1)
        rosnode.kill_nodes(['/route_driver'])
        wait_for(self.still, 'the robot to stand still after the route driver stopped', self.timeout, 0.1)
        driven = self.driven_m(self.drive_start - 1.0)
        t_live = time.time() - t_start
        rospy.wait_for_service('dynamic_map', timeout=self.timeout)
        live = grid_of(rospy.ServiceProxy('dynamic_map', GetMap)().map)
        save_map_server(live, self.out / 'live_map')
        self.recorder.send_signal(signal.SIGINT)
        self.recorder.wait(timeout=30)
        # the rosbag script exits at once; its record child renames BAG.active to BAG once it has closed the bag
        wait_for(self.bag.is_file, f'rosbag record to close {self.bag}', 30.0, 0.1)
        self.assertGreaterEqual(driven, self.min_drive, f'the robot drove only {driven:.2f} m')

        tools = pathlib.Path(rospkg.RosPack().get_path('alandr')) / 'tools' / 'with_free_master.sh'
        replay_dir = self.out / 'replay'
        if (replay_dir / 'map.yaml').exists():
            (replay_dir / 'map.yaml').unlink()
        env = {k: v for k, v in os.environ.items() if not k.startswith('ROS_MASTER_URI')}
        t0 = time.time()
        for _ in range(2):
            proc = subprocess.run(['bash', str(tools), 'roslaunch', 'alandr', 'replay_slam.launch',
                                   f'bag:={self.bag}', f'out_dir:={replay_dir}', f'rate:={self.rate}'],
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  timeout=self.timeout + 60.0)
            # On an overloaded machine roslaunch may give up on its own new master before it answers: once more.
            if (replay_dir / 'map.yaml').is_file() or 'could not contact master' not in proc.stdout:
                break
            rospy.logwarn('check_record_replay: replay_slam.launch could not contact its master, retrying')
        wall = time.time() - t0
        self.assertTrue((replay_dir / 'map.yaml').is_file(),
                        f'replay_slam.launch wrote no map (exit {proc.returncode}):\n{proc.stdout[-3000:]}')
        replayed = load_map_server(replay_dir / 'map.yaml')
        c = compare_maps(live, replayed)
        c.update(driven_m=driven, live_wall_s=t_live, replay_wall_s=wall)
        (self.out / 'comparison.json').write_text(json.dumps(c, indent=1, sort_keys=True))
        rospy.loginfo('check_record_replay: %s', c)
        print(f'check_record_replay: drove {driven:.1f} m; replayed map agrees on {c["agreement"] * 100:.2f} % of '
              f'{c["known_both"]} cells known in both; knows {c["reference_known_in_other"] * 100:.1f} % of the live '
              f'map\'s {c["known_reference"]} known cells; live run {t_live:.0f} s, replay {wall:.0f} s wall',
              flush=True)
        self.assertGreater(c['known_both'], 1000, f'too few cells known in both maps: {c}')
        self.assertGreaterEqual(c['agreement'], self.min_agreement, f'maps disagree: {c}')
        self.assertGreaterEqual(c['reference_known_in_other'], self.min_known,
                                f'the replayed map misses live cells: {c}')
        self.assertFalse(math.isnan(c['agreement']))


if __name__ == '__main__':
    rospy.init_node('check_record_replay')
    rostest.rosrun('alandr', 'record_replay', RecordReplay, sys.argv)
